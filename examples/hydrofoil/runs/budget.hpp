// SPDX-License-Identifier: MIT
// The hydrofoil's error budget (kf::error_budget, linear covariance analysis): what sets the trim,
// height and angle-of-attack errors at the end of cruise. The article's error-state filter runs
// along the truth (the covariance analysis of spec A§3: F and G at the true state, Van Loan at
// 10 Hz, the GNSS + height update at 1 Hz with the gains of the full filter), and every source's
// share is propagated with it: the parts of P0, the four noise blocks of Qc (gyro noise,
// accelerometer noise, gyro bias walk, accelerometer bias walk) and each sensor's R (GNSS
// velocity, GNSS position, the height pseudo-measurement, the speed log). The shares sum to the
// total, and the total is the filter's own P along the truth. Compiled on its own (budget.cpp, in
// kf_hydrofoil_runs): the analysis costs as much to build as a filter's run.
#pragma once

#include <string>
#include <vector>

#include "hydrofoil/runs/run.hpp"

namespace hydrofoil {

/// One output's budget: its total sigma and each source's variance and share of it.
struct budget_output {
  std::string name;
  std::string unit;  ///< of sigma: "deg" or "m"
  double sigma = 0;  ///< sqrt of the total variance, in `unit`
  struct source_share {
    std::string source;
    std::string kind;     ///< "initial", "process noise" or "sensor"
    double variance = 0;  ///< in unit²
    double share = 0;     ///< of the total variance
  };
  std::vector<source_share> sources;
};

/// The budget at time t of a scenario.
struct budget_result {
  double t = 0;
  std::vector<budget_output> outputs;
  double sum_vs_total = 0;  ///< max relative distance of Σ shares from the total covariance
};

/// The error budget of o.trajectory at the end of cruise (or at o.t_end if the run is shorter),
/// with o's sensor table reading, sigma_hm, P0 mode and speed log. Deterministic: it runs along
/// the truth, so the seed does not enter.
budget_result error_budget_along_truth(const run_options& o);

}  // namespace hydrofoil
