// SPDX-License-Identifier: MIT
// The analysis tools: consistency (NEES, NIS, their Monte Carlo averages against chi-square
// bounds, innovation whiteness), the seeded Monte Carlo runner, observability (variance ratio,
// per-sensor variance reduction, the Gramian) and the error budget. One filter instantiation,
// kf::ekf on a 2-state constant-velocity model, serves them all (compile time).
#include <boost/math/distributions/chi_squared.hpp>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <kf/chi_square.hpp>
#include <kf/consistency.hpp>
#include <kf/ekf.hpp>
#include <kf/error_budget.hpp>
#include <kf/monte_carlo.hpp>
#include <kf/observability.hpp>
#include <kf/random.hpp>
#include <stdexcept>
#include <string>
#include <vector>

#include "support/eigen_doctest.hpp"
#include "support/linear_models.hpp"

using kf::testing::linear_measurement;
using kf::testing::linear_process;
using kf::testing::near;

namespace {

using cv_filter = kf::ekf<linear_process<2>>;
using scalar_sensor = linear_measurement<2, 1>;

// ---------------------------------------------------------------------------------------------
// The constant-velocity system every test uses: state [position m, velocity m/s], dt = 1 s.

constexpr double dt = 1.0;

kf::matrix<2, 2> white_acceleration_Q(double q) {
  return q * kf::matrix<2, 2>{{dt * dt * dt / 3, dt * dt / 2}, {dt * dt / 2, dt}};
}

linear_process<2> constant_velocity(double q) {
  linear_process<2> p;
  p.A = kf::matrix<2, 2>{{1, dt}, {0, 1}};
  p.Qd = white_acceleration_Q(q);
  return p;
}

scalar_sensor position_sensor(double sigma) {
  scalar_sensor s;
  s.Hm = kf::matrix<1, 2>{{1, 0}};
  s.Rm = kf::matrix<1, 1>{{sigma * sigma}};
  return s;
}

scalar_sensor velocity_sensor(double sigma) {
  scalar_sensor s;
  s.Hm = kf::matrix<1, 2>{{0, 1}};
  s.Rm = kf::matrix<1, 1>{{sigma * sigma}};
  return s;
}

constexpr double true_q = 0.1;          // [m²/s³]
constexpr double position_sigma = 0.5;  // [m]
const kf::vector<2> x0{0.0, 1.0};
const kf::matrix<2, 2> P0{{1.0, 0.0}, {0.0, 0.25}};

/// One simulated run: the truth drawn from x0, P0 and true_q, a filter over `filter_process`.
/// It runs on a Monte Carlo worker thread, so it reports failure by throwing, never by a doctest
/// macro (those are not thread-safe); the tests CHECK the returned record.
struct run_record {
  std::vector<double> nees;
  std::vector<double> nis;
  std::vector<kf::vector<1>> innovations;
  std::vector<kf::matrix<1, 1>> innovation_covariances;
};

run_record simulate(const linear_process<2>& filter_process, int steps, kf::random_generator& rng) {
  const linear_process<2> truth_process = constant_velocity(true_q);
  const scalar_sensor sensor = position_sensor(position_sigma);
  const Eigen::LLT<kf::matrix<2, 2>> sqrt_P0(P0);
  const Eigen::LLT<kf::matrix<2, 2>> sqrt_Q(truth_process.Qd);
  kf::vector<2> truth = x0 + sqrt_P0.matrixL() * kf::vector<2>{rng.normal(), rng.normal()};
  cv_filter filter{filter_process, x0, P0};
  run_record out;
  for (int k = 0; k < steps; ++k) {
    truth = truth_process.A * truth + sqrt_Q.matrixL() * kf::vector<2>{rng.normal(), rng.normal()};
    const kf::vector<1> z{truth[0] + position_sigma * rng.normal()};
    if (!filter.predict(dt)) throw std::runtime_error("predict rejected");
    const auto result = filter.update(sensor, z);
    if (!result) throw std::runtime_error("update rejected");
    out.nees.push_back(kf::nees(filter.x() - truth, filter.P()));
    out.nis.push_back(result.nis);
    out.innovations.push_back(result.innovation);
    out.innovation_covariances.push_back(result.innovation_covariance);
  }
  return out;
}

std::vector<std::vector<double>> column(const std::vector<run_record>& runs,
                                        std::vector<double> run_record::*member) {
  std::vector<std::vector<double>> out;
  for (const run_record& r : runs) out.push_back(r.*member);
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Consistency.

TEST_CASE("the averaged chi-square bounds are the Boost quantiles divided by the run count") {
  // Boost's and kf's own quantile (both accurate to ~1e-13) agree far below this.
  constexpr double quantile_rel_tol = 1e-10;
  for (const int dimension : {1, 2, 6}) {
    for (const int runs : {1, 50, 200}) {
      const auto b = kf::averaged_chi_square_bounds(dimension, runs, 0.05);
      const double dof = dimension * runs;
      const boost::math::chi_squared_distribution<double> chi2(dof);
      CAPTURE(dimension);
      CAPTURE(runs);
      CHECK(near(b.lower, boost::math::quantile(chi2, 0.025) / runs, 0, quantile_rel_tol));
      CHECK(near(b.upper, boost::math::quantile(chi2, 0.975) / runs, 0, quantile_rel_tol));
      CHECK(near(b.lower, kf::chi_square_quantile(0.025, dof) / runs, 0, quantile_rel_tol));
      CHECK(near(b.upper, kf::chi_square_quantile(0.975, dof) / runs, 0, quantile_rel_tol));
    }
  }
  // Bar-Shalom, Li & Kirubarajan's example (§5.4.2): 50 runs of a 2-state NEES, χ²(100) gives
  // [74.222, 129.561]/50 (printed tables: 3 decimals, so 5e-4 absolute on the quantile).
  constexpr double table_abs_tol = 5e-4;
  const auto b = kf::averaged_chi_square_bounds(2, 50);
  CHECK(near(50 * b.lower, 74.222, table_abs_tol, 0));
  CHECK(near(50 * b.upper, 129.561, table_abs_tol, 0));
  CHECK(b.contains(2.0));
  CHECK_FALSE(b.contains(1.4));
  CHECK_FALSE(b.contains(2.7));
  CHECK_THROWS_AS(static_cast<void>(kf::averaged_chi_square_bounds(0, 10)), std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::averaged_chi_square_bounds(2, 0)), std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::averaged_chi_square_bounds(2, 10, 1.0)),
                  std::invalid_argument);
}

TEST_CASE("nees and nis are the quadratic forms of the inverse covariance and refuse a bad one") {
  const kf::vector<2> e{0.3, -1.2};
  const kf::matrix<2, 2> P{{2.0, 0.4}, {0.4, 0.5}};
  // A Cholesky solve against an explicit 2×2 inverse: a few ulps apart.
  constexpr double quadratic_rel_tol = 1e-14;
  CHECK(near(kf::nees(e, P), e.dot(P.inverse() * e), 0, quadratic_rel_tol));
  const kf::vector<1> y{0.7};
  CHECK(near(kf::nis(y, kf::matrix<1, 1>{{0.49}}), 1.0, 0, quadratic_rel_tol));
  const kf::matrix<2, 2> indefinite{{1.0, 2.0}, {2.0, 1.0}};
  const kf::matrix<2, 2> asymmetric{{1.0, 0.5}, {0.0, 1.0}};
  CHECK_THROWS_WITH_AS(static_cast<void>(kf::nees(e, indefinite)),
                       "kf::nees: the covariance P is not finite and symmetric positive definite",
                       std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::nees(e, asymmetric)), std::invalid_argument);
  CHECK_THROWS_WITH_AS(static_cast<void>(kf::nees(kf::vector<2>{NAN, 0.0}, P)),
                       "kf::nees: the estimation error is not finite", std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::nis(y, kf::matrix<1, 1>{{0.0}})), std::invalid_argument);
}

TEST_CASE(
    "over 200 Monte Carlo runs the averaged NEES and NIS of the correct filter lie inside the "
    "95 percent bounds and a filter with Q scaled by 0.01 is rejected") {
  constexpr int runs = 200;
  constexpr int steps = 100;
  const kf::monte_carlo campaign;  // every core; the results do not depend on how many
  const auto correct = campaign.run(runs, 2024, [](std::size_t, kf::random_generator& rng) {
    return simulate(constant_velocity(true_q), steps, rng);
  });
  const auto mistuned = campaign.run(runs, 2024, [](std::size_t, kf::random_generator& rng) {
    return simulate(constant_velocity(0.01 * true_q), steps, rng);
  });

  const kf::averaged_statistic nees = kf::average_over_runs(column(correct, &run_record::nees), 2);
  const kf::averaged_statistic nis = kf::average_over_runs(column(correct, &run_record::nis), 1);
  const kf::averaged_statistic bad_nees =
      kf::average_over_runs(column(mistuned, &run_record::nees), 2);
  const kf::averaged_statistic bad_nis =
      kf::average_over_runs(column(mistuned, &run_record::nis), 1);
  MESSAGE("NEES bounds [" << nees.bounds.lower << ", " << nees.bounds.upper << "], NIS bounds ["
                          << nis.bounds.lower << ", " << nis.bounds.upper << "]");
  MESSAGE("correct: NEES inside " << nees.steps_inside << "/" << steps << ", mean "
                                  << nees.overall_mean << "; NIS inside " << nis.steps_inside << "/"
                                  << steps << ", mean " << nis.overall_mean);
  MESSAGE("Q x 0.01: NEES inside " << bad_nees.steps_inside << "/" << steps << ", mean "
                                   << bad_nees.overall_mean << "; NIS inside "
                                   << bad_nis.steps_inside << "/" << steps << ", mean "
                                   << bad_nis.overall_mean);
  // 95 of 100 steps are expected inside; the steps share the same 200 runs, so their outcomes
  // are correlated and 88 leaves room for that, far above what an inconsistent filter reaches.
  constexpr double consistent_fraction = 0.88;
  CHECK(nees.fraction_inside() >= consistent_fraction);
  CHECK(nis.fraction_inside() >= consistent_fraction);
  // Over all 20 000 (correlated) samples the mean is within 10 % of its expectation.
  constexpr double mean_rel_tol = 0.1;
  CHECK(near(nees.overall_mean, 2.0, 0, mean_rel_tol));
  CHECK(near(nis.overall_mean, 1.0, 0, mean_rel_tol));
  // The mistuned filter takes the acceleration noise for 100 times smaller than it is:
  // once P0 is forgotten (a few steps) its NEES and NIS average leave the bounds for good.
  constexpr double rejected_fraction = 0.2;
  CHECK(bad_nees.fraction_inside() <= rejected_fraction);
  CHECK(bad_nis.fraction_inside() <= rejected_fraction);
  CHECK(bad_nees.overall_mean > nees.bounds.upper);

  CHECK_THROWS_AS(static_cast<void>(kf::average_over_runs({{1.0, 2.0}, {1.0}}, 1)),
                  std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::average_over_runs({{1.0, -2.0}}, 1)),
                  std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::average_over_runs({}, 1)), std::invalid_argument);
}

TEST_CASE("the whiteness test passes white noise and rejects an autocorrelated sequence") {
  constexpr std::size_t samples = 1000;
  constexpr int lags = 10;
  kf::random_generator rng(7);
  std::vector<double> white(samples), ar1(samples);
  double previous = 0;
  for (std::size_t k = 0; k < samples; ++k) {
    white[k] = rng.normal();
    previous = 0.5 * previous + rng.normal();  // AR(1), ρ(j) = 0.5^j
    ar1[k] = previous;
  }
  const kf::whiteness_result w = kf::whiteness_test(white, lags);
  const kf::whiteness_result a = kf::whiteness_test(ar1, lags);
  MESSAGE("white: statistic " << w.statistic << " (threshold " << w.threshold << "), "
                              << w.lags_outside << " lags outside ±" << w.bound[0]
                              << "; AR(1): statistic " << a.statistic << ", rho(1) "
                              << a.autocorrelation[0]);
  CHECK(w.white());
  CHECK_FALSE(a.white());
  // ρ(1) of the AR(1) sequence estimates 0.5 to within a few 1/√N ≈ 0.03.
  constexpr double rho_abs_tol = 0.1;
  CHECK(near(a.autocorrelation[0], 0.5, rho_abs_tol, 0));
  // The bound is z_{0.975}/√(N − j), the 0.975 quantile of χ²(10) the threshold.
  constexpr double quantile_rel_tol = 1e-10;
  CHECK(near(w.bound[0], 1.959963984540054 / std::sqrt(samples - 1.0), 0, quantile_rel_tol));
  CHECK(near(w.threshold, kf::chi_square_quantile(0.95, lags), 0, quantile_rel_tol));
  CHECK_THROWS_AS(static_cast<void>(kf::whiteness_test(white, 0)), std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::whiteness_test(std::vector<double>(20, 0.0), 3)),
                  std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::whiteness_test({1.0, NAN, 1.0}, 1)), std::invalid_argument);
}

TEST_CASE(
    "the innovations of the correct filter pass the whiteness test at its nominal rate and the "
    "mistuned filter's fail it") {
  constexpr int runs = 200;
  constexpr int steps = 200;
  constexpr int lags = 10;
  constexpr double alpha = 0.05;
  const kf::monte_carlo campaign;
  const auto rejected = [&](double q) {
    const auto records = campaign.run(runs, 99, [q](std::size_t, kf::random_generator& rng) {
      return simulate(constant_velocity(q), steps, rng);
    });
    int count = 0;
    for (const run_record& r : records)
      count +=
          kf::whiteness_test(r.innovations, r.innovation_covariances, lags, alpha).white() ? 0 : 1;
    return count;
  };
  const int correct = rejected(true_q);
  const int mistuned = rejected(0.01 * true_q);
  MESSAGE("runs rejected as not white: correct filter "
          << correct << "/" << runs << " (" << alpha << " expected), Q x 0.01 " << mistuned << "/"
          << runs);
  // A white sequence is rejected with probability alpha: 10 of 200 runs expected, binomial
  // σ = √(200·0.05·0.95) ≈ 3.1; 3.5σ above the expectation is a 1-in-4000 false failure.
  constexpr int max_false_rejections = 21;
  CHECK(correct <= max_false_rejections);
  // The mistuned filter's gain is too small, so its innovations stay correlated for many steps:
  // nearly every run is rejected (90 % asked).
  constexpr int min_true_rejections = 180;
  CHECK(mistuned >= min_true_rejections);

  // The vector form whitens with S: the same innovations, scaled by 10 with S scaled by 100,
  // give the same statistic to rounding.
  kf::random_generator rng(5);
  const run_record r = simulate(constant_velocity(true_q), steps, rng);
  std::vector<kf::vector<1>> scaled = r.innovations;
  std::vector<kf::matrix<1, 1>> scaled_S = r.innovation_covariances;
  for (auto& y : scaled) y *= 10;
  for (auto& S : scaled_S) S *= 100;
  constexpr double rounding_rel_tol = 1e-12;
  CHECK(near(kf::whiteness_test(scaled, scaled_S, lags).statistic,
             kf::whiteness_test(r.innovations, r.innovation_covariances, lags).statistic, 0,
             rounding_rel_tol));
  scaled_S[3] = kf::matrix<1, 1>{{-1.0}};
  CHECK_THROWS_AS(static_cast<void>(kf::whiteness_test(scaled, scaled_S, lags)),
                  std::invalid_argument);
  scaled_S.pop_back();
  CHECK_THROWS_AS(static_cast<void>(kf::whiteness_test(scaled, scaled_S, lags)),
                  std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// The Monte Carlo runner.

TEST_CASE("the Monte Carlo runner gives the same results in run order for any thread count") {
  const auto draw = [](std::size_t i, kf::random_generator& rng) {
    std::vector<double> v{static_cast<double>(i)};
    for (int k = 0; k < 1000; ++k) v.push_back(rng.normal());
    return v;
  };
  const auto one = kf::monte_carlo(1).run(64, 42, draw);
  const auto two = kf::monte_carlo(2).run(64, 42, draw);
  const auto five = kf::monte_carlo(5).run(64, 42, draw);
  REQUIRE(one.size() == 64);
  CHECK(one == two);  // bitwise: the same doubles in the same order
  CHECK(one == five);
  for (std::size_t i = 0; i < one.size(); ++i) {
    CHECK(one[i][0] == static_cast<double>(i));
    kf::random_generator rng(kf::run_seed(42, i));
    CHECK(one[i][1] == rng.normal());  // run i draws from run_seed(seed, i)
  }
  CHECK(one[0] != one[1]);
  CHECK(kf::monte_carlo(1).run(64, 43, draw) != one);
  CHECK(kf::monte_carlo(2).run(0, 42, draw).empty());
  CHECK(kf::monte_carlo(3).threads() == 3);
  CHECK(kf::monte_carlo().threads() >= 1);
  CHECK(kf::run_seed(42, 0) != kf::run_seed(42, 1));
  CHECK(kf::run_seed(42, 1) != kf::run_seed(43, 0));
}

TEST_CASE("an exception in a Monte Carlo run reaches the caller, the lowest-indexed one first") {
  const auto failing = [](std::size_t i, kf::random_generator& rng) {
    if (i == 9) throw std::runtime_error("run 9 failed");
    if (i == 5) throw std::runtime_error("run 5 failed");
    return rng.uniform();
  };
  for (const unsigned threads : {1u, 2u, 4u}) {
    CAPTURE(threads);
    CHECK_THROWS_WITH_AS(static_cast<void>(kf::monte_carlo(threads).run(40, 1, failing)),
                         "run 5 failed", std::runtime_error);
  }
  const auto last_fails = [](std::size_t i, kf::random_generator&) {
    if (i == 39) throw std::logic_error("the last run failed");
    return i;
  };
  CHECK_THROWS_AS(static_cast<void>(kf::monte_carlo(2).run(40, 1, last_fails)), std::logic_error);
}

// ---------------------------------------------------------------------------------------------
// Observability.

TEST_CASE(
    "the Gramian of a constant-velocity model has full rank with position fixes and rank 1 with "
    "velocity only, whose least observable direction is the position") {
  constexpr int K = 5;
  const double r = 0.25;
  const std::vector<kf::matrix<2, 2>> F(K - 1, constant_velocity(true_q).A);
  const std::vector<kf::matrix<1, 1>> R(K, kf::matrix<1, 1>{{r}});
  const std::vector<kf::matrix<1, 2>> H_position(K, kf::matrix<1, 2>{{1, 0}});
  const std::vector<kf::matrix<1, 2>> H_velocity(K, kf::matrix<1, 2>{{0, 1}});

  // H Φ(k, 0) = [1, k dt], so W = (1/r) Σₖ [[1, k], [k, k²]] for k = 0 … 4.
  const kf::matrix<2, 2> W = kf::observability_gramian(F, H_position, R);
  const kf::matrix<2, 2> expected = kf::matrix<2, 2>{{5, 10}, {10, 30}} / r;
  constexpr double sum_rel_tol =
      1e-14;  // sums of small integers over 0.25: exact but for a few ulp
  CHECK(near(W, expected, 0, sum_rel_tol));
  const auto full = kf::analyse_observability(W);
  CHECK(full.rank == 2);
  CHECK(full.full_rank());
  MESSAGE("position fixes: eigenvalues " << full.eigenvalues.transpose() << ", condition "
                                         << full.condition_number());

  const kf::matrix<2, 2> Wv = kf::observability_gramian(F, H_velocity, R);
  const auto deficient = kf::analyse_observability(Wv);
  MESSAGE("velocity only: eigenvalues " << deficient.eigenvalues.transpose());
  CHECK(deficient.rank == 1);
  CHECK_FALSE(deficient.full_rank());
  // The least observable direction is ±[1, 0], the position, with eigenvalue 0 (Wv = diag(0, 20)
  // exactly, so the eigen-solver's answer is exact up to its own rounding).
  constexpr double eigen_abs_tol = 1e-12;
  CHECK(near(std::abs(deficient.least_observable()[0]), 1.0, eigen_abs_tol, 0));
  CHECK(near(deficient.least_observable()[1], 0.0, eigen_abs_tol, 0));
  CHECK(near(deficient.eigenvalues[0], 0.0, eigen_abs_tol, 0));
  CHECK(near(deficient.eigenvalues[1], K / r, 0, sum_rel_tol));
  CHECK(deficient.unobservable_directions().cols() == 1);
  CHECK(std::isinf(deficient.condition_number()));

  CHECK_THROWS_AS(static_cast<void>(kf::observability_gramian(
                      F, H_position, std::vector<kf::matrix<1, 1>>(K, kf::matrix<1, 1>{{-1.0}}))),
                  std::invalid_argument);
  const std::vector<kf::matrix<2, 2>> too_many_F(K, constant_velocity(true_q).A);
  CHECK_THROWS_AS(static_cast<void>(kf::observability_gramian(too_many_F, H_position, R)),
                  std::invalid_argument);
  CHECK_THROWS_AS(
      static_cast<void>(kf::analyse_observability(kf::matrix<2, 2>{{1.0, 0.0}, {NAN, 1.0}})),
      std::invalid_argument);
}

namespace {

// A nonlinear sensor: half the squared position (a template h, so H comes from automatic
// differentiation: H = [p, 0], no information where p = 0).
struct half_square_position {
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  template <class T>
  kf::vector<1, T> h(const kf::vector<2, T>& x) const {
    return kf::vector<1, T>{0.5 * x[0] * x[0]};
  }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>{{0.01}}; }
};

}  // namespace

TEST_CASE("the Gramian linearised along a trajectory sees what the linearisation sees") {
  const linear_process<2> process = constant_velocity(true_q);
  const half_square_position sensor;
  constexpr int K = 6;
  std::vector<kf::vector<2>> moving, resting;
  for (int k = 0; k < K; ++k) {
    moving.push_back(kf::vector<2>{k * dt, 1.0});  // from p = 0 at 1 m/s
    resting.push_back(kf::vector<2>{0.0, 0.0});    // at p = 0, where H = 0
  }
  // The same Gramian from the explicit sequences Hₖ = [pₖ, 0] and Fₖ = A.
  std::vector<kf::matrix<1, 2>> H;
  for (const auto& x : moving) H.push_back(kf::matrix<1, 2>{{x[0], 0}});
  const kf::matrix<2, 2> explicit_W =
      kf::observability_gramian(std::vector<kf::matrix<2, 2>>(K - 1, process.A), H,
                                std::vector<kf::matrix<1, 1>>(K, kf::matrix<1, 1>{{0.01}}));
  const kf::matrix<2, 2> W = kf::observability_gramian(process, sensor, moving, dt);
  // Automatic differentiation gives H exactly; the sums then differ only by their order.
  constexpr double linearised_rel_tol = 1e-14;
  CHECK(near(W, explicit_W, 0, linearised_rel_tol));
  CHECK(kf::analyse_observability(W).rank == 2);
  const kf::matrix<2, 2> W_rest = kf::observability_gramian(process, sensor, resting, dt);
  CHECK(W_rest == kf::matrix<2, 2>::Zero());
  CHECK(kf::analyse_observability(W_rest).rank == 0);

  // The window form, with transitions and measurements interleaved freely.
  kf::observability_window<2> window;
  window.observe(sensor, moving[0]);
  for (int k = 1; k < K; ++k) {
    window.propagate(process, moving[k - 1], dt);
    window.observe(sensor, moving[k]);
  }
  CHECK(window.gramian() == W);
  CHECK(window.measurements() == K);
  CHECK(near(window.transition(), kf::matrix<2, 2>{{1, (K - 1) * dt}, {0, 1}}, 0,
             linearised_rel_tol));
  CHECK(window.analyse().rank == 2);
  CHECK_THROWS_AS(window.propagate(kf::matrix<2, 2>::Constant(INFINITY)), std::invalid_argument);
}

TEST_CASE(
    "the variance ratio stays at or above 1 for the unobserved position and per-sensor "
    "variance reductions add up") {
  constexpr int steps = 40;
  const linear_process<2> process = constant_velocity(true_q);
  const scalar_sensor position = position_sensor(position_sigma);
  const scalar_sensor velocity = velocity_sensor(0.2);

  // Velocity only: the initial position is never informed, so P_pp(t) ≥ P_pp(0) throughout.
  cv_filter velocity_only{process, x0, P0};
  cv_filter both{process, x0, P0};
  std::vector<kf::matrix<2, 2>> history_v{P0}, history_b{P0};
  kf::variance_reduction<2> reduction;
  kf::vector<2> expected_position = kf::vector<2>::Zero();
  kf::vector<2> expected_velocity = kf::vector<2>::Zero();
  const auto expected_reduction = [](const kf::matrix<2, 2>& P, const scalar_sensor& s) {
    // P⁻ − P⁺ = K S Kᵀ = (P Hᵀ)(P Hᵀ)ᵀ / S for a scalar measurement.
    const kf::vector<2> PHt = P * s.Hm.transpose();
    const double S = (s.Hm * PHt)(0, 0) + s.Rm(0, 0);
    return kf::vector<2>(PHt.cwiseProduct(PHt) / S);
  };
  for (int k = 0; k < steps; ++k) {
    REQUIRE(velocity_only.predict(dt));
    REQUIRE(velocity_only.update(velocity, kf::vector<1>{1.0}));
    history_v.push_back(velocity_only.P());

    REQUIRE(both.predict(dt));
    kf::matrix<2, 2> prior = both.P();
    expected_position += expected_reduction(prior, position);
    REQUIRE(both.update(position, kf::vector<1>{k * dt}));
    reduction.record("position", prior, both.P());
    prior = both.P();
    expected_velocity += expected_reduction(prior, velocity);
    REQUIRE(both.update(velocity, kf::vector<1>{1.0}));
    reduction.record("velocity", prior, both.P());
    history_b.push_back(both.P());
  }
  const auto ratio_v = kf::variance_ratio(history_v);
  const auto ratio_b = kf::variance_ratio(history_b);
  REQUIRE(ratio_v.size() == steps + 1);
  CHECK(ratio_v[0] == kf::vector<2>::Ones());
  double min_position_ratio = ratio_v[1][0];
  for (const auto& r : ratio_v) min_position_ratio = std::min(min_position_ratio, r[0]);
  MESSAGE("velocity only: min position ratio "
          << min_position_ratio << ", final ratios " << ratio_v.back().transpose()
          << "; both sensors: final ratios " << ratio_b.back().transpose());
  constexpr double rounding_abs_tol = 1e-12;  // of a ratio of order 1 after 40 steps
  CHECK(min_position_ratio >= 1.0 - rounding_abs_tol);
  // An observed state's variance falls well below its initial value within 40 steps (≈ 0.1 here);
  // an unobserved one stays at or above it.
  constexpr double observed_ratio = 0.2;
  CHECK(ratio_v.back()[1] < observed_ratio);  // the velocity is observed
  CHECK(ratio_b.back()[0] < observed_ratio);  // and with position fixes the position too
  CHECK(ratio_b.back()[1] < observed_ratio);

  REQUIRE(reduction.sensors().size() == 2);
  CHECK(reduction.sensors()[0].sensor == "position");
  CHECK(reduction.at("position").updates == steps);
  // The same sums, from P⁻ − P⁺ against K S Kᵀ: two orders of the same algebra.
  constexpr double reduction_rel_tol = 1e-12;
  CHECK(near(reduction.at("position").reduction, expected_position, 0, reduction_rel_tol));
  CHECK(near(reduction.at("velocity").reduction, expected_velocity, 0, reduction_rel_tol));
  CHECK(near(reduction.total(), expected_position + expected_velocity, 0, reduction_rel_tol));
  MESSAGE("variance reduction by the position fixes " << expected_position.transpose()
                                                      << ", by the velocity "
                                                      << expected_velocity.transpose());
  CHECK_THROWS_AS(static_cast<void>(reduction.at("gnss")), std::out_of_range);
  CHECK_THROWS_AS(reduction.record("position", kf::matrix<2, 2>::Constant(NAN), P0),
                  std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::variance_ratio(std::vector<kf::matrix<2, 2>>{})),
                  std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::variance_ratio(
                      std::vector<kf::matrix<2, 2>>{kf::matrix<2, 2>{{0.0, 0.0}, {0.0, 1.0}}})),
                  std::invalid_argument);
}

// ---------------------------------------------------------------------------------------------
// Error budget.

TEST_CASE(
    "the error budget's contributions sum to the total, which is the filter's P, and a zero "
    "source contributes zero") {
  constexpr int steps = 50;
  const double q_acceleration = 0.1;
  const kf::matrix<2, 2> Q_acceleration = white_acceleration_Q(q_acceleration);
  // A velocity random walk entering through G = [0, 1]ᵀ, and an idle noise block.
  const kf::matrix<2, 2> Q_walk =
      kf::noise_block(kf::matrix<2, 1>{{0}, {1}}, kf::matrix<1, 1>{{0.02}});
  const kf::matrix<2, 2> Q_idle = kf::matrix<2, 2>::Zero();
  linear_process<2> process = constant_velocity(q_acceleration);
  process.Qd = Q_acceleration + Q_walk + Q_idle;
  const scalar_sensor position = position_sensor(position_sigma);
  const scalar_sensor velocity = velocity_sensor(0.2);

  cv_filter filter{process, x0, P0};
  kf::error_budget<2> budget({{"initial position", kf::matrix<2, 2>{{P0(0, 0), 0}, {0, 0}}},
                              {"initial velocity", kf::matrix<2, 2>{{0, 0}, {0, P0(1, 1)}}}});
  for (int k = 0; k < steps; ++k) {
    REQUIRE(filter.predict(dt));
    budget.predict(process.A,
                   {{"acceleration", Q_acceleration}, {"velocity walk", Q_walk}, {"idle", Q_idle}});
    REQUIRE(filter.update(position, kf::vector<1>{0.0}));
    budget.update("position fix", position.Hm, position.Rm);
    if (k % 4 == 3) {
      REQUIRE(filter.update(velocity, kf::vector<1>{0.0}));
      budget.update("velocity fix", velocity.Hm, velocity.Rm);
    }
  }
  // The same Joseph recursion in another order (kf::ekf's gain by its own factorisation):
  // rounding of order 1e-16 per step, bounded because the filter is stable.
  constexpr double total_rel_tol = 1e-12;
  const double sum_error = kf::testing::relative_distance(budget.sum_of_sources(), budget.total());
  const double filter_error = kf::testing::relative_distance(budget.total(), filter.P());
  MESSAGE("relative distance: sum of sources to total " << sum_error << ", total to kf::ekf's P "
                                                        << filter_error);
  CHECK(near(budget.sum_of_sources(), budget.total(), 0, total_rel_tol));
  CHECK(near(budget.total(), filter.P(), 0, total_rel_tol));
  CHECK(budget.contribution("idle") == kf::matrix<2, 2>::Zero());  // exactly: F·0·Fᵀ = 0

  REQUIRE(budget.sources().size() == 7);
  CHECK(budget.sources()[0].name == "initial position");
  CHECK(budget.sources()[0].kind == kf::budget_source_kind::initial);
  CHECK(budget.sources()[2].kind == kf::budget_source_kind::process_noise);
  CHECK(budget.sources()[6].kind == kf::budget_source_kind::measurement_noise);

  // The table of position and velocity: each output's shares sum to 1.
  const kf::budget_table<2> table = budget.table(kf::matrix<2, 2>::Identity());
  const kf::budget_table<1> position_table = budget.table(kf::matrix<1, 2>{{1, 0}});
  for (int output = 0; output < 2; ++output) {
    double shares = 0;
    for (std::size_t r = 0; r < table.rows.size(); ++r) shares += table.share(r, output);
    CHECK(near(shares, 1.0, 0, total_rel_tol));
  }
  CHECK(near(table.sum(), table.total, 0, total_rel_tol));
  CHECK(near(position_table.total(0, 0), filter.P()(0, 0), 0, total_rel_tol));
  for (std::size_t r = 0; r < position_table.rows.size(); ++r)
    MESSAGE(position_table.rows[r].source << ": " << position_table.variance(r, 0) << " m^2 ("
                                          << 100 * position_table.share(r, 0) << " %)");
  // After 50 steps of fixes the initial uncertainty is forgotten: its share decays like the
  // product of the 50 closed-loop transitions (≈ 1e-31 here); 1e-6 says "negligible".
  constexpr double forgotten_share = 1e-6;
  CHECK(position_table.share(0, 0) + position_table.share(1, 0) < forgotten_share);
  CHECK(position_table.variance(4, 0) == 0.0);  // "idle"

  // The model-based overloads linearise the same models to the same budget.
  kf::error_budget<2> by_model(P0);
  kf::error_budget<2> by_matrix(P0);
  for (int k = 0; k < 5; ++k) {
    by_model.predict(process, filter.x(), dt, "process noise");
    by_matrix.predict(process.A, {{"process noise", process.Qd}});
    CHECK(by_model.update("position fix", position, filter.x()) ==
          by_matrix.update("position fix", position.Hm, position.Rm));
  }
  CHECK(by_model.total() == by_matrix.total());
  CHECK(by_model.contribution("P0") == by_matrix.contribution("P0"));
}

TEST_CASE("the error budget with a given suboptimal gain sums to that filter's true covariance") {
  const linear_process<2> process = constant_velocity(true_q);
  const scalar_sensor position = position_sensor(position_sigma);
  const kf::matrix<2, 1> K{{0.3}, {0.05}};  // a fixed, suboptimal gain
  kf::error_budget<2> budget(P0);
  kf::matrix<2, 2> P = P0;  // the Joseph recursion written out
  const kf::matrix<2, 2> A = kf::matrix<2, 2>::Identity() - K * position.Hm;
  for (int k = 0; k < 30; ++k) {
    budget.predict(process.A, {{"process noise", process.Qd}});
    budget.update("position fix", position.Hm, position.Rm, K);
    P = process.A * P * process.A.transpose() + process.Qd;
    P = A * P * A.transpose() + K * position.Rm * K.transpose();
  }
  // Same operations, except the symmetrisation kf applies after each product.
  constexpr double joseph_rel_tol = 1e-13;
  CHECK(near(budget.total(), P, 0, joseph_rel_tol));
  CHECK(near(budget.sum_of_sources(), P, 0, joseph_rel_tol));
}

TEST_CASE("the error budget refuses bad input with a clear message and changes nothing") {
  kf::error_budget<2> budget(P0);
  const kf::matrix<2, 2> before = budget.total();
  const kf::matrix<1, 2> H{{1, 0}};
  CHECK_THROWS_WITH_AS(static_cast<void>(kf::error_budget<2>(kf::matrix<2, 2>{{1, 2}, {2, 1}})),
                       "kf::error_budget: initial covariance 'P0' is not finite and symmetric "
                       "positive semi-definite",
                       std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(kf::error_budget<2>(kf::matrix<2, 2>::Zero())),
                  std::invalid_argument);
  CHECK_THROWS_AS(budget.predict(kf::matrix<2, 2>::Constant(NAN), {}), std::invalid_argument);
  CHECK_THROWS_WITH_AS(
      budget.predict(kf::matrix<2, 2>::Identity(), {{"bad", kf::matrix<2, 2>{{1, 2}, {2, 1}}}}),
      "kf::error_budget::predict: process noise 'bad' is not finite and symmetric positive "
      "semi-definite",
      std::invalid_argument);
  CHECK_THROWS_WITH_AS(
      static_cast<void>(budget.update("fix", H, kf::matrix<1, 1>{{0.0}})),
      "kf::error_budget::update: sensor 'fix': R is not finite and symmetric positive definite",
      std::invalid_argument);
  CHECK_THROWS_AS(
      static_cast<void>(budget.update("fix", kf::matrix<1, 2>{{NAN, 0}}, kf::matrix<1, 1>{{1.0}})),
      std::invalid_argument);
  CHECK_THROWS_AS(static_cast<void>(budget.update("P0", H, kf::matrix<1, 1>{{1.0}})),
                  std::invalid_argument);  // "P0" is the initial source, not a sensor
  CHECK_THROWS_AS(budget.update("fix", H, kf::matrix<1, 1>{{1.0}}, kf::matrix<2, 1>{{NAN}, {0}}),
                  std::invalid_argument);
  CHECK_THROWS_AS(budget.predict(kf::matrix<2, 2>::Constant(1e200), {}), std::overflow_error);
  CHECK(budget.total() == before);
  CHECK(budget.sources().size() == 1);
  CHECK_THROWS_AS(static_cast<void>(budget.contribution("gyro")), std::out_of_range);
}
