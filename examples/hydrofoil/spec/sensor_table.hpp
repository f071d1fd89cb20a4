// SPDX-License-Identifier: MIT
// The article's sensor table in SI units (spec A§4, B§5), read as the simulation and the error
// model both need it: run-to-run bias sigma, in-run Wiener intensity sqrt(Q), white-noise
// density N. Reading A (default): the noise column is a density; reading B: a per-sample sigma.
#pragma once

#include <cmath>

#include "hydrofoil/spec/constants.hpp"

namespace hydrofoil {

/// One inertial sensor: b(t) = b0 + Wiener, measured = true + b + white.
struct sensor_errors {
  double run_to_run = 0;  ///< 1-sigma of b0 [unit]
  double sqrt_Q = 0;      ///< Wiener intensity [unit/√s]: sigma grows as sqrt_Q √t
  double N = 0;           ///< white-noise density [unit·√s]; per-sample sigma N/√dt_imu

  double sample_sigma() const { return N / std::sqrt(dt_imu); }
};

/// The four inertial sensors and the other error sources of B§5.
struct sensor_table {
  enum class reading { A, B };
  sensor_errors gyro;                      ///< rad/s
  sensor_errors acc_x, acc_y, acc_z;       ///< m/s²
  double heading_offset = 1.0 * deg;       ///< dK0, constant magnetic deviation residual (1 sigma)
  double heading_noise = 0.1 * deg;        ///< white magnetic heading noise per sample
  double heading_rate_noise = 0.02 * deg;  ///< white noise of K'_m per sample [rad/s]
  double gnss_velocity = 0.3;              ///< m/s
  double gnss_position = 50.0;             ///< m per horizontal axis
  double speed_log = 0.1;                  ///< m/s
  double initial_velocity[3] = {0.3, 0.2, 0.3};  ///< N, h, E [m/s]
  double initial_position = 50.0;                ///< m per horizontal axis
  double initial_height = 0.3;                   ///< m
  double levelling_noise = 0.05 * deg;           ///< white part of the static levelling of the trim

  /// The article's table (A§4): reading A takes the noise column as a density (°/h/√Hz, g/√Hz),
  /// reading B as the sigma of one 100 Hz sample (densities 10× smaller).
  static sensor_table article(reading r = reading::A) {
    const double to_density = r == reading::A ? 1.0 : std::sqrt(dt_imu);
    const double degph = deg / hour;       // °/h in rad/s
    const double per_sqrt_h = 1.0 / 60.0;  // 1/√h = 1/(60 √s)
    sensor_table t;
    t.gyro = {30 * degph, 0.2 * degph * per_sqrt_h, 3 * degph * to_density};
    t.acc_x = {2e-3 * g, 2e-5 * g * per_sqrt_h, 2e-4 * g * to_density};
    t.acc_z = t.acc_x;
    t.acc_y = {5e-4 * g, 5e-6 * g * per_sqrt_h, 5e-5 * g * to_density};
    return t;
  }

  /// Every error zero: the sensors return the truth (for checks of the algorithm itself).
  static sensor_table perfect() {
    sensor_table t;
    t.heading_offset = t.heading_noise = t.heading_rate_noise = 0;
    t.gnss_velocity = t.gnss_position = t.speed_log = 0;
    t.initial_velocity[0] = t.initial_velocity[1] = t.initial_velocity[2] = 0;
    t.initial_position = t.initial_height = t.levelling_noise = 0;
    return t;
  }
};

}  // namespace hydrofoil
