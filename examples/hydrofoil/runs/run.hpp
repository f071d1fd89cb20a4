// SPDX-License-Identifier: MIT
// One run of spec Part B end to end with one seed: truth, sensors, nominal algorithm and the
// article filter; recorded at the 1 Hz epochs after the update (truth, estimate and sigma of trim,
// height, AoA and every state, bias estimates, P_ii/P_ii(0)), with the tally of the updates
// (GNSS faults and the NIS gate: sim/faults.hpp). Plain data out, no I/O.
#pragma once

#include <cmath>
#include <cstddef>
#include <cstdint>
#include <optional>
#include <vector>

#include "hydrofoil/article/article_filter.hpp"
#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/article/nominal.hpp"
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
};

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

/// Runs one scenario with one seed.
inline run_result simulate(const run_options& o) {
  using ix = error_model::index;
  run_result out;
  out.options = o;
  const bool along_truth = o.linearize_on == run_options::linearization::truth;

  run_world world(o);
  truth_generator& truth = world.truth;
  sensors& instruments = world.instruments;
  nominal_algorithm nav(world.m0, world.ic);

  error_model model;
  model.table = instruments.table();
  model.F_variant = o.F_variant;
  model.sigma_hm = o.sigma_hm;
  const linearization_point p0 = along_truth ? truth_point(truth.sample()) : nav.state().point();
  article_filter filter(model, model.P0(p0.psi, p0.theta, p0.phi, o.p0), o.gate_probability);

  auto point = [&] { return along_truth ? truth_point(truth.sample()) : nav.state().point(); };
  const int last = run_world::last_step(o);
  out.epochs.reserve(static_cast<std::size_t>(last / steps_per_epoch));

  for (int k = 1; k <= last; ++k) {
    truth.advance();
    const truth_sample& ts = truth.sample();
    nav.step(instruments.measure(ts));
    filter.accumulate(along_truth ? ts.W : nav.state().f_b);
    if (k % steps_per_block == 0) filter.propagate(point());
    if (k % steps_per_epoch != 0) continue;

    // The fix (drawn every epoch, so that the noise does not depend on the faults), the log,
    // then one update: GNSS + height (+ log); without a fix, or when the gate rejected it, the
    // height pseudo-measurement (+ log) on its own.
    const double t = epoch_time(k);
    const std::optional<gnss_sample> fix = o.faults.deliver(t, instruments.gnss(ts));
    const std::optional<double> z_log =
        o.speed_log ? std::optional<double>(log_innovation(nav.state(), instruments.speed_log(ts)))
                    : std::nullopt;
    const linearization_point p = point();
    article_filter::estimate x;
    x.accepted = false;
    if (fix) {
      const kf::vector<5> z = gnss_innovation(nav.state(), *fix);
      x = z_log ? filter.update(z, *z_log, p) : filter.update(z, p);
      out.updates.add_gnss(x.accepted, o.faults.jumped(t));
    } else {
      ++out.updates.gnss_outage;
    }
    if (!x.accepted) {
      const double z_h = nav.state().h - 0.0;
      x = z_log ? filter.update_height(z_h, *z_log, p) : filter.update_height(z_h, p);
      out.updates.height.add(x.accepted);
    }
    if (x.accepted) nav.feedback(x.x, x.dtheta_total);

    // Record after the feedback: the estimate is the corrected nominal, P the posterior.
    const nominal_state& s = nav.state();
    const corrections& c = nav.correction();
    const linearization_point pr = point();
    epoch_estimate est{s.K, s.psi, s.theta, s.v, s.phi, s.h, s.lambda, s.alpha, {}};
    est.bias << c.b_g, c.b_a;
    error_model::state roll = model.k(pr);
    roll[ix::dtheta] += 1.0;
    out.epochs.push_back(
        record_epoch(k * dt_imu, ts, instruments, est, filter.P(), filter.P0(), model.a(pr), roll));
  }
  return out;
}

}  // namespace hydrofoil
