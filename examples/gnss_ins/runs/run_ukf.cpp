// SPDX-License-Identifier: MIT
// The passes of kf::ukf over the strapdown model, with and without scale factors, compiled once
// (runs/run_filter.hpp).
#include <kf/ukf.hpp>

#include "gnss_ins/runs/pass.hpp"
#include "gnss_ins/runs/run_filter.hpp"

namespace gnss_ins::runs {

pass_result run_ukf(const data::recording& r, const pass_options& o) {
  if (o.scale_factors) return run_pass<kf::ukf<model::strapdown_with_scale_factors>>(r, o, "ukf");
  return run_pass<kf::ukf<model::strapdown>>(r, o, "ukf");
}

}  // namespace gnss_ins::runs
