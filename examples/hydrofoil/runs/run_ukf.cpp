// SPDX-License-Identifier: MIT
// kf::ukf's run over ins_model, compiled on its own (run_filter.hpp says why).
#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/runs/kf_run.hpp"
#include "hydrofoil/runs/run_filter.hpp"
#include "kf/ukf.hpp"

namespace hydrofoil {

run_result run_ukf(const run_options& o) { return simulate_kf<kf::ukf<ins_model>>(o); }

}  // namespace hydrofoil
