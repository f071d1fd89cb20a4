// SPDX-License-Identifier: MIT
// What one run of spec Part B is and what it leaves, for every filter alike: its options (the
// case description of one seed), the truth and instruments it runs in, and its records at the
// 1 Hz epochs after the update (truth, estimate and sigma of trim, height, AoA and every state,
// bias estimates, P_ii/P_ii(0)) with the tally of the updates (GNSS faults and the NIS gate:
// sim/faults.hpp). The filters that fill them are article_run.hpp's and kf_run.hpp's. Plain data,
// no I/O.
#pragma once

#include <atomic>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <vector>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/sim/faults.hpp"
#include "hydrofoil/sim/scenario.hpp"
#include "hydrofoil/sim/sensors.hpp"

namespace hydrofoil {

/// What one run does.
struct run_options {
  enum class linearization { estimate, truth };  ///< EKF, or covariance analysis along the truth
  scenario trajectory = scenario::fast();
  std::uint64_t seed = 1;
  sensor_table::reading reading = sensor_table::reading::A;
  error_model::variant F_variant = error_model::variant::coupled;
  error_model::p0_mode p0 = error_model::p0_mode::derived;
  linearization linearize_on = linearization::estimate;
  bool speed_log = false;
  double sigma_hm = 0.2;  ///< height pseudo-measurement sigma [m]
  double t_end = T_end;   ///< last epoch [s] (whole seconds)
  gnss_faults faults;     ///< GNSS outages and position jumps (none: the fault-free run)
  /// NIS gate of every update: 0 (off) or p in (0, 1), kf::filter_options::gate_probability.
  double gate_probability = 0;
  /// Raised by a signal (SIGINT, SIGTERM, SIGHUP, SIGPIPE): the run stops within ~10 s of
  /// simulated time by throwing `interrupted` (no result), instead of finishing first.
  const std::atomic<bool>* stop = nullptr;
};

/// Thrown when a run or a campaign stops at a raised stop flag: nothing is reported.
struct interrupted : std::exception {
  const char* what() const noexcept override { return "interrupted"; }
};

/// Throws `interrupted` when the run's stop flag is raised. The simulation loops call it every
/// 1024 IMU steps (10 s of the simulated run, milliseconds of the real one).
inline void check_stop(const run_options& o, int step) {
  if ((step & 1023) == 0 && o.stop != nullptr && o.stop->load(std::memory_order_relaxed))
    throw interrupted{};
}

/// One 1 Hz epoch, after the update and the feedback. Angles in rad, SI units.
struct epoch {
  double t = 0;
  double trim_true = 0, trim_est = 0, trim_sigma = 0;
  double height_true = 0, height_est = 0, height_sigma = 0;
  double aoa_true = 0, aoa_est = 0, aoa_sigma = 0, aoa_sigma_diagformula = 0;
  /// Actual error per state: computed − true for navigation states (roll: the total roll error),
  /// true − estimated bias for states 10-13 (the residual the filter estimates).
  error_model::state error = error_model::state::Zero();
  /// Filter sigma per state: sqrt(P_ii); for the roll the sigma of x3 + k·x.
  error_model::state sigma = error_model::state::Zero();
  error_model::state var_ratio = error_model::state::Zero();  ///< P_ii(t)/P_ii(0)
  kf::vector<4> bias_est = kf::vector<4>::Zero();             ///< [b_g, b_x, b_y, b_z] estimated
  kf::vector<4> bias_true = kf::vector<4>::Zero();            ///< the simulated truth
};

/// The time series of one run.
struct run_result {
  run_options options;
  std::vector<epoch> epochs;
  update_counts updates;  ///< what the 1 Hz updates did
};

/// The 1 Hz epoch of IMU sample k (a multiple of steps_per_epoch), in whole seconds: the time the
/// fault windows are compared with.
inline double epoch_time(int k) { return static_cast<double>(k / steps_per_epoch); }

/// The linearization point of the truth sample (true rates and true specific force).
inline linearization_point truth_point(const truth_sample& s) {
  return {s.kin.K, s.kin.psi, s.kin.theta, s.kin.K_dot, s.kin.psi_dot, s.kin.v, s.phi, s.W};
}

/// The truth and the instruments of one run (shared by every filter that runs it): the INS start
/// at t = 0 is drawn before the first IMU sample, since the levelling sees the bias at t = 0.
struct run_world {
  truth_generator truth;
  sensors instruments;
  initial_conditions ic;
  imu_sample m0;  ///< the IMU sample at t = 0

  explicit run_world(const run_options& o)
      : truth(o.trajectory),
        instruments(sensor_table::article(o.reading), o.seed),
        ic(instruments.initial(truth.sample())),
        m0(instruments.measure(truth.sample())) {}

  /// The last IMU sample index of the run.
  static int last_step(const run_options& o) {
    return static_cast<int>(std::lround(o.t_end / dt_imu));
  }
};

/// A filter's navigation solution at one epoch, as the records read it.
struct epoch_estimate {
  double K = 0, psi = 0, theta = 0;  ///< heading, trim, roll [rad]
  vec3 v = vec3::Zero();
  double phi = 0, h = 0, lambda = 0;
  double alpha = 0;                            ///< angle of attack [rad]
  kf::vector<4> bias = kf::vector<4>::Zero();  ///< [b_g, b_x, b_y, b_z] estimated
};

/// One epoch's record from the truth, the estimate and the filter's P (13 × 13 in the order of
/// the article's states; only its diagonal and quadratic forms are read, so the states' signs may
/// be either convention) with the gradients of the AoA (a) and of the total roll, in P's signs.
inline epoch record_epoch(double t, const truth_sample& ts, const sensors& instruments,
                          const epoch_estimate& s, const error_model::matrix& P,
                          const error_model::matrix& P0, const error_model::state& a,
                          const error_model::state& roll) {
  using ix = error_model::index;
  epoch e;
  e.t = t;
  e.trim_true = ts.kin.psi;
  e.trim_est = s.psi;
  e.trim_sigma = std::sqrt(P(ix::dpsi, ix::dpsi));
  e.height_true = ts.kin.h.x;
  e.height_est = s.h;
  e.height_sigma = std::sqrt(P(ix::dh, ix::dh));
  e.aoa_true = ts.alpha;
  e.aoa_est = s.alpha;
  e.aoa_sigma = error_model::sigma_aoa(a, P);
  e.aoa_sigma_diagformula = error_model::sigma_aoa_diagformula(a, P);
  e.bias_est = s.bias;
  e.bias_true << instruments.gyro_bias(), instruments.accelerometer_bias();
  e.error << s.K - ts.kin.K, s.psi - ts.kin.psi, s.theta - ts.kin.theta, s.v - ts.kin.v,
      s.phi - ts.phi, s.h - ts.kin.h.x, s.lambda - ts.lambda, e.bias_true - e.bias_est;
  e.sigma = P.diagonal().cwiseSqrt();
  e.sigma[ix::dtheta] = std::sqrt(roll.dot(P * roll));
  e.var_ratio = P.diagonal().cwiseQuotient(P0.diagonal());
  return e;
}

}  // namespace hydrofoil
