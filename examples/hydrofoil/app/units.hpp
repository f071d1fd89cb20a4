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

/// One error state as reported: its key (Part C), unit, the factor from SI to that unit, and
/// what it is in plain words (summary.json's legend).
struct state_unit {
  const char* key;
  const char* unit;
  double scale;
  const char* meaning;
};

/// Per state, in the order of error_model::index. Latitude and longitude errors (rad) are
/// reported in metres (R and R cos phi0).
inline const std::array<state_unit, error_model::size>& state_units() {
  static const std::array<state_unit, error_model::size> u{{
      {"dK", "deg", 1 / deg, "heading error (heading K: from North, clockwise seen from above)"},
      {"dpsi", "deg", 1 / deg, "trim (pitch) error (trim psi: bow up positive)"},
      {"dtheta", "deg", 1 / deg, "roll error (roll theta: starboard down positive)"},
      {"dvN", "mps", 1.0, "north velocity error"},
      {"dvh", "mps", 1.0, "vertical (up) velocity error"},
      {"dvE", "mps", 1.0, "east velocity error"},
      {"dphi", "m", R_earth, "latitude error, as metres north"},
      {"dh", "m", 1.0, "height error (centre of mass, up)"},
      {"dlambda", "m", R_earth * std::cos(phi0), "longitude error, as metres east"},
      {"bwz", "degph", 1 / degph,
       "error of the estimated gyro bias (the one gyro, about body z, starboard: the trim axis)"},
      {"bWx", "mg", 1 / mg, "error of the estimated accelerometer bias, body x (forward)"},
      {"bWy", "mg", 1 / mg, "error of the estimated accelerometer bias, body y (up)"},
      {"bWz", "mg", 1 / mg, "error of the estimated accelerometer bias, body z (starboard)"},
  }};
  return u;
}

/// The four biases of bias_error_end / bias_sigma_end, in the order b_g, b_x, b_y, b_z.
inline const std::array<state_unit, 4>& bias_units() {
  static const std::array<state_unit, 4> u{{
      {"gyro_degph", "degph", 1 / degph,
       "gyro bias (the one gyro, about body z, starboard: the trim axis)"},
      {"accx_mg", "mg", 1 / mg, "accelerometer bias, body x (forward)"},
      {"accy_mg", "mg", 1 / mg, "accelerometer bias, body y (up)"},
      {"accz_mg", "mg", 1 / mg, "accelerometer bias, body z (starboard)"},
  }};
  return u;
}

}  // namespace hydrofoil::app
