// SPDX-License-Identifier: MIT
// Names and report units of the 13 error states and 4 biases (spec Part C): angles in degrees,
// velocities in m/s, position errors in metres, gyro bias in °/h, accelerometer biases in mg.
// The CSV columns, summary.json keys and plots all take their names from here.
#pragma once

#include <array>
#include <cmath>
#include <string>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/spec/constants.hpp"

namespace hydrofoil::app {

inline constexpr double mg = 1e-3 * g;       ///< one milli-g in m/s²
inline constexpr double degph = deg / hour;  ///< one °/h in rad/s

/// The article's requirements (1 sigma at cruise, spec A§5 item 15).
inline constexpr double required_trim_deg = 0.5, required_aoa_deg = 0.5, required_height_m = 0.1;

/// One error state as reported: its key (Part C), unit and the factor from SI to that unit.
struct state_unit {
  const char* key;
  const char* unit;
  double scale;
};

/// Per state, in the order of error_model::index. Latitude and longitude errors (rad) are
/// reported in metres (R and R cos phi0).
inline const std::array<state_unit, error_model::size>& state_units() {
  static const std::array<state_unit, error_model::size> u{{
      {"dK", "deg", 1 / deg},
      {"dpsi", "deg", 1 / deg},
      {"dtheta", "deg", 1 / deg},
      {"dvN", "mps", 1.0},
      {"dvh", "mps", 1.0},
      {"dvE", "mps", 1.0},
      {"dphi", "m", R_earth},
      {"dh", "m", 1.0},
      {"dlambda", "m", R_earth * std::cos(phi0)},
      {"bwz", "degph", 1 / degph},
      {"bWx", "mg", 1 / mg},
      {"bWy", "mg", 1 / mg},
      {"bWz", "mg", 1 / mg},
  }};
  return u;
}

/// The four biases of bias_error_end / bias_sigma_end, in the order b_g, b_x, b_y, b_z.
inline const std::array<state_unit, 4>& bias_units() {
  static const std::array<state_unit, 4> u{{
      {"gyro_degph", "degph", 1 / degph},
      {"accx_mg", "mg", 1 / mg},
      {"accy_mg", "mg", 1 / mg},
      {"accz_mg", "mg", 1 / mg},
  }};
  return u;
}

}  // namespace hydrofoil::app
