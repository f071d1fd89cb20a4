// SPDX-License-Identifier: MIT
// The one dispatch from a filter's name to its pass: each of kf's four filters over the strapdown
// model is compiled once, in its own translation unit (run_<filter>.cpp), so that the app, its
// tests and the benchmark link them and the four build in parallel.
#pragma once

#include <array>
#include <stdexcept>
#include <string>
#include <string_view>

#include "gnss_ins/data/recording.hpp"
#include "gnss_ins/runs/pass.hpp"

namespace gnss_ins::runs {

/// A pass with scale factors asked of a build without them: the 21-error passes double the
/// compile time of the four filters, so they are built only with CMake's
/// -DKF_GNSS_INS_SCALE_FACTORS=ON (docs/gnss-ins.md, "Scale factors").
struct scale_factors_not_built : std::invalid_argument {
  scale_factors_not_built()
      : std::invalid_argument(
            "--scale-factors: this build has no scale-factor passes; configure with "
            "-DKF_GNSS_INS_SCALE_FACTORS=ON") {}
};

/// Whether this build has the scale-factor passes.
bool scale_factors_built();

/// kf's four filters, by the names the app and summary.json use.
inline constexpr std::array<std::string_view, 4> filter_names{"ekf", "ukf", "sr-ekf", "sr-ukf"};

pass_result run_ekf(const data::recording& r, const pass_options& o);
pass_result run_ukf(const data::recording& r, const pass_options& o);
pass_result run_sr_ekf(const data::recording& r, const pass_options& o);
pass_result run_sr_ukf(const data::recording& r, const pass_options& o);

/// The pass of the filter named `name` (one of filter_names); std::invalid_argument otherwise.
inline pass_result run_filter(std::string_view name, const data::recording& r,
                              const pass_options& o) {
  if (name == "ekf") return run_ekf(r, o);
  if (name == "ukf") return run_ukf(r, o);
  if (name == "sr-ekf") return run_sr_ekf(r, o);
  if (name == "sr-ukf") return run_sr_ukf(r, o);
  throw std::invalid_argument("unknown filter \"" + std::string(name) + "\"");
}

}  // namespace gnss_ins::runs
