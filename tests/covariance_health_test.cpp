// SPDX-License-Identifier: MIT
// kf::guarded_filter and its covariance-health policy, for each of the four filters: variance
// floors keep a filter listening, ceilings bound a coast, the NIS-window monitor sees a mistuned
// filter and its inflation makes the filter consistent again, and none of it changes a filter
// that stays inside the policy.
#include <cmath>
#include <kf/kf.hpp>
#include <limits>
#include <stdexcept>
#include <vector>

#include "support/filter_variants.hpp"

using namespace kf::testing;

namespace {

/// A constant-velocity truth driven by white acceleration noise of spectral density q, sampled
/// every dt, with position fixes of variance r (position_fix's 0.25).
struct cv_truth {
  kf::vector<2> x{0.0, 1.0};
  kf::matrix<2, 2> sqrt_Q = kf::matrix<2, 2>::Zero();  ///< lower factor of the step's noise
  double dt;
  cv_truth(double q, double dt_) : dt(dt_) {
    if (q > 0) sqrt_Q = Eigen::LLT<kf::matrix<2, 2>>(constant_velocity{q}.Q(x, dt)).matrixL();
  }
  void step(kf::random_generator& rng) {
    x = kf::vector<2>{x[0] + dt * x[1], x[1]} + sqrt_Q * kf::vector<2>{rng.normal(), rng.normal()};
  }
  kf::vector<1> fix(kf::random_generator& rng) const {
    return kf::vector<1>{x[0] + 0.5 * rng.normal()};
  }
};

/// True when A is symmetric positive definite (a Cholesky factorisation succeeds).
bool spd(const kf::matrix<2, 2>& A) {
  return A(0, 1) == A(1, 0) && Eigen::LLT<kf::matrix<2, 2>>(A).info() == Eigen::Success;
}

// A variance the policy set equals its bound to the rounding of √(bound/var), squared back.
constexpr double bound_rel_tol = 1e-14;

}  // namespace

TEST_CASE_TEMPLATE("a policy that is never triggered leaves every step bitwise as the bare filter",
                   Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  const filter_type bare_start{constant_velocity{}, kf::vector<2>{0.0, 1.0},
                               kf::matrix<2, 2>::Identity()};
  filter_type bare = bare_start;
  kf::covariance_health<2> policy;
  policy.variance_floor = kf::vector<2>{1e-12, 1e-12};
  policy.variance_ceiling = kf::vector<2>{1e6, 1e6};
  policy.nis_window = 10;
  kf::guarded_filter guarded{bare_start, policy};
  kf::random_generator rng(3);
  cv_truth truth(0.1, 0.1);
  for (int k = 0; k < 200; ++k) {
    truth.step(rng);
    REQUIRE(bare.predict(0.1));
    REQUIRE(guarded.predict(0.1));
    const kf::vector<1> z = truth.fix(rng);
    const auto a = bare.update(position_fix{}, z);
    const auto b = guarded.update(position_fix{}, z);
    REQUIRE(a.status == b.status);
    CHECK(bitwise_equal(a.innovation, b.innovation));
  }
  CHECK(bitwise_equal(guarded.x(), bare.x()));
  CHECK(bitwise_equal(guarded.P(), bare.P()));
  CHECK(guarded.health().floor_corrections == 0);
  CHECK(guarded.health().ceiling_corrections == 0);
  CHECK(guarded.health().window_updates == 10);
  // A rejected update goes through the guard untouched and does not enter the window.
  const auto nis_before = guarded.health().window_nis;
  CHECK(guarded.update(position_fix{}, kf::vector<1>{std::nan("")}).status ==
        kf::status::non_finite_input);
  CHECK(bitwise_equal(guarded.P(), bare.P()));
  CHECK(guarded.health().window_nis == nis_before);
}

TEST_CASE_TEMPLATE(
    "a variance floor keeps a filter without process noise listening: it follows a manoeuvre "
    "that the bare filter misses, and every variance stays at or above its floor",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  // q = 0: the model is sure the velocity is constant, and its velocity variance falls like
  // 1/k³. At step 400 the truth's velocity jumps from 1 to 3 m/s.
  const filter_type start{constant_velocity{0.0}, kf::vector<2>{0.0, 1.0},
                          kf::matrix<2, 2>::Identity()};
  filter_type bare = start;
  kf::covariance_health<2> policy;
  policy.variance_floor = kf::vector<2>{0.0, 0.01};  // σ_v ≥ 0.1 m/s
  kf::guarded_filter guarded{start, policy};
  kf::random_generator rng(11);
  cv_truth truth(0.0, 0.1);
  double bare_error = 0, guarded_error = 0;
  for (int k = 0; k < 600; ++k) {
    if (k == 400) truth.x[1] = 3.0;
    truth.step(rng);
    const kf::vector<1> z = truth.fix(rng);
    REQUIRE(bare.predict(0.1));
    REQUIRE(guarded.predict(0.1));
    REQUIRE(bare.update(position_fix{}, z));
    REQUIRE(guarded.update(position_fix{}, z));
    CHECK(guarded.P()(1, 1) >= policy.variance_floor[1] * (1 - bound_rel_tol));
    CHECK(spd(guarded.P()));
    if (k >= 500) {  // 10 s after the jump
      bare_error += std::abs(bare.x()[1] - truth.x[1]) / 100;
      guarded_error += std::abs(guarded.x()[1] - truth.x[1]) / 100;
    }
  }
  MESSAGE("mean |velocity error| 10–20 s after the jump: bare " << bare_error << " m/s, guarded "
                                                                << guarded_error << " m/s");
  CHECK(guarded.health().floor_corrections > 0);
  // Measured: bare 1.63 m/s (it has learnt less than a fifth of the jump), guarded 0.061 m/s.
  CHECK(bare_error > 0.5);
  CHECK(guarded_error < 0.2);
}

TEST_CASE_TEMPLATE(
    "a correction is the congruence D P D: the clamped variance equals its bound, the others and "
    "every correlation coefficient are kept",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  const filter_type start{constant_velocity{}, kf::vector<2>{0.0, 1.0},
                          kf::matrix<2, 2>{{1.0, 0.6}, {0.6, 0.9}}};
  filter_type bare = start;
  kf::covariance_health<2> policy;
  policy.variance_floor = kf::vector<2>{0.0, 2.0};
  kf::guarded_filter guarded{start, policy};
  REQUIRE(bare.predict(0.1));
  REQUIRE(guarded.predict(0.1));
  const kf::matrix<2, 2> P = bare.P();
  REQUIRE(P(1, 1) < 2.0);
  const kf::matrix<2, 2> G = guarded.P();
  constexpr double tol = 1e-14;  // a few roundings of numbers near 1
  CHECK(near(G(0, 0), P(0, 0), 0, tol));
  CHECK(near(G(1, 1), 2.0, 0, tol));
  CHECK(
      near(G(0, 1) / std::sqrt(G(0, 0) * G(1, 1)), P(0, 1) / std::sqrt(P(0, 0) * P(1, 1)), 0, tol));
  CHECK(bitwise_equal(guarded.x(), bare.x()));
  CHECK(guarded.health().floor_corrections == 1);
  if constexpr (Variant::square_root) CHECK(guarded.sqrt_P().isLowerTriangular(0.0));
}

TEST_CASE_TEMPLATE("a variance ceiling bounds a long coast, and P stays positive definite", Variant,
                   KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  const filter_type start{constant_velocity{}, kf::vector<2>{0.0, 1.0},
                          kf::matrix<2, 2>::Identity()};
  filter_type bare = start;
  kf::covariance_health<2> policy;
  policy.variance_ceiling = kf::vector<2>{100.0, 4.0};
  kf::guarded_filter guarded{start, policy};
  for (int k = 0; k < 3000; ++k) {  // a 300 s outage
    REQUIRE(bare.predict(0.1));
    REQUIRE(guarded.predict(0.1));
    CHECK(guarded.P()(0, 0) <= 100.0 * (1 + bound_rel_tol));
    CHECK(guarded.P()(1, 1) <= 4.0 * (1 + bound_rel_tol));
    CHECK(spd(guarded.P()));
  }
  MESSAGE("position variance after 300 s: bare " << bare.P()(0, 0) << ", guarded "
                                                 << guarded.P()(0, 0));
  CHECK(bare.P()(0, 0) > 1000.0);
  CHECK(near(guarded.P()(0, 0), 100.0, 0, bound_rel_tol));
  CHECK(guarded.health().ceiling_corrections > 0);
  // The filter still works from the capped covariance: a fix pulls it in.
  const auto fix = guarded.update(position_fix{}, kf::vector<1>{300.0});
  CHECK(fix);
  CHECK(guarded.P()(0, 0) < 0.25);
}

TEST_CASE_TEMPLATE(
    "the NIS-window monitor is quiet on a consistent filter, sees a mistuned one, and its "
    "inflation makes the mistuned filter consistent again",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  constexpr double q_true = 1.0;
  constexpr int steps = 2000;
  kf::covariance_health<2> monitor_only;
  monitor_only.nis_window = 20;
  monitor_only.divergence_probability = 0.999;
  kf::covariance_health<2> inflating = monitor_only;
  inflating.divergence_inflation = 4.0;

  struct run_result {
    kf::health_report health;
    double mean_nees = 0;  ///< over the second half of the run
  };
  const auto run = [&](double q_model, const kf::covariance_health<2>& policy) {
    kf::guarded_filter filter{filter_type{constant_velocity{q_model}, kf::vector<2>{0.0, 1.0},
                                          kf::matrix<2, 2>::Identity()},
                              policy};
    kf::random_generator rng(29);
    cv_truth truth(q_true, 0.1);
    run_result out;
    for (int k = 0; k < steps; ++k) {
      truth.step(rng);
      REQUIRE(filter.predict(0.1));
      REQUIRE(filter.update(position_fix{}, truth.fix(rng)));
      if (k >= steps / 2) {
        const kf::vector<2> e = filter.x() - truth.x;
        out.mean_nees += e.dot(filter.P().ldlt().solve(e)) / (steps / 2);
      }
    }
    out.health = filter.health();
    return out;
  };

  const run_result tuned = run(q_true, monitor_only);
  const run_result mistuned = run(q_true * 1e-3, monitor_only);
  const run_result rescued = run(q_true * 1e-3, inflating);
  MESSAGE("divergence events over "
          << steps << " updates: tuned " << tuned.health.divergence_events << ", mistuned "
          << mistuned.health.divergence_events << ", mistuned and inflating "
          << rescued.health.divergence_events << " (" << rescued.health.inflations
          << " inflations)");
  MESSAGE("mean NEES (2 for a consistent filter): tuned "
          << tuned.mean_nees << ", mistuned " << mistuned.mean_nees << ", mistuned and inflating "
          << rescued.mean_nees);
  // A consistent filter crosses the 0.999 bound at most about once per thousand updates (the
  // windows overlap and restart, and the clipping lowers the sums): at most ~2 here; 8 would
  // be a broken bound. Measured: 0.
  CHECK(tuned.health.divergence_events <= 8);
  CHECK(tuned.mean_nees < 3);
  CHECK(tuned.health.inflations == 0);
  // Q a thousand times too small: the monitor fires over and over without inflation...
  CHECK(mistuned.health.divergence_events >= 20);
  CHECK(mistuned.health.diverging);
  CHECK(mistuned.mean_nees > 20);
  CHECK(mistuned.health.inflations == 0);
  // ...and inflation, which resets P but cannot correct Q (the Riccati recursion brings P back to
  // the mistuned steady state within a few updates), improves it only in part: measured 3.0×.
  CHECK(rescued.health.inflations == rescued.health.divergence_events);
  CHECK(rescued.health.inflations > 0);
  CHECK(rescued.mean_nees < mistuned.mean_nees / 2);
}

TEST_CASE_TEMPLATE(
    "after a manoeuvre the model did not expect, the monitor sees the filter's overconfidence "
    "and its inflation lets the filter recover",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  // A nearly constant-velocity model (q = 1e-4) has settled on 1 m/s when the truth turns to
  // 3 m/s at step 400.
  const filter_type start{constant_velocity{1e-4}, kf::vector<2>{0.0, 1.0},
                          kf::matrix<2, 2>::Identity()};
  kf::covariance_health<2> policy;
  policy.nis_window = 10;
  policy.divergence_probability = 0.999;
  policy.divergence_inflation = 100.0;
  filter_type bare = start;
  kf::guarded_filter guarded{start, policy};
  kf::random_generator rng(17);
  cv_truth truth(1e-4, 0.1);
  long long events_before_jump = 0;
  double bare_error = 0, guarded_error = 0;
  for (int k = 0; k < 600; ++k) {
    if (k == 400) {
      truth.x[1] = 3.0;
      events_before_jump = guarded.health().divergence_events;
    }
    truth.step(rng);
    const kf::vector<1> z = truth.fix(rng);
    REQUIRE(bare.predict(0.1));
    REQUIRE(guarded.predict(0.1));
    REQUIRE(bare.update(position_fix{}, z));
    REQUIRE(guarded.update(position_fix{}, z));
    if (k >= 450) {  // 5–20 s after the turn
      bare_error += std::abs(bare.x()[1] - truth.x[1]) / 150;
      guarded_error += std::abs(guarded.x()[1] - truth.x[1]) / 150;
    }
  }
  MESSAGE("mean |velocity error| 5–20 s after the turn: bare "
          << bare_error << " m/s, guarded " << guarded_error << " m/s ("
          << guarded.health().inflations << " inflations)");
  CHECK(events_before_jump == 0);
  CHECK(guarded.health().inflations > 0);
  // Measured: bare 0.28 m/s, guarded 0.044 m/s after 2 inflations.
  CHECK(guarded_error < bare_error / 4);
}

TEST_CASE(
    "gated updates enter the monitor: one outlier does not raise divergence, a run of them "
    "inflates P, within its ceiling") {
  kf::covariance_health<2> policy;
  policy.nis_window = 10;
  policy.divergence_inflation = 100.0;
  policy.variance_ceiling = kf::vector<2>{0.5, 10.0};
  kf::guarded_filter filter{
      kf::ekf{constant_velocity{}, kf::vector<2>{0.0, 1.0}, kf::matrix<2, 2>::Identity(),
              kf::filter_options{.gate_probability = 0.999}},
      policy};
  kf::random_generator rng(41);
  cv_truth truth(0.1, 0.1);
  const auto step = [&](double offset) {
    truth.step(rng);
    REQUIRE(filter.predict(0.1));
    return filter.update(position_fix{}, kf::vector<1>{truth.fix(rng)[0] + offset}).status;
  };
  for (int k = 0; k < 50; ++k) REQUIRE(step(0.0) == kf::status::accepted);
  // One 100 m outlier among ordinary fixes: gated, and clipped at χ²₀.₉₉(1) = 6.6 in the window.
  CHECK(step(100.0) == kf::status::gated);
  for (int k = 0; k < 30; ++k) REQUIRE(step(0.0) == kf::status::accepted);
  CHECK(filter.health().divergence_events == 0);
  // A 100 m jump that lasts: every fix gated, the window fills at the clip and crosses its bound.
  const kf::matrix<2, 2> P_before = filter.P();
  int gated = 0;
  while (filter.health().divergence_events == 0 && gated < 20)
    gated += step(100.0) == kf::status::gated;
  // One clipped NIS (6.6) with nine ordinary ones stays below χ²₀.₉₉₉(10) = 29.6, as above;
  // ten clipped ones (66) are always over it. Measured: the third crosses.
  CHECK(gated >= 2);
  CHECK(gated <= 10);
  CHECK(filter.health().inflations == 1);
  CHECK(filter.P()(0, 0) > 1.5 * P_before(0, 0));
  CHECK(filter.P()(0, 0) <= 0.5 * (1 + bound_rel_tol));  // the ceiling holds after the inflation
  CHECK(filter.health().window_updates == 0);
  CHECK(filter.health().window_nis == 0.0);
}

TEST_CASE("a covariance_health policy out of range is rejected, naming the field") {
  using filter_type = kf::ekf<constant_velocity>;
  const filter_type filter{constant_velocity{}, kf::vector<2>{0.0, 1.0},
                           kf::matrix<2, 2>::Identity()};
  const auto rejects = [&](const kf::covariance_health<2>& policy, const char* field) {
    CAPTURE(field);
    CHECK_THROWS_WITH_AS(kf::guarded_filter(filter, policy), doctest::Contains(field),
                         std::invalid_argument);
  };
  kf::covariance_health<2> p;
  p.variance_floor[1] = -1.0;
  rejects(p, "variance_floor[1]");
  p = {};
  p.variance_floor[0] = std::numeric_limits<double>::quiet_NaN();
  rejects(p, "variance_floor[0]");
  p = {};
  p.variance_ceiling[0] = 0.0;
  rejects(p, "variance_ceiling[0]");
  p = {};
  p.variance_floor[1] = 2.0;
  p.variance_ceiling[1] = 1.0;
  rejects(p, "exceeds variance_ceiling[1]");
  p = {};
  p.nis_window = kf::covariance_health<2>::max_nis_window + 1;
  rejects(p, "nis_window");
  p = {};
  p.divergence_probability = 1.0;
  rejects(p, "divergence_probability");
  p = {};
  p.divergence_inflation = 0.5;
  rejects(p, "divergence_inflation");
  p = {};
  p.recovery_after_refusals = -1;
  rejects(p, "recovery_after_refusals");
  p = {};
  p.recovery_after_refusals = 3;
  p.recovery_covariance = kf::matrix<2, 2>{{1.0, 2.0}, {2.0, 1.0}};
  rejects(p, "recovery_covariance must be symmetric positive definite");
  p.recovery_covariance = kf::matrix<2, 2>{{1.0, 0.1}, {0.0, 1.0}};
  rejects(p, "recovery_covariance must be symmetric positive definite");
  p.recovery_covariance(1, 1) = std::numeric_limits<double>::infinity();
  rejects(p, "(it holds a NaN or an Inf)");
  p = {};
  p.recovery_covariance(0, 0) = -1.0;  // not read while recovery is off
  CHECK_NOTHROW(kf::guarded_filter(filter, p));
}

namespace {
/// position_fix with a symmetric, indefinite R: every filter refuses it (not_positive_definite),
/// a refusal that is not the gate's and not bad input.
struct indefinite_fix : position_fix {
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>{{-0.25}}; }
};

/// The recovery covariance of the tests below, and how close a square-root filter's S Sᵀ of it
/// comes back (its Cholesky factor, squared: a few ulps of the largest entry).
const kf::matrix<2, 2> recovery_P{{4.0, 0.5}, {0.5, 9.0}};
constexpr double recovery_rel_tol = 1e-14;
}  // namespace

TEST_CASE_TEMPLATE(
    "the recovery re-initialises P after refusals in a row of the filter's own, and only those",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  kf::covariance_health<2> policy;
  policy.recovery_after_refusals = 3;
  policy.recovery_covariance = recovery_P;
  kf::guarded_filter guarded{
      filter_type{constant_velocity{}, kf::vector<2>{0.0, 1.0}, 0.01 * kf::matrix<2, 2>::Identity(),
                  kf::filter_options{.gate_probability = 0.999}},
      policy};
  const auto refuse = [&] {
    CHECK(guarded.update(indefinite_fix{}, kf::vector<1>{0.0}).status ==
          kf::status::not_positive_definite);
  };
  refuse();
  refuse();
  CHECK(guarded.health().refused_updates_in_a_row == 2);
  // The caller's bad input and the gate's verdict neither count nor reset the count.
  CHECK(guarded.update(position_fix{}, kf::vector<1>{std::nan("")}).status ==
        kf::status::non_finite_input);
  CHECK(guarded.predict(-0.1).status == kf::status::invalid_time_step);
  REQUIRE(guarded.predict(0.1));  // an accepted predict leaves the update count alone
  const kf::matrix<2, 2> P_start = guarded.P();
  CHECK(guarded.update(position_fix{}, kf::vector<1>{1e3}).status == kf::status::gated);
  CHECK(guarded.health().refused_updates_in_a_row == 2);
  CHECK(bitwise_equal(guarded.P(), P_start));
  // An accepted step starts the count again.
  REQUIRE(guarded.update(position_fix{}, kf::vector<1>{0.05}));
  CHECK(guarded.health().refused_updates_in_a_row == 0);
  refuse();
  refuse();
  CHECK(guarded.health().recoveries == 0);
  const kf::vector<2> x_before = guarded.x();
  refuse();  // the third in a row: P ← recovery_covariance, x kept
  CHECK(guarded.health().recoveries == 1);
  CHECK(guarded.health().refused_updates_in_a_row == 0);
  CHECK(bitwise_equal(guarded.x(), x_before));
  CHECK(((guarded.P() - recovery_P).cwiseAbs().maxCoeff() <= recovery_rel_tol * 9.0));
  REQUIRE(guarded.predict(0.1));
  REQUIRE(guarded.update(position_fix{}, kf::vector<1>{0.2}));
}

TEST_CASE_TEMPLATE(
    "a filter stuck on a P0 of 1e-300 next to 1e300 listens again after the guard's recovery",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  // Variances 600 orders of magnitude apart: no update in doubles can use such a P, and the bare
  // filters refuse step after step (which ones, and whether in predict or update, depends on the
  // filter's arithmetic: measured, kf::ukf and kf::sr_ekf are stuck on all three for ever).
  const kf::matrix<2, 2> P0s[] = {kf::matrix<2, 2>{{1e-300, 0.0}, {0.0, 1e300}},
                                  kf::matrix<2, 2>{{1e300, 0.0}, {0.0, 1e-300}},
                                  kf::matrix<2, 2>{{1e300, 1e-300}, {1e-300, 1e300}}};
  constexpr int steps = 40;
  kf::covariance_health<2> policy;
  policy.recovery_after_refusals = 3;
  policy.recovery_covariance = recovery_P;
  for (const kf::matrix<2, 2>& P0 : P0s) {
    CAPTURE(P0);
    const filter_type start{constant_velocity{}, kf::vector<2>{0.0, 1.0}, P0};
    filter_type bare = start;
    kf::guarded_filter guarded{start, policy};
    kf::random_generator rng(17);
    cv_truth truth(0.1, 0.1);
    std::vector<kf::vector<1>> fixes;
    int bare_refused = 0;
    int guarded_refused_late = 0;       // in the last 10 steps
    int last_recovery = -1;             // the step of the last recovery,
    bool recovered_in_predict = false;  // in its predict (then its update used the new P)
    kf::vector<2> x_at_recovery = kf::vector<2>::Zero();
    double x_error_at_recovery = 0.0;  // |x − truth| then
    for (int k = 0; k < steps; ++k) {
      truth.step(rng);
      fixes.push_back(truth.fix(rng));
      const bool bare_predicted = bool(bare.predict(0.1));
      const bool bare_updated = bool(bare.update(position_fix{}, fixes[k]));  // either way
      bare_refused += !(bare_predicted && bare_updated);
      const long long recoveries = guarded.health().recoveries;
      const bool predicted = bool(guarded.predict(0.1));
      if (guarded.health().recoveries != recoveries) {
        last_recovery = k;
        recovered_in_predict = true;
        x_at_recovery = guarded.x();
        x_error_at_recovery = (x_at_recovery - truth.x).cwiseAbs().maxCoeff();
      }
      const bool updated = bool(guarded.update(position_fix{}, fixes[k]));
      if (guarded.health().recoveries != recoveries && last_recovery != k) {
        last_recovery = k;
        recovered_in_predict = false;
        x_at_recovery = guarded.x();
        x_error_at_recovery = (x_at_recovery - truth.x).cwiseAbs().maxCoeff();
      }
      if (k >= steps - 10) guarded_refused_late += !(predicted && updated);
    }
    if (bare_refused == 0) {  // nothing refused: the guard did nothing
      CHECK(guarded.health().recoveries == 0);
      CHECK(bitwise_equal(guarded.P(), bare.P()));
      continue;
    }
    MESSAGE(std::string(kf::filter_traits<filter_type>::name)
            << ": the bare filter refused " << bare_refused << " of " << steps
            << " steps; the guard recovered " << guarded.health().recoveries
            << " time(s), |x - truth| = " << x_error_at_recovery << " at the last");
    REQUIRE(last_recovery >= 0);
    if (x_error_at_recovery > 1e6) {
      // The recovery keeps x, and here x itself is lost: a sigma-point predict with σ = 1e150
      // computes its mean to ε σ ≈ 1e133, statistically nothing, but no P of a few m² can sit
      // next to it (doubles near 1e133 are 1e117 apart). Only the caller can mend that, by
      // resetting x from a measurement (docs/robustness.md); the guard did what it can.
      CHECK(guarded.health().recoveries >= 1);
      continue;
    }
    // Brought back: it listens to the last ten fixes, and its P is that of a filter started
    // from the state it had at its (last) recovery with the recovery covariance.
    CHECK(guarded_refused_late == 0);
    filter_type replay{constant_velocity{}, x_at_recovery, recovery_P};
    if (recovered_in_predict) REQUIRE(replay.update(position_fix{}, fixes[last_recovery]));
    for (int k = last_recovery + 1; k < steps; ++k) {
      REQUIRE(replay.predict(0.1));
      REQUIRE(replay.update(position_fix{}, fixes[k]));
    }
    CHECK(((guarded.P() - replay.P()).cwiseAbs().maxCoeff() <= recovery_rel_tol * 9.0));
    CHECK(((guarded.x() - replay.x()).cwiseAbs().maxCoeff() <= 1e-12));
    CHECK(guarded.P()(0, 0) < 0.25);  // it knows the position better than one fix
  }
}

TEST_CASE_TEMPLATE(
    "symmetrisation is not optional: the covariance forms return an exactly symmetric P after "
    "every step, the square-root forms a lower-triangular factor",
    Variant, KF_ALL_VARIANTS) {
  // A rotation-like F with irrational entries makes F P Fᵀ asymmetric in its last bits.
  struct rotating {
    using state = kf::vector<2>;
    kf::matrix<2, 2> A{{std::cos(0.3), -std::sin(0.3) / 3}, {std::sin(0.3) * 3, std::cos(0.3)}};
    state f(const state& x, double) const { return A * x; }
    kf::matrix<2, 2> F(const state&, double) const { return A; }
    kf::matrix<2, 2> Q(const state&, double) const { return 1e-3 * kf::matrix<2, 2>::Identity(); }
  };
  typename Variant::template filter<rotating> filter{rotating{}, kf::vector<2>{1.0, 0.0},
                                                     kf::matrix<2, 2>{{2.0, 0.7}, {0.7, 1.3}}};
  kf::random_generator rng(5);
  for (int k = 0; k < 100; ++k) {
    REQUIRE(filter.predict(0.1));
    if constexpr (Variant::square_root)
      CHECK(filter.sqrt_P().isLowerTriangular(0.0));
    else
      CHECK(filter.P()(0, 1) == filter.P()(1, 0));
    REQUIRE(filter.update(position_fix{}, kf::vector<1>{rng.normal()}));
    if constexpr (!Variant::square_root) CHECK(filter.P()(0, 1) == filter.P()(1, 0));
  }
}
