// SPDX-License-Identifier: MIT
// The soak's machinery (docs/soak.md), shared by its two translation units: soak_test.cpp (the
// four filters in double) and soak_float.cpp (three in float against their double twins and
// the double EKF). The cruise world, the checks at every GNSS epoch (Cholesky, symmetry, the
// physical ceiling, the envelope of the first hour, 10 sigma of the truth), the float lanes and
// the reports. Two units, because g++'s compile time grows faster than linearly with the Eigen
// types one unit instantiates, and the float filters are a second set of them.
#pragma once
#include <doctest/doctest.h>

#include <Eigen/Cholesky>
#include <Eigen/Eigenvalues>
#include <algorithm>
#include <array>
#include <chrono>
#include <cmath>
#include <cstdarg>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <ctime>
#include <fstream>
#include <limits>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>
#include <vector>

#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/kf_model/ins_model_float.hpp"
#include "hydrofoil/kf_model/measurements.hpp"
#include "hydrofoil/sim/cruise.hpp"
#include "hydrofoil/sim/sensors.hpp"
#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/sensor_table.hpp"
#include "kf/detail/square_root.hpp"
#include "kf/ekf.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/ukf.hpp"

#ifndef KF_SOAK_DEFAULT_HOURS
#define KF_SOAK_DEFAULT_HOURS 2
#endif

namespace soak {

using namespace hydrofoil;
using ix = ins_model::index;

constexpr int n = ins_model::size;
using state = ins_model::state;
using covariance = ins_model::covariance;
using clock_type = std::chrono::steady_clock;
constexpr double inf = std::numeric_limits<double>::infinity();
constexpr double nan = std::numeric_limits<double>::quiet_NaN();

// ---------------------------------------------------------------------------------------------
// The bounds, each with its reason.

/// Symmetry of P in double: |P_ij − P_ji| ≤ tol·sqrt(P_ii P_jj) (the 1e-12).
constexpr double asymmetry_bound = 1e-12;
/// Symmetry of a float P: kf's own tolerance for a covariance, 64 ε (kf::detail::
/// plausible_covariance); 1e-12 is below a float's resolution.
constexpr double float_asymmetry_bound =
    64 * static_cast<double>(std::numeric_limits<float>::epsilon());
/// The steady-state window the envelope is derived from: laps 2 and 3 of the 1200 s racetrack,
/// after the first lap's convergence (the velocity sigma settles within 600 s).
constexpr double window_begin = 1200.0, window_end = 3600.0;
/// Envelope after the window: sigma ≤ 2·max(window) — a periodic track gives periodic sigmas, so a
/// healthy filter stays at the window's maxima — and sigma ≥ min(window)·sqrt(window_end/t)/2:
/// a constant's information grows at most about linearly in time on a periodic track, so its sigma
/// falls no faster than 1/sqrt(t); the 2 is for the information rate rising while the other states
/// converge (measured: the heading offset's sigma falls by 5.07 from 1 h to 24 h, sqrt(24) = 4.9).
constexpr double envelope_ceiling_factor = 2.0;
constexpr double envelope_floor_factor = 2.0;
/// Runs shorter than this have no envelope (only the physical ceilings and P's checks).
constexpr double envelope_min_seconds = window_end + 900.0;
/// Ceiling of the trim and the vertical velocity, neither measured nor constant: twice their
/// initial sigma (the levelling's trim, 0.12°, and 0.2 m/s).
constexpr double unmeasured_ceiling_factor = 2.0;
/// A constant without process noise (heading and roll offsets): the predict keeps its variance and
/// an update lowers it, so sigma never rises from one epoch to the next beyond rounding (a
/// relative 1e-10, far above 100 predicts of double rounding; also the rounding allowance of the
/// Wiener biases' ceiling).
constexpr double constant_growth_tolerance = 1e-10;
/// The estimate may not leave its own sigma by more than this (a lost filter does, by orders).
constexpr double error_sigmas = 10.0;
/// Float against double: a float filter has broken down when its estimate differs from the double
/// filter's by more than one double sigma, or a sigma by more than a factor of 2.
constexpr double float_deviation_sigmas = 1.0;
constexpr double float_sigma_ratio = 2.0;
/// The absolute float frame runs for this long only: it breaks down within seconds.
constexpr double absolute_frame_seconds = 600.0;

/// How long a float filter must track its double twin (no breakdown) in the local and the scaled
/// frame [h]: a guard against regressions, below what scripts/soak measured (docs/soak.md; g++ 12
/// Release, seed 1): the float EKF never broke down in 24 h; the float SR-EKF at 1.13 h (local) and
/// 23.5 h (scaled); the float SR-UKF at 1.56 h (local) and 2.56 h (scaled).
struct float_life {
  double local_hours, scaled_hours;
};
constexpr float_life ekf_float_life{24.0, 24.0};
constexpr float_life sr_ekf_float_life{1.0, 20.0};
constexpr float_life sr_ukf_float_life{1.25, 1.75};

const std::array<const char*, n> state_names{"dK_acc", "psi", "dth_acc", "v_N",    "v_h",
                                             "v_E",    "phi", "h",       "lambda", "b_g",
                                             "b_x",    "b_y", "b_z"};

/// A display unit per state for the reports: degrees, m/s, metres on the ground, °/h and mg.
struct display_unit {
  double factor;
  const char* name;
};
const std::array<display_unit, n> units{display_unit{1 / deg, "deg"},
                                        {1 / deg, "deg"},
                                        {1 / deg, "deg"},
                                        {1, "m/s"},
                                        {1, "m/s"},
                                        {1, "m/s"},
                                        {R_earth, "m"},
                                        {1, "m"},
                                        {R_earth * std::cos(phi0), "m"},
                                        {hour / deg, "deg/h"},
                                        {1e3 / g, "mg"},
                                        {1e3 / g, "mg"},
                                        {1e3 / g, "mg"}};

/// The soak's length [s] from KF_SOAK_HOURS, else KF_SOAK_DEFAULT_HOURS (tests/CMakeLists.txt: 2 h
/// in optimised builds, 0.1 h in the sanitizer and debug builds), in whole GNSS epochs.
inline double soak_seconds() {
  const char* s = std::getenv("KF_SOAK_HOURS");
  if (s == nullptr || *s == '\0') return std::round(KF_SOAK_DEFAULT_HOURS * hour);
  char* end = nullptr;
  const double h = std::strtod(s, &end);
  if (end == s || *end != '\0' || !(h > 0) || h > 1000)
    throw std::invalid_argument(
        std::string("KF_SOAK_HOURS must be a number of hours in (0, 1000], not '") + s + "'");
  const double epoch = steps_per_epoch * dt_imu;  // 1 s
  return std::max(std::round(h * hour / epoch), 1.0) * epoch;
}

inline std::string format(const char* fmt, ...) __attribute__((format(printf, 1, 2)));
inline std::string format(const char* fmt, ...) {
  va_list args;
  va_start(args, fmt);
  char buffer[512];
  std::vsnprintf(buffer, sizeof buffer, fmt, args);
  va_end(args);
  return buffer;
}

/// Prints a report and, with KF_SOAK_REPORT=<dir>, writes it to <dir>/<name>.txt.
inline void publish(const std::string& name, const std::string& text) {
  std::fputs(text.c_str(), stdout);
  std::fflush(stdout);
  if (const char* dir = std::getenv("KF_SOAK_REPORT"); dir != nullptr && *dir != '\0') {
    std::ofstream out(std::string(dir) + "/" + name + ".txt");
    out << text;
    if (!out) throw std::runtime_error("cannot write the soak report to " + std::string(dir));
  }
}

// ---------------------------------------------------------------------------------------------
// The world: truth and instruments of the cruise, the INS start, the double models.

struct cruise_world {
  cruise_truth truth;
  sensors instruments;
  initial_conditions ic;
  imu_sample m0;
  imu_sample last;

  explicit cruise_world(std::uint64_t seed)
      : instruments(sensor_table::article(), seed),
        ic(instruments.initial(truth.sample())),
        m0(instruments.measure(truth.sample())),
        last(m0) {}

  /// Advances the truth by one IMU period: the one-sample block of the next predict.
  imu_block step() {
    truth.advance();
    imu_block b;
    b.previous = last;
    b.push(instruments.measure(truth.sample()));
    last = b.last();
    return b;
  }
  gnss_sample fix() { return instruments.gnss(truth.sample()); }

  state x0() const {
    state x = state::Zero();
    x[ix::psi] = ic.psi;
    x.segment<3>(ix::vN) = ic.v;
    x[ix::phi] = ic.phi;
    x[ix::h] = ic.h;
    x[ix::lambda] = ic.lambda;
    return x;
  }
  ins_model_analytic model() const {
    ins_model_analytic m;
    m.table = instruments.table();
    return m;
  }
  covariance P0() const { return model().P0(x0(), m0); }
  gnss_fix_measurement gnss_model() const { return {instruments.table(), 0.2}; }

  /// The true value of every state but the roll offset, whose truth is not defined: the roll
  /// formula takes the raw z accelerometer, so dth_acc absorbs b_z/g and the waves' heave.
  state truth_state() const {
    const truth_sample& s = truth.sample();
    state x;
    x << instruments.heading_offset(), s.kin.psi, 0.0, s.kin.v, s.phi, s.kin.h.x, s.lambda,
        instruments.gyro_bias(), instruments.accelerometer_bias();
    return x;
  }
};

// ---------------------------------------------------------------------------------------------
// What one epoch's P says.

struct covariance_health {
  bool cholesky = false;  ///< LLT in the filter's own precision succeeded
  double asymmetry = 0;   ///< max |P_ij − P_ji| / sqrt(P_ii P_jj)
  double margin = 0;      ///< smallest eigenvalue of the correlation matrix (≤ 1; 0: singular)
};

template <class Scalar>
covariance_health inspect(const kf::matrix<n, n, Scalar>& P_own) {
  covariance_health hlt;
  hlt.cholesky = Eigen::LLT<kf::matrix<n, n, Scalar>>(P_own).info() == Eigen::Success;
  const covariance P = P_own.template cast<double>();
  for (int j = 0; j < n; ++j)
    for (int i = j + 1; i < n; ++i)
      hlt.asymmetry =
          std::max(hlt.asymmetry, std::abs(P(i, j) - P(j, i)) / std::sqrt(P(i, i) * P(j, j)));
  const state d = P.diagonal().cwiseSqrt().cwiseInverse();
  const covariance correlation = d.asDiagonal() * P * d.asDiagonal();
  hlt.margin = Eigen::SelfAdjointEigenSolver<covariance>(correlation, Eigen::EigenvaluesOnly)
                   .eigenvalues()[0];
  return hlt;
}

/// The first few violations of a run, and how many there were.
struct violations {
  std::vector<std::string> first;
  long long count = 0;
  void add(std::string what) {
    if (first.size() < 8) first.push_back(std::move(what));
    ++count;
  }
  std::string summary() const {
    std::string s = std::to_string(count) + " violation(s)";
    for (const std::string& v : first) s += "\n  " + v;
    return s;
  }
};

// ---------------------------------------------------------------------------------------------
// The double soak of one filter.

struct double_soak {
  std::string filter;
  double seconds_simulated = 0;
  long long predicts = 0, updates = 0;
  double wall = 0, cpu = 0;  ///< the whole run, wall and CPU time [s]
  double filter_wall = 0;    ///< the filter's predict and update only (wall) [s]
  violations bad;
  std::string rejection;  ///< a rejected step, if any
  long long cholesky_failures = 0;
  double worst_asymmetry = 0, t_worst_asymmetry = 0;
  double min_margin = inf, t_min_margin = 0, min_margin_late = inf;
  bool envelope = false;
  state sigma0, ceiling, window_lo, window_hi, late_lo, late_hi, floor_end, max_error;
  state max_constant_growth = state::Zero();
  double roll_error_first_hour = 0, roll_error_last_hour = 0;  ///< max |roll error| [rad]
};

/// The physical ceiling of each sigma at time t (every epoch): measured states the fix's own
/// sigma (a posterior is never worse than the measurement alone), Wiener biases sqrt(P0 + q t),
/// trim and vertical velocity twice their P0 sigma; the constants are checked for monotonicity.
inline state physical_ceiling(const state& sigma0, const sensor_table& table,
                              const kf::matrix<5, 5>& R, double t) {
  state c = state::Constant(inf);
  c[ix::vN] = std::sqrt(R(0, 0));
  c[ix::vE] = std::sqrt(R(1, 1));
  c[ix::phi] = std::sqrt(R(2, 2));
  c[ix::h] = std::sqrt(R(3, 3));
  c[ix::lambda] = std::sqrt(R(4, 4));
  const std::array<double, 4> q{table.gyro.sqrt_Q, table.acc_x.sqrt_Q, table.acc_y.sqrt_Q,
                                table.acc_z.sqrt_Q};
  for (int i = 0; i < 4; ++i)
    c[ix::b_g + i] = std::sqrt(sigma0[ix::b_g + i] * sigma0[ix::b_g + i] + q[i] * q[i] * t) *
                     (1 + constant_growth_tolerance);
  c[ix::psi] = unmeasured_ceiling_factor * sigma0[ix::psi];
  c[ix::vh] = unmeasured_ceiling_factor * sigma0[ix::vh];
  return c;
}

template <class Filter, class Model>
double_soak run_double(const std::string& name, const Model& model, double T) {
  double_soak r;
  r.filter = name;
  r.seconds_simulated = T;
  cruise_world w(1);
  const gnss_fix_measurement fix = w.gnss_model();
  const covariance P0 = w.P0();
  r.sigma0 = P0.diagonal().cwiseSqrt();
  r.window_lo.setConstant(inf);
  r.window_hi.setZero();
  r.late_lo.setConstant(inf);
  r.late_hi.setZero();
  r.max_error.setZero();
  r.ceiling.setZero();
  Filter f(model, w.x0(), P0);
  state sigma_prev = r.sigma0;
  const long long steps = std::llround(T / dt_imu);
  const auto start = clock_type::now();
  const std::clock_t cpu_start = std::clock();
  clock_type::duration in_filter{};
  for (long long k = 1; k <= steps; ++k) {
    const imu_block b = w.step();
    const double t = static_cast<double>(k) * dt_imu;
    const auto t0 = clock_type::now();
    const kf::predict_result p = f.predict(b, dt_imu);
    in_filter += clock_type::now() - t0;
    ++r.predicts;
    if (!p) {
      r.rejection = format("predict rejected at t = %.2f s: %s", t,
                           std::string(kf::to_string(p.status)).c_str());
      break;
    }
    if (k % steps_per_epoch != 0) continue;
    const gnss_fix_measurement::measurement z = gnss_fix_measurement::from(w.fix());
    const auto t1 = clock_type::now();
    const auto u = f.update(fix, z);
    in_filter += clock_type::now() - t1;
    ++r.updates;
    if (!u) {
      r.rejection = format("GNSS update rejected at t = %.0f s: %s", t,
                           std::string(kf::to_string(u.status)).c_str());
      break;
    }

    const covariance P = f.P();
    const covariance_health hlt = inspect(P);
    if (!hlt.cholesky) {
      if (r.cholesky_failures++ == 0) r.bad.add(format("t = %.0f s: Cholesky of P failed", t));
    }
    if (hlt.asymmetry > r.worst_asymmetry) {
      r.worst_asymmetry = hlt.asymmetry;
      r.t_worst_asymmetry = t;
    }
    if (hlt.asymmetry > asymmetry_bound)
      r.bad.add(format("t = %.0f s: asymmetry %.3g > %.0e", t, hlt.asymmetry, asymmetry_bound));
    if (hlt.margin < r.min_margin) {
      r.min_margin = hlt.margin;
      r.t_min_margin = t;
    }
    if (t > window_end) r.min_margin_late = std::min(r.min_margin_late, hlt.margin);

    const state sigma = P.diagonal().cwiseSqrt();
    const state ceiling = physical_ceiling(r.sigma0, w.instruments.table(), fix.R(f.x()), t);
    for (int i = 0; i < n; ++i) {
      if (!(sigma[i] <= ceiling[i]))
        r.bad.add(format("t = %.0f s: sigma(%s) = %.4g above its ceiling %.4g", t, state_names[i],
                         sigma[i], ceiling[i]));
      if (std::isfinite(ceiling[i])) r.ceiling[i] = std::max(r.ceiling[i], ceiling[i]);
    }
    for (const int i : {int(ix::dK_acc), int(ix::dth_acc)}) {
      const double growth = sigma[i] / sigma_prev[i] - 1;
      r.max_constant_growth[i] = std::max(r.max_constant_growth[i], growth);
      if (growth > constant_growth_tolerance)
        r.bad.add(format("t = %.0f s: sigma(%s) rose by %.3g (no process noise)", t, state_names[i],
                         growth));
    }
    sigma_prev = sigma;

    if (t >= window_begin && t <= window_end) {
      r.window_lo = r.window_lo.cwiseMin(sigma);
      r.window_hi = r.window_hi.cwiseMax(sigma);
    }
    if (t > window_end && T >= envelope_min_seconds) {
      r.envelope = true;
      r.late_lo = r.late_lo.cwiseMin(sigma);
      r.late_hi = r.late_hi.cwiseMax(sigma);
      const state hi = envelope_ceiling_factor * r.window_hi;
      const state lo = r.window_lo * std::sqrt(window_end / t) / envelope_floor_factor;
      for (int i = 0; i < n; ++i)
        if (!(sigma[i] <= hi[i] && sigma[i] >= lo[i]))
          r.bad.add(format("t = %.0f s: sigma(%s) = %.4g outside the envelope [%.4g, %.4g]", t,
                           state_names[i], sigma[i], lo[i], hi[i]));
    }

    const state e = (f.x() - w.truth_state()).cwiseAbs().cwiseQuotient(sigma);
    for (int i = 0; i < n; ++i) {
      if (i == ix::dth_acc) continue;
      r.max_error[i] = std::max(r.max_error[i], e[i]);
      if (!(e[i] <= error_sigmas))
        r.bad.add(format("t = %.0f s: error of %s is %.3g sigma", t, state_names[i], e[i]));
    }
    // The roll output (A§2 step 3), reported: it comes from the roll formula, whose offset dth_acc
    // has no process noise, so a drift of it over the day would show here.
    const double roll_error = std::abs(ins_roll(f.x(), w.last) - w.truth.sample().kin.theta);
    if (t <= hour) r.roll_error_first_hour = std::max(r.roll_error_first_hour, roll_error);
    if (t > T - hour) r.roll_error_last_hour = std::max(r.roll_error_last_hour, roll_error);
  }
  r.wall = std::chrono::duration<double>(clock_type::now() - start).count();
  r.cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;
  r.filter_wall = std::chrono::duration<double>(in_filter).count();
  r.floor_end = r.window_lo * std::sqrt(window_end / T) / envelope_floor_factor;
  return r;
}

inline std::string report(const double_soak& r) {
  std::string s;
  s += format("== soak %s: %.4g h of cruise, %lld predicts, %lld GNSS updates\n", r.filter.c_str(),
              r.seconds_simulated / hour, r.predicts, r.updates);
  s += format(
      "   time %.1f s (CPU %.1f s); in the filter %.1f s, %.2f us per step (the rest: truth, "
      "sensors, checks)\n",
      r.wall, r.cpu, r.filter_wall, 1e6 * r.filter_wall / static_cast<double>(r.predicts));
  if (!r.rejection.empty()) s += "   REJECTED: " + r.rejection + "\n";
  s += format(
      "   P: Cholesky failed at %lld of %lld epochs; worst asymmetry %.3g (t = %.0f s, bound "
      "%.0e)\n",
      r.cholesky_failures, r.updates, r.worst_asymmetry, r.t_worst_asymmetry, asymmetry_bound);
  s += format(
      "   SPD margin (smallest eigenvalue of the correlation matrix): %.3g at t = %.0f s, %.3g "
      "after the first hour\n",
      r.min_margin, r.t_min_margin, r.min_margin_late);
  s += format("   roll output: max |error| %.3f deg in the first hour, %.3f deg in the last\n",
              r.roll_error_first_hour / deg, r.roll_error_last_hour / deg);
  s += format("   %-7s %-5s %10s %10s %10s %10s %10s %10s %10s %8s\n", "state", "unit", "sigma0",
              "window lo", "window hi", "later min", "later max", "floor(T)", "ceiling", "|e|/sig");
  for (int i = 0; i < n; ++i) {
    const double u = units[i].factor;
    const double ceil = r.ceiling[i] > 0 ? r.ceiling[i] * u : nan;
    s += format("   %-7s %-5s %10.4g %10.4g %10.4g %10.4g %10.4g %10.4g %10.4g %8.2f\n",
                state_names[i], units[i].name, r.sigma0[i] * u, r.window_lo[i] * u,
                r.window_hi[i] * u, r.envelope ? r.late_lo[i] * u : nan,
                r.envelope ? r.late_hi[i] * u : nan, r.envelope ? r.floor_end[i] * u : nan, ceil,
                i == ix::dth_acc ? nan : r.max_error[i]);
  }
  s += format(
      "   constants' largest sigma rise between epochs: dK_acc %.2g, dth_acc %.2g (bound %.0e)\n",
      r.max_constant_growth[ix::dK_acc], r.max_constant_growth[ix::dth_acc],
      constant_growth_tolerance);
  s += format("   envelope (after 1 h: [min(window) sqrt(1 h/t)/%.0f, %.0f max(window)]): %s\n",
              envelope_floor_factor, envelope_ceiling_factor,
              r.envelope ? "checked" : "not checked (run shorter than 1.25 h)");
  s += "   " + r.bad.summary() + "\n";
  return s;
}

template <class Filter, class Model>
void soak_double(const std::string& id, const std::string& name, const Model& model) {
  const double T = soak_seconds();
  const double_soak r = run_double<Filter>(name, model, T);
  publish(id, report(r));
  CHECK_MESSAGE(r.rejection.empty(), r.rejection);
  CHECK(r.predicts == std::llround(T / dt_imu));
  CHECK(r.cholesky_failures == 0);
  CHECK(r.worst_asymmetry <= asymmetry_bound);
  CHECK(r.min_margin > 0);
  CHECK_MESSAGE(r.bad.count == 0, r.bad.summary());
  if (T >= envelope_min_seconds) CHECK(r.envelope);
}

// ---------------------------------------------------------------------------------------------
// Float against double.

/// How far a float filter is from one double filter: the estimate in double sigmas, the sigma
/// ratio, and the first epoch at which it left them (breakdown).
struct comparison {
  state max_deviation = state::Zero();                              ///< |x_f − x_d| / sigma_d
  state ratio_lo = state::Constant(inf), ratio_hi = state::Zero();  ///< sigma_f / sigma_d
  double breakdown_t = nan;
  std::string breakdown;  ///< the first criterion that failed, with the state

  void add(double t, const state& x_f, const state& sigma_f, const state& x_d,
           const state& sigma_d) {
    const state dev = (x_f - x_d).cwiseAbs().cwiseQuotient(sigma_d);
    const state ratio = sigma_f.cwiseQuotient(sigma_d);
    for (int i = 0; i < n; ++i) {
      max_deviation[i] = std::max(max_deviation[i], dev[i]);
      ratio_lo[i] = std::min(ratio_lo[i], ratio[i]);
      ratio_hi[i] = std::max(ratio_hi[i], ratio[i]);
      if (!(dev[i] <= float_deviation_sigmas))
        note(t, format("estimate of %s %.2f sigma away", state_names[i], dev[i]));
      if (!(ratio[i] <= float_sigma_ratio && ratio[i] >= 1 / float_sigma_ratio))
        note(t, format("sigma of %s %.3g times the double one", state_names[i], ratio[i]));
    }
  }
  void note(double t, const std::string& what) {
    if (!breakdown.empty()) return;
    breakdown_t = t;
    breakdown = what;
  }
  bool broke_down() const { return !breakdown.empty(); }
};

/// One float filter in one frame, stepped in lockstep with the double filters.
template <class FloatFilter>
struct float_lane {
  std::string frame;
  double stop_after;  ///< simulated seconds this lane runs
  ins_model_float model;
  gnss_fix_measurement_float fix;
  FloatFilter filter;
  bool running = true;
  std::string rejection;
  long long predicts = 0;
  double filter_wall = 0;
  long long cholesky_failures = 0;
  double worst_asymmetry = 0, min_margin = inf;
  violations bad;     ///< the float P's health: SPD and symmetry at every epoch
  comparison twin;    ///< against the same filter in double: what float costs
  comparison to_ekf;  ///< against the double EKF

  float_lane(std::string frame_name, double stop, const ins_model_analytic& m,
             const gnss_fix_measurement& g, const float_frame& fr, const state& x0,
             const covariance& P0)
      : frame(std::move(frame_name)),
        stop_after(stop),
        model{m, fr},
        fix{g, fr},
        filter(model, fr.to_float(x0), fr.covariance_to_float(P0)) {}

  void predict(const imu_block& b, double t) {
    if (!running) return;
    const auto t0 = clock_type::now();
    const kf::predict_result p = filter.predict(b, static_cast<float>(dt_imu));
    filter_wall += std::chrono::duration<double>(clock_type::now() - t0).count();
    ++predicts;
    if (!p) reject(t, format("predict rejected at t = %.2f s: %s", t, name_of(p.status).c_str()));
  }

  void update(const gnss_sample& z, double t, const state& x_twin, const covariance& P_twin,
              const state& x_ekf, const covariance& P_ekf) {
    if (!running) return;
    const auto t0 = clock_type::now();
    const auto u = filter.update(fix, fix.from(z));
    filter_wall += std::chrono::duration<double>(clock_type::now() - t0).count();
    if (!u) {
      reject(t, format("GNSS update rejected at t = %.0f s: %s", t, name_of(u.status).c_str()));
      return;
    }
    const auto P_f = filter.P();
    const covariance_health hlt = inspect(P_f);
    if (!hlt.cholesky && cholesky_failures++ == 0) {
      bad.add(format("t = %.0f s: float Cholesky of P failed", t));
      twin.note(t, "float Cholesky of P failed (not SPD)");
      to_ekf.note(t, "float Cholesky of P failed (not SPD)");
    }
    worst_asymmetry = std::max(worst_asymmetry, hlt.asymmetry);
    if (hlt.asymmetry > float_asymmetry_bound)
      bad.add(format("t = %.0f s: asymmetry %.3g > %.2g", t, hlt.asymmetry, float_asymmetry_bound));
    min_margin = std::min(min_margin, hlt.margin);

    const state x_f = model.frame.to_double(filter.x());
    const state sigma_f = model.frame.covariance_to_double(P_f).diagonal().cwiseSqrt();
    twin.add(t, x_f, sigma_f, x_twin, P_twin.diagonal().cwiseSqrt());
    to_ekf.add(t, x_f, sigma_f, x_ekf, P_ekf.diagonal().cwiseSqrt());
    if (t >= stop_after) running = false;
  }

  void reject(double t, const std::string& what) {
    rejection = what;
    twin.note(t, what);
    to_ekf.note(t, what);
    running = false;
  }
  static std::string name_of(kf::status s) { return std::string(kf::to_string(s)); }
};

inline std::string breakdown_line(const char* against, const comparison& c) {
  if (!c.broke_down())
    return format(
        "     against %-11s no breakdown (within %.0f sigma, sigma within a factor %.0f)\n",
        against, float_deviation_sigmas, float_sigma_ratio);
  return format("     against %-11s BREAKS DOWN at t = %.0f s (%.2f h): %s\n", against,
                c.breakdown_t, c.breakdown_t / hour, c.breakdown.c_str());
}

template <class Lane>
std::string lane_report(const Lane& l, const char* twin_name) {
  std::string s;
  s += format("   frame %-8s %.2f h, %lld predicts, filter %.1f s (%.2f us per step)\n",
              l.frame.c_str(), static_cast<double>(l.predicts) * dt_imu / hour, l.predicts,
              l.filter_wall, 1e6 * l.filter_wall / static_cast<double>(std::max(l.predicts, 1LL)));
  s += format(
      "     float P: Cholesky failed at %lld epochs, worst asymmetry %.3g (bound %.2g), "
      "SPD margin %.3g\n",
      l.cholesky_failures, l.worst_asymmetry, float_asymmetry_bound, l.min_margin);
  if (!l.rejection.empty()) s += "     REJECTED: " + l.rejection + "\n";
  s += breakdown_line(twin_name, l.twin);
  s += breakdown_line("double EKF", l.to_ekf);
  s += format("     %-7s %14s %20s %14s %20s\n", "state", "|dx|/sig twin", "sigma ratio twin",
              "|dx|/sig EKF", "sigma ratio EKF");
  for (int i = 0; i < n; ++i)
    s += format("     %-7s %14.3g      [%5.3f, %5.3f] %14.3g      [%5.3f, %5.3f]\n", state_names[i],
                l.twin.max_deviation[i], l.twin.ratio_lo[i], l.twin.ratio_hi[i],
                l.to_ekf.max_deviation[i], l.to_ekf.ratio_lo[i], l.to_ekf.ratio_hi[i]);
  return s;
}

/// The float filter FloatFilter in three frames (absolute for its first 600 s, local and scaled
/// for the whole run) in lockstep, on the same samples, with its double twin Twin (the same
/// filter over twin_model) and the double EKF.
template <class FloatFilter, class Twin, class TwinModel>
void soak_float(const std::string& id, const std::string& name, const std::string& twin_name,
                const TwinModel& twin_model, const float_life& life) {
  using reference_type = kf::ekf<ins_model_analytic>;
  constexpr bool twin_is_reference = std::is_same_v<Twin, reference_type>;
  const double T = soak_seconds();
  cruise_world w(1);
  const ins_model_analytic model = w.model();
  const gnss_fix_measurement fix = w.gnss_model();
  const state x0 = w.x0();
  const covariance P0 = w.P0();
  reference_type reference(model, x0, P0);
  Twin twin(twin_model, x0, P0);
  using lane = float_lane<FloatFilter>;
  std::array<lane, 3> lanes{lane{"absolute", std::min(T, absolute_frame_seconds), model, fix,
                                 float_frame::absolute(), x0, P0},
                            lane{"local", T, model, fix, float_frame::local(x0), x0, P0},
                            lane{"scaled", T, model, fix, float_frame::scaled(x0, P0), x0, P0}};
  const auto start = clock_type::now();
  const std::clock_t cpu_start = std::clock();
  std::string double_rejection;
  const long long steps = std::llround(T / dt_imu);
  for (long long k = 1; k <= steps && double_rejection.empty(); ++k) {
    const imu_block b = w.step();
    const double t = static_cast<double>(k) * dt_imu;
    if (!reference.predict(b, dt_imu)) double_rejection = format("t = %.2f s: EKF predict", t);
    if constexpr (!twin_is_reference)
      if (!twin.predict(b, dt_imu)) double_rejection = format("t = %.2f s: twin predict", t);
    for (lane& l : lanes) l.predict(b, t);
    if (k % steps_per_epoch != 0) continue;
    const gnss_sample z = w.fix();
    if (!reference.update(fix, gnss_fix_measurement::from(z)))
      double_rejection = format("t = %.0f s: EKF update", t);
    if constexpr (!twin_is_reference)
      if (!twin.update(fix, gnss_fix_measurement::from(z)))
        double_rejection = format("t = %.0f s: twin update", t);
    const Twin& d = [&]() -> const Twin& {
      if constexpr (twin_is_reference)
        return reference;
      else
        return twin;
    }();
    const covariance P_twin = d.P(), P_ekf = reference.P();
    for (lane& l : lanes) l.update(z, t, d.x(), P_twin, reference.x(), P_ekf);
  }
  const double wall = std::chrono::duration<double>(clock_type::now() - start).count();
  const double cpu = static_cast<double>(std::clock() - cpu_start) / CLOCKS_PER_SEC;

  std::string s = format(
      "== soak in float: %s against its double twin %s and the double kf::ekf, %.4g h of cruise, "
      "%.1f s (CPU %.1f s)\n",
      name.c_str(), twin_name.c_str(), T / hour, wall, cpu);
  for (const lane& l : lanes) s += lane_report(l, "double twin");
  publish(id, s);

  REQUIRE_MESSAGE(double_rejection.empty(),
                  "a double filter rejected a step: " << double_rejection);
  const lane& absolute = lanes[0];
  const lane& local = lanes[1];
  const lane& scaled = lanes[2];
  // Absolute latitude and longitude in float: the position stops between fixes
  // (kf_model/ins_model_float.hpp), and it is the position that leaves the double filter first.
  CHECK(absolute.twin.broke_down());
  const bool position_first =
      absolute.twin.breakdown.find("estimate of phi") != std::string::npos ||
      absolute.twin.breakdown.find("estimate of lambda") != std::string::npos;
  CHECK_MESSAGE(position_first, absolute.twin.breakdown);
  // Local and scaled frames: every step accepted, P SPD and symmetric in float at every epoch.
  for (const lane* l : {&local, &scaled}) {
    CAPTURE(l->frame);
    CHECK_MESSAGE(l->rejection.empty(), l->rejection);
    CHECK(l->predicts == steps);
    CHECK(l->cholesky_failures == 0);
    CHECK_MESSAGE(l->bad.count == 0, l->bad.summary());
  }
  // Each tracks its double twin at least as long as documented (float_life).
  const std::array<std::pair<const lane*, double>, 2> lives{
      {{&local, life.local_hours}, {&scaled, life.scaled_hours}}};
  for (const auto& entry : lives) {
    const lane& l = *entry.first;
    const double hours = entry.second;
    CAPTURE(l.frame);
    CAPTURE(hours);
    CHECK_MESSAGE(!(l.twin.breakdown_t <= hours * hour),
                  "t = " << l.twin.breakdown_t << " s: " << l.twin.breakdown);
  }
}

}  // namespace soak
