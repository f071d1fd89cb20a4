// SPDX-License-Identifier: MIT
// The 1 Hz time series of one run as CSV (spec Part C): truth, estimate and sigma of trim, height
// and AoA, the truth's speed and heading (to see the manoeuvres), the error, sigma and P_ii/P_ii(0)
// of every state, and the bias estimates against the truth. Units in the column names.
#pragma once

#include <filesystem>
#include <fstream>
#include <ios>
#include <stdexcept>
#include <string>

#include "hydrofoil/app/units.hpp"
#include "hydrofoil/runs/monte_carlo.hpp"
#include "hydrofoil/runs/run.hpp"

namespace hydrofoil::app {

/// Writes `r` to `path`; throws std::runtime_error when the file cannot be written.
inline void write_timeseries_csv(const std::filesystem::path& path, const run_result& r) {
  std::ofstream f(path);
  if (!f) throw std::runtime_error("cannot write " + path.string());
  f.precision(9);
  f << "t_s,speed_true_mps,heading_true_deg,heading_rate_true_degps"
       ",trim_true_deg,trim_est_deg,trim_sigma_deg"
       ",height_true_m,height_est_m,height_sigma_m"
       ",aoa_true_deg,aoa_est_deg,aoa_sigma_deg,aoa_sigma_diagformula_deg";
  const auto& su = state_units();
  for (const state_unit& s : su) f << ",err_" << s.key << '_' << s.unit;
  for (const state_unit& s : su) f << ",sigma_" << s.key << '_' << s.unit;
  for (const state_unit& s : su) f << ",var_ratio_" << s.key;
  for (const state_unit& b : bias_units()) {
    const std::string k = b.key;
    const std::string stem = k.substr(0, k.find('_'));
    f << ",bias_est_" << stem << '_' << b.unit << ",bias_true_" << stem << '_' << b.unit;
  }
  f << '\n';
  for (const epoch& e : r.epochs) {
    const kinematics kin = r.options.trajectory.at(e.t);
    f << e.t << ',' << kin.u << ',' << kin.K / deg << ',' << kin.K_dot / deg;
    f << ',' << e.trim_true / deg << ',' << e.trim_est / deg << ',' << e.trim_sigma / deg;
    f << ',' << e.height_true << ',' << e.height_est << ',' << e.height_sigma;
    f << ',' << e.aoa_true / deg << ',' << e.aoa_est / deg << ',' << e.aoa_sigma / deg << ','
      << e.aoa_sigma_diagformula / deg;
    const error_model::state err = state_error(e);
    for (int i = 0; i < error_model::size; ++i)
      f << ',' << err[i] * su[static_cast<size_t>(i)].scale;
    for (int i = 0; i < error_model::size; ++i)
      f << ',' << e.sigma[i] * su[static_cast<size_t>(i)].scale;
    for (int i = 0; i < error_model::size; ++i) f << ',' << e.var_ratio[i];
    for (int i = 0; i < 4; ++i) {
      const double s = bias_units()[static_cast<size_t>(i)].scale;
      f << ',' << e.bias_est[i] * s << ',' << e.bias_true[i] * s;
    }
    f << '\n';
  }
  f.flush();
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

}  // namespace hydrofoil::app
