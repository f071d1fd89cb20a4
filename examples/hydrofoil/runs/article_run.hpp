// SPDX-License-Identifier: MIT
// One run of spec Part B end to end with one seed through the article's own filter: truth,
// sensors, the nominal algorithm (article/nominal.hpp) and the error-state filter
// (article/article_filter.hpp) in closed loop, recorded as run.hpp's epochs, as kf_run.hpp does for
// kf's filters.
#pragma once

#include <cstddef>
#include <optional>

#include "hydrofoil/article/article_filter.hpp"
#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/article/nominal.hpp"
#include "hydrofoil/runs/run.hpp"
#include "hydrofoil/sim/faults.hpp"
#include "hydrofoil/sim/sensors.hpp"

namespace hydrofoil {

/// Runs one scenario with one seed through the article filter.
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
    check_stop(o, k);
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
