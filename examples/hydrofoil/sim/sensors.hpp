// SPDX-License-Identifier: MIT
// Sensor simulation of spec B§5: the z gyro and three accelerometers with run-to-run bias,
// Wiener in-run drift and white noise at 100 Hz, magnetic heading and heading rate, GNSS at 1 Hz,
// the optional speed log, and the initial navigation errors and levelling trim. Seeded: each
// source has its own kf::random_generator stream, so the same seed gives the same run bit for bit.
#pragma once

#include <cmath>
#include <cstdint>

#include "hydrofoil/sim/scenario.hpp"
#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/sensor_table.hpp"
#include "kf/random.hpp"

namespace hydrofoil {

/// One 100 Hz sample of the instruments.
struct imu_sample {
  double omega_z = 0;  ///< z gyro, absolute rate [rad/s]
  vec3 W;              ///< accelerometers, body specific force [m/s²] (raw, with biases)
  double K_m = 0;      ///< magnetic heading [rad]
  double K_dot_m = 0;  ///< heading rate input [rad/s]
};

/// One 1 Hz GNSS fix.
struct gnss_sample {
  double v_N = 0, v_E = 0;     ///< m/s
  double phi = 0, lambda = 0;  ///< rad
};

/// The navigation state the INS starts from (B§5 "initial navigation errors").
struct initial_conditions {
  double psi = 0;  ///< levelled trim psi_hat(0) = psi(0) + b_x(0)/(g cos psi(0)) + N(0, 0.05°²)
  vec3 v;          ///< true v(0) + N(0, diag(0.3, 0.2, 0.3)²)
  double phi = 0, lambda = 0, h = 0;
};

/// The simulated instruments of one run.
class sensors {
 public:
  /// Draws the run-to-run constants; the streams are split from `seed` by splitmix64.
  sensors(const sensor_table& table, std::uint64_t seed)
      : table_(table),
        constants_(stream(seed, 0)),
        imu_(stream(seed, 1)),
        drift_(stream(seed, 2)),
        gnss_(stream(seed, 3)),
        log_(stream(seed, 4)) {
    b_g_ = table_.gyro.run_to_run * constants_.normal();
    b_a_ = vec3{table_.acc_x.run_to_run * constants_.normal(),
                table_.acc_y.run_to_run * constants_.normal(),
                table_.acc_z.run_to_run * constants_.normal()};
    dK0_ = table_.heading_offset * constants_.normal();
  }

  const sensor_table& table() const { return table_; }
  double gyro_bias() const { return b_g_; }                ///< true b_g(t) [rad/s]
  const vec3& accelerometer_bias() const { return b_a_; }  ///< true b_a(t) [m/s²]
  double heading_offset() const { return dK0_; }           ///< true dK0 [rad]

  /// Samples the instruments at t_k, then advances the Wiener biases to t_{k+1}:
  /// b_{k+1} = b_k + sqrt(Q) sqrt(dt_imu) N(0, 1).
  imu_sample measure(const truth_sample& truth) {
    imu_sample m;
    m.omega_z = truth.omega_z + b_g_ + table_.gyro.sample_sigma() * imu_.normal();
    m.W = truth.W + b_a_ +
          vec3{table_.acc_x.sample_sigma() * imu_.normal(),
               table_.acc_y.sample_sigma() * imu_.normal(),
               table_.acc_z.sample_sigma() * imu_.normal()};
    m.K_m = truth.kin.K + dK0_ + table_.heading_noise * imu_.normal();
    m.K_dot_m = truth.kin.K_dot + table_.heading_rate_noise * imu_.normal();
    const double s = std::sqrt(dt_imu);
    b_g_ += table_.gyro.sqrt_Q * s * drift_.normal();
    b_a_ += s * vec3{table_.acc_x.sqrt_Q * drift_.normal(), table_.acc_y.sqrt_Q * drift_.normal(),
                     table_.acc_z.sqrt_Q * drift_.normal()};
    return m;
  }

  /// GNSS velocity (0.3 m/s) and position (50 m per axis, in radians of phi and lambda).
  gnss_sample gnss(const truth_sample& truth) {
    gnss_sample z;
    z.v_N = truth.kin.v[0] + table_.gnss_velocity * gnss_.normal();
    z.v_E = truth.kin.v[2] + table_.gnss_velocity * gnss_.normal();
    z.phi = truth.phi + table_.gnss_position / R_earth * gnss_.normal();
    z.lambda =
        truth.lambda + table_.gnss_position / (R_earth * std::cos(truth.phi)) * gnss_.normal();
    return z;
  }

  /// Speed log: body-x speed through water (= over ground, no current) + N(0, 0.1²).
  double speed_log(const truth_sample& truth) {
    return truth.log + table_.speed_log * log_.normal();
  }

  /// Initial INS state at t = 0 (B§5), drawn from the constants stream after the biases. Call
  /// once, before the first measure(): the levelling sees the accelerometer bias at t = 0.
  initial_conditions initial(const truth_sample& truth) {
    initial_conditions ic;
    const double cpsi = std::cos(truth.kin.psi);
    ic.psi = truth.kin.psi + b_a_[0] / (g * cpsi) + table_.levelling_noise * constants_.normal();
    ic.v = truth.kin.v + vec3{table_.initial_velocity[0] * constants_.normal(),
                              table_.initial_velocity[1] * constants_.normal(),
                              table_.initial_velocity[2] * constants_.normal()};
    ic.phi = truth.phi + table_.initial_position / R_earth * constants_.normal();
    ic.lambda = truth.lambda +
                table_.initial_position / (R_earth * std::cos(truth.phi)) * constants_.normal();
    ic.h = truth.kin.h.x + table_.initial_height * constants_.normal();
    return ic;
  }

 private:
  /// An independent stream per error source, so that e.g. switching the log on does not change
  /// the IMU noise of a run.
  static std::uint64_t stream(std::uint64_t seed, std::uint64_t index) {
    std::uint64_t state = seed ^ (0xd1b54a32d192ed03ULL * (index + 1));
    return kf::detail::splitmix64(state);
  }

  sensor_table table_;
  kf::random_generator constants_, imu_, drift_, gnss_, log_;
  double b_g_ = 0;
  vec3 b_a_;
  double dK0_ = 0;
};

}  // namespace hydrofoil
