// SPDX-License-Identifier: MIT
// One pass of a kf filter over a recording: the strapdown model (model/strapdown.hpp) predicted
// through every IMU sample and split at every GNSS epoch, so that each fix is fused at its own
// time stamp; the fixes (withheld inside the simulated outages), the stops' zero-velocity and
// zero-rate updates and the car's non-holonomic constraint fused at the epochs; the attitude
// levelled from the accelerometers and its yaw taken from the GNSS course once the vehicle moves;
// and, on request, the RTS smoother over the whole pass. The same template runs kf::ekf, kf::ukf,
// kf::sr_ekf and kf::sr_ukf (runs/run_<filter>.cpp compile one each).
#pragma once

#include <chrono>
#include <cmath>
#include <cstddef>
#include <functional>
#include <initializer_list>
#include <kf/chi_square.hpp>
#include <kf/detail/model_access.hpp>
#include <kf/error_budget.hpp>
#include <kf/forward_pass.hpp>
#include <kf/rts_smoother.hpp>
#include <kf/so3.hpp>
#include <map>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "gnss_ins/data/recording.hpp"
#include "gnss_ins/earth/wgs84.hpp"
#include "gnss_ins/model/aiding.hpp"
#include "gnss_ins/model/strapdown.hpp"

namespace gnss_ins::runs {

/// A simulated GNSS outage: the fixes with start_s ≤ t ≤ end_s (seconds from the first epoch) are
/// withheld from the filter and kept for scoring.
struct outage {
  double start_s = 0;
  double end_s = 0;
};

/// The data card's standard test: 15 s outages every 45 s from the setup's first start, the last
/// ending at least the setup's tail before the last epoch.
inline std::vector<outage> standard_outages(const data::recording& r) {
  const double span = r.gnss.back().t - r.gnss.front().t;
  std::vector<outage> out;
  for (double start = r.config.outage_first_s;
       start + 15 <= span - r.config.outage_min_tail_s + 1e-9; start += 45)
    out.push_back({start, start + 15});
  return out;
}

/// How a pass fuses what it has (docs/gnss-ins.md, "Aiding"; none of these figures was chosen by
/// looking at the outage scores).
struct pass_options {
  std::vector<outage> outages;
  bool non_holonomic = true;   // fuse the constraint (only for a car setup)
  bool smooth = false;         // run the RTS smoother after the causal pass
  bool budget = false;         // split each outage's end covariance by source (ekf, sr_ekf only)
  double pseudo_gate = 0.999;  // NIS gate of the stops' and the constraint's pseudo-measurements
  double zero_velocity_sigma = 0.01;  // m/s
  double float_sigma_factor = 10;     // a float fix's σ: the file's times this ...
  double float_sigma_floor = 0.1;     // ... and at least this (m; m/s for the velocity)
  bool scale_factors = false;         // estimate the sensors' scale factor errors too (21 errors)
  bool fuse_velocity = true;          // fuse the fixes' velocity too, at the middle of the interval
  double course_speed = 1.0;          // m/s: the GNSS course gives the yaw from this speed on
  double course_sigma = 5 * std::numbers::pi / 180;  // rad, the yaw's 1σ when taken from it
  double nhc_sigma = 0.1;                            // m/s, the constraint in a straight line ...
  double nhc_arm = 1.5;                  // ... widened by |yaw rate| × this (m) in a turn
  double gnss_rate_hz = 4;               // epochs per second (the overlap of the still windows)
  double imu_bandwidth_hz = 10;          // the recording's low-pass (independent samples: 2 B W)
  std::function<void(double)> progress;  // called with the fraction done, now and then
};

/// The filter's output at one GNSS epoch (after that epoch's updates).
struct epoch_state {
  double t_s = 0;                                       // from the first epoch
  std::size_t index = 0;                                // into recording::gnss
  bool used = false;                                    // the fix was fused
  bool outage = false;                                  // the epoch lies inside a simulated outage
  kf::vector<3> antenna = kf::vector<3>::Zero();        // chart n, e, u of the antenna (m)
  kf::vector<3> antenna_prior = kf::vector<3>::Zero();  // the same before this epoch's fix
  kf::vector<3> velocity = kf::vector<3>::Zero();       // NED (m/s)
  kf::matrix<3, 3> P_position = kf::matrix<3, 3>::Zero();  // chart n, e, u (m²)
  kf::vector<3> sigma_velocity = kf::vector<3>::Zero();
  kf::vector<3> euler = kf::vector<3>::Zero();  // roll, pitch, yaw (rad)
  kf::vector<3> accel_bias = kf::vector<3>::Zero();
  kf::vector<3> gyro_bias = kf::vector<3>::Zero();
  kf::vector<3> accel_scale = kf::vector<3>::Zero();  // zero without scale factors
  kf::vector<3> gyro_scale = kf::vector<3>::Zero();
};

/// What one kind of update did over a pass.
struct update_count {
  int used = 0;
  int rejected = 0;  // gated, or refused by the filter (any status but accepted)
};

/// What the horizontal position's uncertainty at an outage's end is made of: the filter's own
/// covariance at the outage's start, split by the state it belongs to, and each noise and each
/// pseudo-measurement during the outage (kf::error_budget along the filter's trajectory).
struct outage_budget {
  double start_s = 0, end_s = 0;
  std::vector<std::pair<std::string, double>> sigma_m;  // √(share of σ_n² + σ_e²), by source
  double total_sigma_m = 0;                             // √(σ_n² + σ_e²) of the total
};

struct pass_result {
  std::string filter;
  earth::chart chart;
  std::vector<epoch_state> causal;
  std::vector<epoch_state> smoothed;  // empty unless smoothing ran and succeeded
  std::string smooth_status = "not run";
  std::map<std::string, update_count> updates;  // gnss, zero_velocity, zero_rate, non_holonomic
  int course_resets = 0;
  double wall_time_s = 0;
  double smooth_wall_time_s = 0;
  std::size_t steps = 0;         // predictions made
  std::vector<double> gnss_nis;  // the NIS of every position fused (3 degrees of freedom)
  std::vector<kf::vector<3>> gnss_normalized;  // each innovation component over its √S_ii
  std::vector<double> gnss_times_s;            // when
  std::vector<outage_budget> budgets;          // one per outage, when options.budget
};

namespace detail {

/// The IMU read at any time in its span: linear interpolation between the two samples around t,
/// for times that never go backwards (it walks forward through the samples).
class imu_track {
 public:
  explicit imu_track(const std::vector<data::imu_reading>& imu) : imu_(imu) {}
  kf::vector<6> at(double t) {
    while (next_ + 1 < imu_.size() && imu_[next_ + 1].t <= t) ++next_;
    const data::imu_reading& a = imu_[next_];
    kf::vector<6> u;
    if (next_ + 1 >= imu_.size() || t <= a.t) {
      u << a.force, a.rate;
      return u;
    }
    const data::imu_reading& b = imu_[next_ + 1];
    const double s = (t - a.t) / (b.t - a.t);
    u << (1 - s) * a.force + s * b.force, (1 - s) * a.rate + s * b.rate;
    return u;
  }
  /// The sample times strictly after t and strictly before t_end, in order.
  template <class Fn>
  void each_sample_between(double t, double t_end, Fn&& fn) const {
    std::size_t i = next_;
    while (i < imu_.size() && imu_[i].t <= t) ++i;
    for (; i < imu_.size() && imu_[i].t < t_end; ++i) fn(imu_[i].t);
  }

 private:
  const std::vector<data::imu_reading>& imu_;
  std::size_t next_ = 0;
};

inline bool in_outage(const std::vector<outage>& outages, double t_s) {
  for (const outage& o : outages)
    if (t_s >= o.start_s - 1e-6 && t_s <= o.end_s + 1e-6) return true;
  return false;
}

/// A fix's σ as the filter takes it: the file's, a float fix's widened by the options, and never
/// below 1 mm (or mm/s), so that a σ of 0 in a file cannot make R singular.
inline kf::vector<3> fix_sigma(kf::vector<3> sigma, int q, const pass_options& o) {
  if (q != 1) sigma = (sigma * o.float_sigma_factor).cwiseMax(o.float_sigma_floor);
  return sigma.cwiseMax(1e-3);
}

/// The fix's position as a measurement: z on the chart and its model.
template <int N>
model::gnss_position<N> position_model(const data::recording& r, const earth::chart& chart,
                                       const data::gnss_epoch& e, const pass_options& o,
                                       kf::vector<3>& z) {
  z = chart.to_local(e.lat_deg, e.lon_deg, e.height_m);
  return {chart, r.config.lever_arm, fix_sigma({e.sdn, e.sde, e.sdu}, e.q, o)};
}

/// The error groups of the state, in the order the budget attributes the start covariance: each
/// group's share is what it adds to the ones before it (the columns of P's Cholesky factor in
/// this order), so the shares are positive semi-definite and sum to P.
struct error_group {
  const char* name;
  int offset;
};
inline constexpr error_group error_groups[] = {
    {"attitude at the start", model::layout::d_theta},
    {"gyro bias at the start", model::layout::d_gyro_bias},
    {"accelerometer bias at the start", model::layout::d_accel_bias},
    {"velocity at the start", model::layout::d_v},
    {"position at the start", model::layout::d_p},
    {"accelerometer scale factor at the start", model::layout::d_accel_scale},
    {"gyro scale factor at the start", model::layout::d_gyro_scale}};

template <int K>
std::vector<kf::named_covariance<K>> split_by_group(const kf::matrix<K, K>& P) {
  constexpr int groups = K / 3;
  Eigen::PermutationMatrix<K> order;
  for (int g = 0; g < groups; ++g)
    for (int i = 0; i < 3; ++i) order.indices()[3 * g + i] = error_groups[g].offset + i;
  const kf::matrix<K, K> reordered = order.transpose() * P * order;  // groups in budget order
  const Eigen::LLT<kf::matrix<K, K>> llt(reordered);
  std::vector<kf::named_covariance<K>> parts;
  if (llt.info() != Eigen::Success) return parts;  // P not positive definite: no budget
  const kf::matrix<K, K> L = llt.matrixL();
  for (int g = 0; g < groups; ++g) {
    const kf::matrix<K, 3> columns = L.template middleCols<3>(3 * g);
    kf::matrix<K, K> part = order * (columns * columns.transpose()) * order.transpose();
    part = (0.5 * (part + part.transpose())).eval();
    parts.push_back({error_groups[g].name, part});
  }
  return parts;
}

/// The process noise of one step split into its sources (the blocks of model::strapdown::Q).
template <int K>
std::vector<kf::named_covariance<K>> split_noise(const kf::matrix<K, K>& Q) {
  using namespace model::layout;
  auto block = [&](const char* name, std::initializer_list<int> offsets) {
    kf::matrix<K, K> part = kf::matrix<K, K>::Zero();
    for (int a : offsets)
      for (int b : offsets) part.template block<3, 3>(a, b) = Q.template block<3, 3>(a, b);
    return kf::named_covariance<K>{name, part};
  };
  std::vector<kf::named_covariance<K>> out{
      block("gyro white noise", {d_theta}), block("accelerometer white noise", {d_v, d_p}),
      block("accelerometer bias walk", {d_accel_bias}), block("gyro bias walk", {d_gyro_bias})};
  if constexpr (K > 15) out.push_back(block("scale factor walk", {d_accel_scale, d_gyro_scale}));
  return out;
}

template <int N, int K>
epoch_state read_out(const kf::vector<N>& x, const kf::matrix<K, K>& P,
                     const model::gnss_position<N>& antenna, double t_s, std::size_t index,
                     bool used, bool outage) {
  using namespace model::layout;
  epoch_state s;
  s.t_s = t_s;
  s.index = index;
  s.used = used;
  s.outage = outage;
  s.antenna = antenna.h(x);
  s.velocity = x.template segment<3>(v);
  s.P_position = P.template block<3, 3>(d_p, d_p);
  s.sigma_velocity = P.diagonal().template segment<3>(d_v).cwiseSqrt();
  s.euler = model::euler_angles(x.template segment<4>(q));
  s.accel_bias = x.template segment<3>(accel_bias);
  s.gyro_bias = x.template segment<3>(gyro_bias);
  if constexpr (N > 16) {
    s.accel_scale = x.template segment<3>(accel_scale);
    s.gyro_scale = x.template segment<3>(gyro_scale);
  }
  return s;
}

}  // namespace detail

/// Runs Filter (kf::ekf, kf::ukf, kf::sr_ekf or kf::sr_ukf over a model::strapdown_model) over the
/// recording. Throws std::runtime_error if the filter refuses a prediction (it cannot go on).
template <class Filter>
pass_result run_pass(const data::recording& r, const pass_options& o, const std::string& name) {
  using namespace model::layout;
  using clock = std::chrono::steady_clock;
  const auto started = clock::now();
  pass_result out;
  out.filter = name;
  for (const char* kind : {"gnss", "gnss_velocity", "zero_velocity", "zero_rate", "non_holonomic"})
    out.updates[kind] = {};

  const std::vector<data::gnss_epoch>& gnss = r.gnss;
  const double t_first = gnss.front().t;
  const data::gnss_epoch& origin = gnss.front();
  constexpr double rad = std::numbers::pi / 180;
  const earth::chart chart =
      earth::chart::at(origin.lat_deg * rad, origin.lon_deg * rad, origin.height_m);
  out.chart = chart;

  // The first epoch with a full still window of IMU samples before it.
  std::size_t k = 0;
  while (k < gnss.size() && gnss[k].t < r.imu.front().t + r.config.still.window_s) ++k;
  if (k + 1 >= gnss.size()) throw std::runtime_error("the IMU starts after the last GNSS epoch");

  // Levelling: roll and pitch from the mean specific force over the window (at rest it is the
  // reaction to gravity, −g along the body's down axis); the yaw from the course if moving.
  std::size_t window_first = 0;
  const data::still_window w0 = data::look_still(r.imu, gnss[k].t, r.config.still, window_first);
  const kf::vector<3> f0 = w0.mean_force;
  const double roll = std::atan2(-f0[1], -f0[2]);
  const double pitch = std::atan2(f0[0], std::hypot(f0[1], f0[2]));
  const double speed0 = std::hypot(gnss[k].vn, gnss[k].ve);
  bool yaw_known = speed0 > o.course_speed;
  const double yaw = yaw_known ? std::atan2(gnss[k].ve, gnss[k].vn) : 0.0;

  using process_type = typename Filter::process_type;
  constexpr int N = process_type::N;
  using state = typename Filter::state;
  using covariance = typename Filter::covariance;
  process_type process;
  process.chart = chart;
  process.noise = r.config.noise;
  process.noise.gyro_white *= r.config.white_noise_factor;
  process.noise.accel_white *= r.config.white_noise_factor;
  state x0 = state::Zero();
  x0.template segment<4>(q) = model::from_euler(roll, pitch, yaw);
  x0.template segment<3>(v) = kf::vector<3>(gnss[k].vn, gnss[k].ve, -gnss[k].vu);
  {  // the IMU, the lever arm (body frame, rotated to NED and onto the chart) behind the antenna
    const kf::vector<3> antenna =
        chart.to_local(gnss[k].lat_deg, gnss[k].lon_deg, gnss[k].height_m);
    const kf::vector<3> arm =
        kf::so3::rotate(kf::vector<4>(x0.template segment<4>(q)), r.config.lever_arm);
    x0.template segment<3>(p) =
        antenna - chart.displacement(arm, antenna, earth::radii_at(chart.latitude(antenna[0])));
  }
  covariance P0 = covariance::Zero();
  const double level_sigma = 2 * rad;  // the accelerometer biases tilt the levelling by ≤ 1.2°
  const double yaw_sigma = yaw_known ? o.course_sigma : std::numbers::pi / 2;
  const kf::vector<3> down_in_body = kf::so3::rotate(
      kf::so3::conjugate(kf::vector<4>(x0.template segment<4>(q))), kf::vector<3>(0, 0, 1));
  P0.template block<3, 3>(d_theta, d_theta) =
      level_sigma * level_sigma * kf::matrix<3, 3>::Identity() +
      (yaw_sigma * yaw_sigma - level_sigma * level_sigma) * down_in_body * down_in_body.transpose();
  P0.template block<3, 3>(d_v, d_v) = 0.1 * 0.1 * kf::matrix<3, 3>::Identity();
  P0.template block<3, 3>(d_p, d_p) = 0.1 * 0.1 * kf::matrix<3, 3>::Identity();
  P0.template block<3, 3>(d_accel_bias, d_accel_bias) =
      r.config.accel_bias_sigma * r.config.accel_bias_sigma * kf::matrix<3, 3>::Identity();
  P0.template block<3, 3>(d_gyro_bias, d_gyro_bias) =
      r.config.gyro_bias_sigma * r.config.gyro_bias_sigma * kf::matrix<3, 3>::Identity();
  if constexpr (process_type::scale_factors) {
    P0.template block<3, 3>(d_accel_scale, d_accel_scale) =
        r.config.accel_scale_sigma * r.config.accel_scale_sigma * kf::matrix<3, 3>::Identity();
    P0.template block<3, 3>(d_gyro_scale, d_gyro_scale) =
        r.config.gyro_scale_sigma * r.config.gyro_scale_sigma * kf::matrix<3, 3>::Identity();
  }

  Filter filter(process, x0, P0);
  std::optional<kf::forward_pass<Filter>> pass;
  if (yaw_known && o.smooth) pass.emplace(filter);
  std::vector<std::size_t> pass_index(gnss.size(), static_cast<std::size_t>(-1));

  // The error budget of the outage under way (options.budget), for the linearising filters: it
  // runs on their F and H (and leaving it out of the unscented filters' units saves their compile
  // time the automatic differentiation of f and of every h).
  constexpr bool budgeted = !kf::unscented_filter<Filter>;
  std::optional<kf::error_budget<process_type::K>> budget;
  double budget_start_s = 0;

  detail::imu_track imu(r.imu);
  double t = gnss[k].t;
  kf::vector<6> u_prev = imu.at(t);
  auto step_to = [&](double t_next) {
    const kf::vector<6> u_next = imu.at(t_next);
    const kf::vector<6> u = 0.5 * (u_prev + u_next);  // the mean reading over the interval
    const double dt = t_next - t;
    if constexpr (budgeted) {
      if (budget) {
        const state& x = filter.x();
        budget->predict(filter.model(), x, u, dt, detail::split_noise(filter.model().Q(x, u, dt)));
      }
    }
    const kf::predict_result pr = filter.predict(u, dt);
    if (!pr)
      throw std::runtime_error(name + ": the prediction at t = " + std::to_string(t - t_first) +
                               " s was refused (" + std::string(kf::to_string(pr.status)) + ")");
    if (pass) (void)pass->push(filter, u, dt);
    ++out.steps;
    t = t_next;
    u_prev = u_next;
  };
  auto count = [&](const char* kind, bool accepted) {
    update_count& c = out.updates[kind];
    (accepted ? c.used : c.rejected) += 1;
    if (accepted && pass) pass->replace_last(filter);
  };
  // A pseudo-measurement passes the NIS gate, or leaves the filter as it was.
  auto gated_update = [&](const char* kind, const auto& m, const auto& z) {
    Filter trial = filter;
    const auto result = trial.update(m, z);
    constexpr int M = std::decay_t<decltype(z)>::RowsAtCompileTime;
    const bool ok = result && result.nis <= kf::chi_square_quantile(o.pseudo_gate, M);
    if constexpr (budgeted) {
      if (ok && budget) (void)budget->update(kind, filter.model(), m, filter.x());
    }
    if (ok) filter = std::move(trial);
    count(kind, ok);
  };

  const std::size_t last = gnss.size() - 1;
  for (; k <= last; ++k) {
    const data::gnss_epoch& e = gnss[k];
    if (e.t > r.imu.back().t) break;
    const double t_s = e.t - t_first;
    const bool withheld = detail::in_outage(o.outages, t_s);
    if (budgeted && o.budget && withheld && !budget) {  // an outage begins: from the filter's P
      auto parts = detail::split_by_group(covariance(filter.P()));
      if (!parts.empty()) budget.emplace(parts);
      budget_start_s = t_s;
    }
    const bool usable = !withheld && (e.q == 1 || e.q == 2);
    // The file's velocity is the mean over the interval since the previous epoch (it equals the
    // positions' backward difference, docs/gnss-ins.md): it refers to the interval's middle.
    if (o.fuse_velocity && usable && k > 0) {
      const double t_mid = 0.5 * (gnss[k - 1].t + e.t);
      if (t_mid > t) {
        imu.each_sample_between(t, t_mid, [&](double ts) { step_to(ts); });
        if (t_mid - t > 1e-9) step_to(t_mid);
        const model::gnss_velocity<N> vm{r.config.lever_arm, imu.at(t_mid).tail<3>(),
                                         detail::fix_sigma({e.sdvn, e.sdve, e.sdvu}, e.q, o)};
        const auto result = filter.update(vm, kf::vector<3>(e.vn, e.ve, -e.vu));
        count("gnss_velocity", static_cast<bool>(result));
      }
    }
    // Predict to the fix's time stamp through the IMU samples before it.
    imu.each_sample_between(t, e.t, [&](double ts) { step_to(ts); });
    if (e.t - t > 1e-9) step_to(e.t);
    const kf::vector<6> u_now = imu.at(e.t);
    const kf::vector<3> rate_now = u_now.template tail<3>();

    // Stops: zero velocity and zero rate.
    const data::still_window still = data::look_still(r.imu, e.t, r.config.still, window_first);
    if (still.still) {
      gated_update("zero_velocity", model::zero_velocity<N>{o.zero_velocity_sigma},
                   kf::vector<3>::Zero().eval());
      // The mean of 2 B W independent samples, the windows of successive epochs overlapping by
      // a factor gnss_rate × W: σ = std / √(2 B W) × √(rate W).
      const double window = r.config.still.window_s;
      const double sigma_rate =
          std::max(still.std_rate.maxCoeff() / std::sqrt(2 * o.imu_bandwidth_hz * window) *
                       std::sqrt(o.gnss_rate_hz * window),
                   r.config.noise.gyro_white / std::sqrt(window));
      gated_update("zero_rate", model::zero_rate<N>{chart, sigma_rate}, still.mean_rate);
    }

    // The GNSS fix, unless withheld.
    kf::vector<3> z;
    const model::gnss_position<N> fix = detail::position_model<N>(r, chart, e, o, z);
    const kf::vector<3> antenna_prior = fix.h(filter.x());
    bool used = false;
    if (usable) {
      const auto result = filter.update(fix, z);
      used = static_cast<bool>(result);
      count("gnss", used);
      if (used) {
        out.gnss_nis.push_back(result.nis);
        out.gnss_normalized.push_back(
            result.innovation.cwiseQuotient(result.innovation_covariance.diagonal().cwiseSqrt()));
        out.gnss_times_s.push_back(t_s);
      }
      const double speed = std::hypot(e.vn, e.ve);
      if (used && !yaw_known && speed > o.course_speed) {
        // The yaw from the course: turn the attitude about the NED down axis onto it, and
        // replace the yaw's variance (and its correlations) by the course's.
        state x = filter.x();
        const kf::vector<4> q_est = x.template segment<4>(q);
        const double yaw_est = model::euler_angles(q_est)[2];
        const double turn = kf::wrap_angle(std::atan2(e.ve, e.vn) - yaw_est);
        const kf::vector<4> q_new =
            kf::so3::normalized(kf::so3::multiply(kf::so3::exp(kf::vector<3>(0, 0, turn)), q_est));
        x.template segment<4>(q) = q_new;
        const kf::vector<3> d = kf::so3::rotate(kf::so3::conjugate(q_new), kf::vector<3>(0, 0, 1));
        covariance T = covariance::Identity();
        T.template block<3, 3>(d_theta, d_theta) -= d * d.transpose();
        covariance P = T * filter.P() * T.transpose();
        P.template block<3, 3>(d_theta, d_theta) +=
            o.course_sigma * o.course_sigma * d * d.transpose();
        P = (0.5 * (P + P.transpose())).eval();
        if (filter.reset(x, P) == kf::status::accepted) {
          yaw_known = true;
          ++out.course_resets;
          if (o.smooth) pass.emplace(filter);
        }
      }
    }

    // The car's non-holonomic constraint.
    if (r.config.car && o.non_holonomic && yaw_known) {
      const double sigma = o.nhc_sigma + o.nhc_arm * std::abs(rate_now[2]);
      gated_update("non_holonomic", model::non_holonomic<N>{sigma}, kf::vector<2>::Zero().eval());
    }

    if (budget && (k == last || !detail::in_outage(o.outages, gnss[k + 1].t - t_first))) {
      // The outage ends at this epoch: the horizontal position's variance, source by source.
      kf::matrix<2, process_type::K> C = kf::matrix<2, process_type::K>::Zero();
      C(0, d_p) = C(1, d_p + 1) = 1;
      const auto table = budget->table(C);
      outage_budget b;
      b.start_s = budget_start_s;
      b.end_s = t_s;
      for (const auto& row : table.rows)
        b.sigma_m.emplace_back(row.source, std::sqrt(std::max(0.0, row.covariance.trace())));
      b.total_sigma_m = std::sqrt(table.total.trace());
      out.budgets.push_back(std::move(b));
      budget.reset();
    }
    out.causal.push_back(detail::read_out(filter.x(), filter.P(), fix, t_s, k, used, withheld));
    out.causal.back().antenna_prior = antenna_prior;
    if (pass) pass_index[k] = pass->size() - 1;
    if (o.progress && k % 64 == 0) o.progress(static_cast<double>(k) / static_cast<double>(last));
  }
  out.wall_time_s = std::chrono::duration<double>(clock::now() - started).count();
  if (o.progress) o.progress(1.0);

  if (o.smooth && pass) {
    const auto smooth_started = clock::now();
    const kf::smoothed_trajectory<Filter> smoothed = kf::smooth(filter, *pass);
    out.smooth_wall_time_s = std::chrono::duration<double>(clock::now() - smooth_started).count();
    out.smooth_status = std::string(kf::to_string(smoothed.status));
    if (smoothed) {
      for (const epoch_state& c : out.causal) {
        const std::size_t i = pass_index[c.index];
        if (i == static_cast<std::size_t>(-1)) {  // before the smoother's pass began
          out.smoothed.push_back(c);
          continue;
        }
        const auto& est = smoothed.estimates[i];
        kf::vector<3> z;
        const model::gnss_position<N> fix =
            detail::position_model<N>(r, chart, gnss[c.index], o, z);
        out.smoothed.push_back(
            detail::read_out(est.x(), est.P(), fix, c.t_s, c.index, c.used, c.outage));
      }
    } else {
      out.smooth_status += " at step " + std::to_string(smoothed.failed_step);
    }
  }
  return out;
}

}  // namespace gnss_ins::runs
