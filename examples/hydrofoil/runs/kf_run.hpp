// SPDX-License-Identifier: MIT
// One run of spec Part B with the total-state model of kf_model/ins_model.hpp run by kf::ekf,
// kf::ukf, kf::sr_ekf or kf::sr_ukf: the same truth, sensors and records (run_result, epoch) as
// article_run.hpp's article filter, so that the app treats all five filters alike.
#pragma once

#include <cmath>
#include <cstddef>
#include <optional>
#include <stdexcept>
#include <string>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/kf_model/measurements.hpp"
#include "hydrofoil/runs/run.hpp"
#include "hydrofoil/sim/faults.hpp"
#include "hydrofoil/spec/constants.hpp"
#include "kf/autodiff.hpp"
#include "kf/options.hpp"
#include "kf/result.hpp"

namespace hydrofoil {

namespace kf_run {

/// The record of one epoch from the filter's x and P at the IMU sample m of that epoch: K, roll
/// and AoA by ins_model's formulas, their gradients by AD (the a_1…a_6 and k of A§3).
inline epoch record(double t, const truth_sample& ts, const sensors& instruments,
                    const ins_model::state& x, const error_model::matrix& P,
                    const error_model::matrix& P0, const imu_sample& m) {
  using ix = ins_model::index;
  const auto alpha = kf::gradient([&](const auto& xd) { return ins_angle_of_attack(xd, m); }, x);
  const auto roll = kf::gradient([&](const auto& xd) { return ins_roll(xd, m); }, x);
  epoch_estimate est;
  est.K = ins_heading(x, m);
  est.psi = x[ix::psi];
  est.theta = roll.value;
  est.v = x.segment<3>(ix::vN);
  est.phi = x[ix::phi];
  est.h = x[ix::h];
  est.lambda = x[ix::lambda];
  est.alpha = alpha.value;
  est.bias = x.tail<4>();
  return record_epoch(t, ts, instruments, est, P, P0, alpha.gradient, roll.gradient);
}

[[noreturn]] inline void fail(const char* what, kf::status s, double t) {
  throw std::runtime_error(std::string("simulate_kf: ") + what + " failed at t = " +
                           std::to_string(t) + " s: " + std::string(kf::to_string(s)));
}

/// Whether an update was applied: true when accepted, false when the NIS gate rejected it (an
/// expected outcome, counted by the caller); any other status is a failure and throws.
template <class Result>
bool applied(const Result& r, const char* what, double t) {
  if (r) return true;
  if (r.status == kf::status::gated) return false;
  fail(what, r.status, t);
}

}  // namespace kf_run

/// Runs one scenario with one seed through the kf filter Filter (kf::ekf, kf::ukf, kf::sr_ekf or
/// kf::sr_ukf over ins_model): predict per 0.1 s block of 10 IMU samples, the article's
/// 5-component GNSS + height update at 1 Hz, then the speed log if o.speed_log. The article-filter
/// options o.F_variant and o.linearize_on have no meaning here (the Jacobian is the algorithm's
/// own, by AD): anything but their defaults throws std::invalid_argument. o.faults and
/// o.gate_probability act as in the article's run: an update rejected by the NIS gate
/// (kf::status::gated) is counted in run_result::updates; any other failed predict or update
/// throws std::runtime_error.
template <class Filter>
run_result simulate_kf(const run_options& o) {
  if (o.F_variant != error_model::variant::coupled)
    throw std::invalid_argument(
        "simulate_kf: F_variant is an article-filter option (the kf model's F is its own, by AD)");
  if (o.linearize_on != run_options::linearization::estimate)
    throw std::invalid_argument(
        "simulate_kf: the covariance along the truth is an article-filter option");
  using kf_run::applied;
  using kf_run::fail;
  using kf_run::record;
  run_result out;
  out.options = o;
  run_world world(o);
  truth_generator& truth = world.truth;
  sensors& instruments = world.instruments;

  ins_model model;
  model.table = instruments.table();
  ins_model::state x0 = ins_model::state::Zero();
  x0[ins_model::psi] = world.ic.psi;
  x0.segment<3>(ins_model::vN) = world.ic.v;
  x0[ins_model::phi] = world.ic.phi;
  x0[ins_model::h] = world.ic.h;
  x0[ins_model::lambda] = world.ic.lambda;
  const ins_model::covariance P0 = model.P0(x0, world.m0, o.p0);
  kf::filter_options options;
  options.gate_probability = o.gate_probability;
  Filter filter(model, x0, P0, options);

  const gnss_fix_measurement fix_model{model.table, o.sigma_hm};
  const height_measurement height_model{o.sigma_hm};
  const int last = run_world::last_step(o);
  out.epochs.reserve(static_cast<std::size_t>(last / steps_per_epoch));
  imu_block block;
  block.previous = world.m0;
  for (int k = 1; k <= last; ++k) {
    check_stop(o, k);
    truth.advance();
    const truth_sample& ts = truth.sample();
    block.push(instruments.measure(ts));
    if (k % steps_per_block != 0) continue;
    const kf::predict_result p = filter.predict(block, block.count * dt_imu);
    if (p.status != kf::status::accepted) fail("predict", p.status, k * dt_imu);
    const imu_sample m = block.last();
    block = block.next();
    if (k % steps_per_epoch != 0) continue;

    // GNSS + height (the fix is drawn every epoch, so that the noise does not depend on the
    // faults); without a fix, or when the gate rejected it, the height pseudo-measurement alone;
    // then the log.
    const double t = epoch_time(k);
    const std::optional<gnss_sample> fix = o.faults.deliver(t, instruments.gnss(ts));
    bool fixed = false;
    if (fix) {
      fixed = applied(filter.update(fix_model, gnss_fix_measurement::from(*fix)), "GNSS update",
                      k * dt_imu);
      out.updates.add_gnss(fixed, o.faults.jumped(t));
    } else {
      ++out.updates.gnss_outage;
    }
    if (!fixed)
      out.updates.height.add(applied(filter.update(height_model, height_measurement::zero()),
                                     "height update", k * dt_imu));
    if (o.speed_log)
      out.updates.speed_log.add(
          applied(filter.update(speed_log_measurement{m, model.table.speed_log},
                                kf::vector<1>{instruments.speed_log(ts)}),
                  "speed-log update", k * dt_imu));
    out.epochs.push_back(record(k * dt_imu, ts, instruments, filter.x(), filter.P(), P0, m));
  }
  return out;
}

}  // namespace hydrofoil
