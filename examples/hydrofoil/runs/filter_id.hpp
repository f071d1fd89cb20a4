// SPDX-License-Identifier: MIT
// The five filters a run can use, named once: the article's hand-written error-state filter
// (article_run.hpp) and kf's four over the same system (kf_run.hpp). The names are those of the
// command line, of summary.json's `filter` key and of the CSV file names.
#pragma once

#include <string>

namespace hydrofoil {

/// Which filter runs the system.
enum class filter_id { article, ekf, ukf, sr_ekf, sr_ukf };

inline constexpr filter_id all_filters[] = {filter_id::article, filter_id::ekf, filter_id::ukf,
                                            filter_id::sr_ekf, filter_id::sr_ukf};

/// "article", "ekf", "ukf", "sr-ekf", "sr-ukf".
inline std::string name(filter_id f) {
  switch (f) {
    case filter_id::article:
      return "article";
    case filter_id::ekf:
      return "ekf";
    case filter_id::ukf:
      return "ukf";
    case filter_id::sr_ekf:
      return "sr-ekf";
    case filter_id::sr_ukf:
      return "sr-ukf";
  }
  return "unknown";
}

}  // namespace hydrofoil
