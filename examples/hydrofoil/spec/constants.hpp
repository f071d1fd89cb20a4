// SPDX-License-Identifier: MIT
// Physical constants and the time grid of the hydrofoil AHRS/INS (spec B§0): spherical Earth,
// constant gravity, 100 Hz IMU, 10 Hz covariance propagation, 1 Hz GNSS epochs over 1200 s.
#pragma once

#include <numbers>

namespace hydrofoil {

inline constexpr double pi = std::numbers::pi;
inline constexpr double deg = pi / 180.0;  ///< one degree in radians
inline constexpr double hour = 3600.0;     ///< one hour in seconds

inline constexpr double g = 9.81;             ///< gravity [m/s²], also the unit "g" of the table
inline constexpr double R_earth = 6371000.0;  ///< spec's R [m] (R + h is not used)
inline constexpr double Omega_earth = 7.292115e-5;  ///< spec's Omega, Earth rate [rad/s]

inline constexpr double dt_imu = 0.01;       ///< IMU period [s] (100 Hz)
inline constexpr int steps_per_block = 10;   ///< IMU samples per covariance step (10 Hz)
inline constexpr int steps_per_epoch = 100;  ///< IMU samples per GNSS epoch (1 Hz)
inline constexpr double block_dt = dt_imu * steps_per_block;  ///< 0.1 s
inline constexpr double T_end = 1200.0;                       ///< scenario duration [s]
inline constexpr int n_steps = 120000;                        ///< last IMU sample index (t = T_end)

inline constexpr double phi0 = 60.0 * deg;     ///< initial latitude (Gulf of Finland)
inline constexpr double lambda0 = 30.0 * deg;  ///< initial longitude

inline constexpr double cruise_begin = 120.0;  ///< "cruise" window for time averages [s]
inline constexpr double cruise_end = 1080.0;   ///< also the "end of cruise" epoch

}  // namespace hydrofoil
