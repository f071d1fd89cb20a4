// SPDX-License-Identifier: MIT
// The one dispatch from a filter_id to its run. Each filter's run is compiled in a translation
// unit of its own (run_article.cpp, run_ekf.cpp, run_ukf.cpp, run_sr_ekf.cpp, run_sr_ukf.cpp,
// the library kf_hydrofoil_runs): instantiating a kf filter over ins_model with its automatic
// differentiation is most of the app's build, and five units build in parallel and each needs a
// fraction of the memory of one. The templates stay in article_run.hpp and kf_run.hpp.
#pragma once

#include <stdexcept>

#include "hydrofoil/runs/filter_id.hpp"
#include "hydrofoil/runs/run.hpp"

namespace hydrofoil {

/// One run of the article's filter (simulate of article_run.hpp).
run_result run_article(const run_options& o);
/// One run of kf::ekf, kf::ukf, kf::sr_ekf or kf::sr_ukf over ins_model (simulate_kf of
/// kf_run.hpp): std::invalid_argument for the article-filter options.
run_result run_ekf(const run_options& o);
run_result run_ukf(const run_options& o);
run_result run_sr_ekf(const run_options& o);
run_result run_sr_ukf(const run_options& o);

/// One run of filter f with the options o.
inline run_result run_filter(filter_id f, const run_options& o) {
  switch (f) {
    case filter_id::article:
      return run_article(o);
    case filter_id::ekf:
      return run_ekf(o);
    case filter_id::ukf:
      return run_ukf(o);
    case filter_id::sr_ekf:
      return run_sr_ekf(o);
    case filter_id::sr_ukf:
      return run_sr_ukf(o);
  }
  throw std::invalid_argument("run_filter: unknown filter_id");
}

}  // namespace hydrofoil
