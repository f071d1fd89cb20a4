// SPDX-License-Identifier: MIT
// The pass of kf::sr_ekf over the strapdown model, compiled once (runs/run_filter.hpp); with scale
// factors too when CMake's KF_GNSS_INS_SCALE_FACTORS is on.
#include <kf/sr_ekf.hpp>

#include "gnss_ins/runs/pass.hpp"
#include "gnss_ins/runs/run_filter.hpp"

namespace gnss_ins::runs {

pass_result run_sr_ekf(const data::recording& r, const pass_options& o) {
#if KF_GNSS_INS_SCALE_FACTORS
  if (o.scale_factors)
    return run_pass<kf::sr_ekf<model::strapdown_with_scale_factors>>(r, o, "sr-ekf");
#else
  if (o.scale_factors) throw scale_factors_not_built();
#endif
  return run_pass<kf::sr_ekf<model::strapdown>>(r, o, "sr-ekf");
}

}  // namespace gnss_ins::runs
