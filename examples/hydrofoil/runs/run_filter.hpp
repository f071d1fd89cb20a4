// SPDX-License-Identifier: MIT
// The one dispatch from a filter_id to its run: the article's filter (article_run.hpp) or one of
// kf's four over ins_model (kf_run.hpp).
#pragma once

#include <stdexcept>

#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/runs/article_run.hpp"
#include "hydrofoil/runs/filter_id.hpp"
#include "hydrofoil/runs/kf_run.hpp"
#include "hydrofoil/runs/run.hpp"
#include "kf/ekf.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/ukf.hpp"

namespace hydrofoil {

/// One run of filter f with the options o.
inline run_result run_filter(filter_id f, const run_options& o) {
  switch (f) {
    case filter_id::article:
      return simulate(o);
    case filter_id::ekf:
      return simulate_kf<kf::ekf<ins_model>>(o);
    case filter_id::ukf:
      return simulate_kf<kf::ukf<ins_model>>(o);
    case filter_id::sr_ekf:
      return simulate_kf<kf::sr_ekf<ins_model>>(o);
    case filter_id::sr_ukf:
      return simulate_kf<kf::sr_ukf<ins_model>>(o);
  }
  throw std::invalid_argument("run_filter: unknown filter_id");
}

}  // namespace hydrofoil
