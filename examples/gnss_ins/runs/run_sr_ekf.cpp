// SPDX-License-Identifier: MIT
// The passes of kf::sr_ekf over the strapdown model, with and without scale factors, compiled once
// (runs/run_filter.hpp).
#include <kf/sr_ekf.hpp>

#include "gnss_ins/runs/pass.hpp"
#include "gnss_ins/runs/run_filter.hpp"

namespace gnss_ins::runs {

pass_result run_sr_ekf(const data::recording& r, const pass_options& o) {
  if (o.scale_factors)
    return run_pass<kf::sr_ekf<model::strapdown_with_scale_factors>>(r, o, "sr-ekf");
  return run_pass<kf::sr_ekf<model::strapdown>>(r, o, "sr-ekf");
}

}  // namespace gnss_ins::runs
