// SPDX-License-Identifier: MIT
// kf::sr_ukf's run over ins_model, compiled on its own (run_filter.hpp says why).
#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/runs/kf_run.hpp"
#include "hydrofoil/runs/run_filter.hpp"
#include "kf/sr_ukf.hpp"

namespace hydrofoil {

run_result run_sr_ukf(const run_options& o) { return simulate_kf<kf::sr_ukf<ins_model>>(o); }

}  // namespace hydrofoil
