// SPDX-License-Identifier: MIT
// Smoothing: on linear-Gaussian problems every smoother (RTS for ekf and sr_ekf, unscented RTS for
// ukf and sr_ukf) equals the closed-form batch least-squares solution, means and covariances; the
// fixed-lag smoother equals the full smoother on the data up to each step; smoothing never
// increases the covariance on a nonlinear model; bad input gets a typed status; the fixed-lag
// smoother's step never touches the heap; and the example of docs/smoothing.md.
// clang-format off: it must precede every Eigen include
#include "support/heap_accounting.hpp"
// clang-format on

#include <Eigen/Dense>
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <iostream>
#include <kf/kf.hpp>
#include <limits>
#include <stdexcept>
#include <utility>
#include <vector>

#include "support/filter_variants.hpp"

using namespace kf::testing;

namespace {

// Tolerances, with their reasons.
// (a) The smoothers against the batch solution: two exact but different computations of the same
// posterior, a forward and a backward recursion of 40 or 50 steps against one LDLT of the stacked
// information matrix. The batch side dominates the rounding: its condition number is 3.4e5 (2
// states) and 5.5e3 (6 states), so ≈ cond·ε ≲ 1e-10; the recursions are good to ~1e-14.
constexpr double batch_rel_tol = 1e-9;
// (b) The fixed-lag smoother against the full smoother on the same data: the same backward step
// on the same stored numbers, in the same order, so bitwise equal in kf's builds; the tolerance
// leaves room only for a compiler that contracts a*b + c into an FMA differently at two call sites.
constexpr double same_arithmetic_rel_tol = 1e-14;
// (c) P_filtered − P_smoothed is positive semi-definite in exact arithmetic; its smallest
// eigenvalue may come out negative by the rounding of P, a few ε‖P‖.
constexpr double psd_rel_tol = 1e-12;

// ---------------------------------------------------------------------------------------------
// A nonlinear model: a damped pendulum driven by an input, seen through the sine of its angle.
// Without gravity and damping it is the linear constant-velocity model of a free rotor, which
// the linear-Gaussian tests use: one process-model type for both keeps the compile time down.

struct driven_pendulum {
  using state = kf::vector<2>;  // [angle θ (rad), rate ω (rad/s)]
  using input = kf::vector<1>;  // applied angular acceleration (rad/s²)
  double g_over_l = 9.81;       // [1/s²]
  double damping = 0.2;         // [1/s]
  double q = 0.05;              // white angular-acceleration density [rad²/s³]

  state f(const state& x, const input& u, double dt) const {
    return {x[0] + dt * x[1], x[1] + dt * (-g_over_l * std::sin(x[0]) - damping * x[1] + u[0])};
  }
  kf::matrix<2, 2> F(const state& x, const input&, double dt) const {
    return kf::matrix<2, 2>{{1, dt}, {-dt * g_over_l * std::cos(x[0]), 1 - dt * damping}};
  }
  kf::matrix<2, 2> Q(const state&, const input&, double dt) const {
    return q * kf::matrix<2, 2>{{dt * dt * dt / 3, dt * dt / 2}, {dt * dt / 2, dt}};
  }
};

struct bob_offset {  // the horizontal offset of the bob of a 1 m pendulum [m]
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  measurement h(const state& x) const { return measurement{std::sin(x[0])}; }
  kf::matrix<1, 2> H(const state& x) const { return kf::matrix<1, 2>{{std::cos(x[0]), 0}}; }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>{{0.05 * 0.05}}; }
};

// ---------------------------------------------------------------------------------------------
// A linear-Gaussian problem and its closed-form smoother.

/// x₀ ~ N(m₀, P₀), x_{k+1} = A x_k + w_k with w_k ~ N(0, Q), z = H x_k + v with v ~ N(0, R) at
/// the listed steps (any number per step, none at some).
template <int N, int M>
struct linear_gaussian_problem {
  kf::matrix<N, N> A, Q, P0;
  kf::vector<N> m0;
  kf::matrix<M, N> H;
  kf::matrix<M, M> R;
  int last_step = 0;                             // the steps are 0..last_step
  std::vector<std::pair<int, kf::vector<M>>> z;  // (step, measurement), by step
};

template <int N>
struct batch_solution {
  std::vector<kf::vector<N>> x;
  std::vector<kf::matrix<N, N>> P;
};

/// The minimiser of ‖x₀ − m₀‖²_{P₀⁻¹} + Σ ‖x_{k+1} − A x_k‖²_{Q⁻¹} + Σ ‖z − H x_k‖²_{R⁻¹} over the
/// stacked X = [x₀; …; x_n], from the normal equations Λ X = b (Λ block tridiagonal), and the
/// posterior covariance of each x_k, the k-th diagonal block of Λ⁻¹: the smoothing distribution
/// in closed form, computed without any recursion.
template <int N, int M>
batch_solution<N> batch_least_squares(const linear_gaussian_problem<N, M>& p) {
  // The blocks in fixed size; only the stacked system is dynamic, and it is solved by Eigen's
  // LDLT with vector right-hand sides (unblocked code, a fraction of the compile time of LLT's
  // blocked kernels on a dynamic matrix).
  const int n = p.last_step + 1;
  const kf::matrix<N, N> P0_inv =
      Eigen::LLT<kf::matrix<N, N>>(p.P0).solve(kf::matrix<N, N>::Identity());
  const kf::matrix<N, N> Q_inv =
      Eigen::LLT<kf::matrix<N, N>>(p.Q).solve(kf::matrix<N, N>::Identity());
  const kf::matrix<M, M> R_inv =
      Eigen::LLT<kf::matrix<M, M>>(p.R).solve(kf::matrix<M, M>::Identity());
  const kf::matrix<N, N> At_Qinv = p.A.transpose() * Q_inv;
  const kf::matrix<N, N> At_Qinv_A = At_Qinv * p.A;
  const kf::matrix<N, M> Ht_Rinv = p.H.transpose() * R_inv;
  const kf::matrix<N, N> Ht_Rinv_H = Ht_Rinv * p.H;
  Eigen::MatrixXd Lambda = Eigen::MatrixXd::Zero(n * N, n * N);
  Eigen::VectorXd b = Eigen::VectorXd::Zero(n * N);
  Lambda.block<N, N>(0, 0) += P0_inv;
  b.segment<N>(0) += P0_inv * p.m0;
  for (int k = 0; k + 1 < n; ++k) {
    Lambda.block<N, N>(k * N, k * N) += At_Qinv_A;
    Lambda.block<N, N>(k * N, (k + 1) * N) -= At_Qinv;
    Lambda.block<N, N>((k + 1) * N, k * N) -= At_Qinv.transpose();
    Lambda.block<N, N>((k + 1) * N, (k + 1) * N) += Q_inv;
  }
  for (const auto& [k, z] : p.z) {
    Lambda.block<N, N>(k * N, k * N) += Ht_Rinv_H;
    b.segment<N>(k * N) += Ht_Rinv * z;
  }
  const Eigen::LDLT<Eigen::MatrixXd> ldlt(Lambda);
  REQUIRE(ldlt.info() == Eigen::Success);
  REQUIRE(ldlt.isPositive());
  const Eigen::VectorXd X = ldlt.solve(b);
  batch_solution<N> s;
  for (int k = 0; k < n; ++k) {
    s.x.push_back(X.segment<N>(k * N));
    // The k-th diagonal block of Λ⁻¹, column by column.
    kf::matrix<N, N> P;
    for (int j = 0; j < N; ++j) {
      const Eigen::VectorXd column = ldlt.solve(Eigen::VectorXd::Unit(n * N, k * N + j));
      P.col(j) = column.segment<N>(k * N);
    }
    s.P.push_back(P);
  }
  return s;
}

/// Simulates the problem's measurements from a true trajectory drawn from its own model.
template <int N, int M>
void simulate(linear_gaussian_problem<N, M>& p, const std::vector<int>& measurements_per_step,
              std::uint64_t seed) {
  kf::random_generator rng(seed);
  const Eigen::LLT<kf::matrix<N, N>> sqrt_P0(p.P0), sqrt_Q(p.Q);
  const Eigen::LLT<kf::matrix<M, M>> sqrt_R(p.R);
  kf::vector<N> truth = p.m0 + sqrt_P0.matrixL() * random_matrix<N, 1>(rng);
  p.z.clear();
  for (int k = 0; k <= p.last_step; ++k) {
    if (k > 0) truth = p.A * truth + sqrt_Q.matrixL() * random_matrix<N, 1>(rng);
    for (int i = 0; i < measurements_per_step[k]; ++i)
      p.z.emplace_back(k, p.H * truth + sqrt_R.matrixL() * random_matrix<M, 1>(rng));
  }
}

/// One measurement per step, except none at every fifth step and two at step 17.
std::vector<int> irregular_measurements(int last_step) {
  std::vector<int> count(last_step + 1, 1);
  for (int k = 5; k <= last_step; k += 5) count[k] = 0;
  if (last_step >= 17) count[17] = 2;
  return count;
}

/// Records a filter over the problem's data: its updates at step 0, then predict(dt) (with a zero
/// input if the model takes one) and the updates at each step.
template <class Filter, class Measurement, int N, int M>
kf::recorder<Filter> record(Filter filter, const Measurement& sensor,
                            const linear_gaussian_problem<N, M>& p, double dt) {
  kf::recorder<Filter> recorded{std::move(filter)};
  std::size_t next = 0;
  for (int k = 0; k <= p.last_step; ++k) {
    if constexpr (kf::declares_input<typename Filter::process_type>) {
      if (k > 0) REQUIRE(recorded.predict(Filter::input::Zero(), dt));
    } else {
      if (k > 0) REQUIRE(recorded.predict(dt));
    }
    for (; next < p.z.size() && p.z[next].first == k; ++next)
      REQUIRE(recorded.update(sensor, p.z[next].second));
  }
  return recorded;
}

template <class Filter, int N, int M>
void check_equals_batch(const kf::recorder<Filter>& recorded,
                        const linear_gaussian_problem<N, M>& p) {
  const auto smoothed = kf::smooth(recorded);
  REQUIRE(smoothed);
  REQUIRE(smoothed.estimates.size() == static_cast<std::size_t>(p.last_step + 1));
  REQUIRE(recorded.pass().size() == smoothed.estimates.size());
  const batch_solution<N> batch = batch_least_squares(p);
  // The worst step is checked (and reported), rather than every step: one assertion site each
  // keeps the compile time of this templated helper down.
  double worst_x = 0, worst_P = 0;
  bool lower_triangular = true;
  for (int k = 0; k <= p.last_step; ++k) {
    const auto& e = smoothed.estimates[k];
    worst_x = std::max(worst_x, relative_distance(e.x(), batch.x[k]));
    worst_P = std::max(worst_P, relative_distance(e.P(), batch.P[k]));
    if constexpr (kf::square_root_filter<Filter>) {
      // The smoothed factor is lower-triangular with a positive diagonal, as the filter's is.
      const kf::matrix<N, N>& S = e.sqrt_P();
      lower_triangular =
          lower_triangular &&
          S.template triangularView<Eigen::StrictlyUpper>().toDenseMatrix().isZero(0) &&
          (S.diagonal().array() > 0).all();
    }
  }
  CHECK(worst_x <= batch_rel_tol);
  CHECK(worst_P <= batch_rel_tol);
  CHECK(lower_triangular);
  // The last step is not smoothed: it is the filtered estimate itself.
  const auto& last = recorded.pass().filtered(p.last_step);
  CHECK(bitwise_equal(smoothed.estimates.back().x(), last.x()));
  CHECK(bitwise_equal(smoothed.estimates.back().stored(), last.stored()));
  MESSAGE("N = " << N << ", " << p.last_step + 1
                 << " steps: worst relative distance to batch least squares, x " << worst_x
                 << ", P " << worst_P);
}

/// The free rotor (the pendulum without gravity and damping, no input) and the README's position
/// fix: 40 steps of 0.1 s.
struct free_rotor {
  driven_pendulum model{.g_over_l = 0.0, .damping = 0.0, .q = 0.1};
  linear_gaussian_problem<2, 1> problem;
  static constexpr double dt = 0.1;

  free_rotor() {
    auto& p = problem;
    p.A = kf::matrix<2, 2>{{1, dt}, {0, 1}};
    p.Q = model.Q(kf::vector<2>::Zero(), kf::vector<1>::Zero(), dt);
    p.m0 = kf::vector<2>{0.0, 1.0};
    p.P0 = kf::matrix<2, 2>{{1.0, 0.2}, {0.2, 0.5}};
    p.H = kf::matrix<1, 2>{{1, 0}};
    p.R = position_fix{}.R(kf::vector<2>::Zero());
    p.last_step = 39;
    simulate(p, irregular_measurements(p.last_step), 21);
  }
};

/// Three-axis constant velocity, state [p; v], driven by white acceleration with a correlated
/// spectral density Qc, position fixes with correlated errors: 50 steps of 0.5 s.
struct constant_velocity_3d {
  linear_process<6> process;
  linear_measurement<6, 3> sensor;
  linear_gaussian_problem<6, 3> problem;
  static constexpr double dt = 0.5;

  constant_velocity_3d() {
    const kf::matrix<3, 3> I3 = kf::matrix<3, 3>::Identity();
    const kf::matrix<3, 3> Qc{{0.2, 0.05, 0.02}, {0.05, 0.1, -0.03}, {0.02, -0.03, 0.3}};
    auto& p = problem;
    p.A.setIdentity();
    p.A.topRightCorner<3, 3>() = dt * I3;
    p.Q << dt * dt * dt / 3 * Qc, dt * dt / 2 * Qc, dt * dt / 2 * Qc, dt * Qc;
    p.m0 << 10, -5, 2, 1, 0.5, -0.2;
    p.P0 = kf::vector<6>{4, 4, 9, 1, 1, 0.25}.asDiagonal();
    p.P0(0, 3) = p.P0(3, 0) = 0.5;
    p.P0(1, 2) = p.P0(2, 1) = -1.0;
    p.H.setZero();
    p.H.leftCols<3>() = I3;
    p.R = kf::matrix<3, 3>{{0.5, 0.1, 0}, {0.1, 0.4, 0.05}, {0, 0.05, 0.6}};
    p.last_step = 49;
    simulate(p, irregular_measurements(p.last_step), 31);
    process.A = p.A;
    process.Qd = p.Q;
    sensor.Hm = p.H;
    sensor.Rm = p.R;
  }
};

/// constant_velocity_3d's process as a product of two vector pieces, position and velocity
/// (kf::manifold): linear, so the smoothers must still give the batch solution, through the
/// manifold code paths (a declared tangent, F by automatic differentiation of f(x ⊞ δ) ⊟ f(x),
/// the sigma points' iterated mean).
struct cv_on_a_product : kf::manifold<kf::euclidean<3>, kf::euclidean<3>> {
  kf::matrix<6, 6> A, Qd;
  template <class T>
  kf::vector<6, T> f(const kf::vector<6, T>& x, double) const {
    return A.cast<T>() * x;
  }
  kf::matrix<6, 6> Q(const state&, double) const { return Qd; }
};

// ---------------------------------------------------------------------------------------------
// The pendulum, simulated.

/// A simulated pendulum run: the truth, the inputs and the measurements (none at every seventh
/// step), from a filter start that is off the truth.
struct pendulum_run {
  static constexpr double dt = 0.05;
  static constexpr int last_step = 60;
  driven_pendulum model;
  kf::vector<2> x0{0.7, 0.4};
  kf::matrix<2, 2> P0 = kf::vector<2>{0.2, 0.3}.asDiagonal();
  std::vector<kf::vector<2>> truth;
  std::vector<kf::vector<1>> u;  // u[k]: the input of the prediction into step k (k ≥ 1)
  std::vector<kf::vector<1>> z;  // z[k]: the measurement at step k
  std::vector<bool> measured;

  pendulum_run() {
    kf::random_generator rng(41);
    const Eigen::LLT<kf::matrix<2, 2>> sqrt_Q(model.Q(x0, kf::vector<1>::Zero(), dt));
    kf::vector<2> x{1.0, 0.0};
    for (int k = 0; k <= last_step; ++k) {
      const kf::vector<1> uk{0.5 * std::sin(0.1 * k)};
      if (k > 0) x = model.f(x, uk, dt) + sqrt_Q.matrixL() * random_matrix<2, 1>(rng);
      truth.push_back(x);
      u.push_back(uk);
      z.push_back(bob_offset{}.h(x) + kf::vector<1>{0.05 * rng.normal()});
      measured.push_back(k % 7 != 3);
    }
  }

  /// Runs one step k ≥ 1 on anything with the filters' predict(u, dt) and update(model, z).
  template <class Stepper>
  void step(Stepper& s, int k) const {
    REQUIRE(s.predict(u[k], dt));
    if (measured[k]) REQUIRE(s.update(bob_offset{}, z[k]));
  }
};

/// The smallest eigenvalue of a symmetric 2 × 2 matrix, in closed form.
double min_eigenvalue(const kf::matrix<2, 2>& A) {
  const double mean = (A(0, 0) + A(1, 1)) / 2;
  const double half_gap = (A(0, 0) - A(1, 1)) / 2;
  return mean - std::hypot(half_gap, A(0, 1));
}

template <class Filter>
void check_same(const kf::gaussian_estimate<Filter>& a, const kf::gaussian_estimate<Filter>& b) {
  CHECK(near(a.x(), b.x(), 0, same_arithmetic_rel_tol));
  CHECK(near(a.stored(), b.stored(), 0, same_arithmetic_rel_tol));
}

}  // namespace

// Which smoother each filter gets.
static_assert(kf::smoother_for<kf::ekf<driven_pendulum>> == kf::smoother_kind::rts);
static_assert(kf::smoother_for<kf::sr_ekf<driven_pendulum>> == kf::smoother_kind::rts);
static_assert(kf::smoother_for<kf::ukf<driven_pendulum>> == kf::smoother_kind::unscented_rts);
static_assert(kf::smoother_for<kf::sr_ukf<driven_pendulum>> == kf::smoother_kind::unscented_rts);
static_assert(kf::square_root_filter<kf::sr_ekf<driven_pendulum>> &&
              !kf::square_root_filter<kf::ekf<driven_pendulum>>);

// ---------------------------------------------------------------------------------------------
// (a) Linear-Gaussian problems: every smoother is the batch least-squares solution.

TEST_CASE_TEMPLATE(
    "on linear-Gaussian problems every smoother equals the batch least-squares solution, "
    "means and covariances",
    Variant, KF_ALL_VARIANTS) {
  SUBCASE("2-state constant velocity with an input, the README's position fix, 40 steps") {
    const free_rotor rotor;
    using filter_type = typename Variant::template filter<driven_pendulum>;
    check_equals_batch(record(filter_type{rotor.model, rotor.problem.m0, rotor.problem.P0},
                              position_fix{}, rotor.problem, rotor.dt),
                       rotor.problem);
  }
  SUBCASE("6-state three-axis constant velocity, correlated noise, 50 steps") {
    const constant_velocity_3d cv;
    using filter_type = typename Variant::template filter<linear_process<6>>;
    check_equals_batch(
        record(filter_type{cv.process, cv.problem.m0, cv.problem.P0}, cv.sensor, cv.problem, cv.dt),
        cv.problem);
  }
  SUBCASE("the same 6 states as a product of two vector pieces (a manifold model)") {
    const constant_velocity_3d cv;
    cv_on_a_product model;
    model.A = cv.process.A;
    model.Qd = cv.process.Qd;
    using filter_type = typename Variant::template filter<cv_on_a_product>;
    check_equals_batch(
        record(filter_type{model, cv.problem.m0, cv.problem.P0}, cv.sensor, cv.problem, cv.dt),
        cv.problem);
  }
  if constexpr (kf::unscented_filter<typename Variant::template filter<linear_process<6>>>) {
    SUBCASE("6-state, a scheme with a negative centre weight (a downdate in sr_ukf)") {
      // merwe_scaled with α = 0.5, N = 6: λ = −4.5, Wc₀ = −3 + 1 − 0.25 + 2 = −0.25.
      const constant_velocity_3d cv;
      using filter_type = typename Variant::template filter<linear_process<6>>;
      const kf::merwe_scaled scheme{.alpha = 0.5, .beta = 2.0, .kappa = 0.0};
      REQUIRE(scheme.weights<6>().Wc[0] < 0);
      check_equals_batch(record(filter_type{cv.process, cv.problem.m0, cv.problem.P0, scheme},
                                cv.sensor, cv.problem, cv.dt),
                         cv.problem);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// (b) The fixed-lag smoother is the full smoother on the data so far.

TEST_CASE_TEMPLATE(
    "the fixed-lag smoother's estimate of step k - L is the full smoother's on the data up to "
    "step k, on a nonlinear model",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<driven_pendulum>;
  const pendulum_run run;
  constexpr std::size_t L = 4;
  kf::fixed_lag_smoother<filter_type, L> online{filter_type{run.model, run.x0, run.P0}};
  kf::recorder<filter_type> recorded{filter_type{run.model, run.x0, run.P0}};
  CHECK(online.lagged().step == 0);
  for (int k = 1; k <= run.last_step; ++k) {
    CAPTURE(k);
    run.step(online, k);
    run.step(recorded, k);
    const auto full = kf::smooth(recorded);  // the full smoother on steps 0..k
    REQUIRE(full);
    const std::size_t oldest = k > static_cast<int>(L) ? k - L : 0;
    REQUIRE(online.newest() == static_cast<std::size_t>(k));
    REQUIRE(online.oldest() == oldest);
    const auto lagged = online.lagged();
    REQUIRE(lagged);
    CHECK(lagged.step == oldest);
    check_same(lagged.estimate, full.estimates[oldest]);
    // Every step of the window, in one backward pass, newest first.
    std::size_t expected = online.newest(), visited = 0;
    const auto window = online.smooth_window([&](std::size_t j, const auto& e) {
      CHECK(j == expected);
      --expected;
      ++visited;
      check_same(e, full.estimates[j]);
    });
    CHECK(window);
    CHECK(visited == online.newest() - online.oldest() + 1);
    const auto middle = online.smoothed((online.oldest() + online.newest()) / 2);
    REQUIRE(middle);
    check_same(middle.estimate, full.estimates[middle.step]);
  }
}

TEST_CASE_TEMPLATE(
    "a fixed-lag smoother whose lag covers the whole run is the full smoother at every step",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<driven_pendulum>;
  const pendulum_run run;
  kf::fixed_lag_smoother<filter_type, pendulum_run::last_step + 5> online{
      filter_type{run.model, run.x0, run.P0}};
  kf::recorder<filter_type> recorded{filter_type{run.model, run.x0, run.P0}};
  for (int k = 1; k <= run.last_step; ++k) {
    run.step(online, k);
    run.step(recorded, k);
  }
  const auto full = kf::smooth(recorded);
  REQUIRE(full);
  REQUIRE(online.oldest() == 0);
  std::size_t visited = 0;
  const auto first = online.smooth_window([&](std::size_t j, const auto& e) {
    CAPTURE(j);
    check_same(e, full.estimates[j]);
    ++visited;
  });
  REQUIRE(first);
  CHECK(visited == full.estimates.size());
  CHECK(first.step == 0);
  check_same(first.estimate, full.estimates[0]);
}

// ---------------------------------------------------------------------------------------------
// (c) On a nonlinear model, smoothing never increases the covariance and does reduce the error.

TEST_CASE_TEMPLATE(
    "on a nonlinear pendulum the smoothed covariance is at most the filtered one and the "
    "smoothed track is closer to the truth",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<driven_pendulum>;
  const pendulum_run run;
  kf::recorder<filter_type> recorded{filter_type{run.model, run.x0, run.P0}};
  for (int k = 1; k <= run.last_step; ++k) run.step(recorded, k);
  const auto smoothed = kf::smooth(recorded);
  REQUIRE(smoothed);
  double filtered_sq = 0, smoothed_sq = 0;
  double worst_excess = -1;  // max over steps of −λ_min(P_filtered − P_smoothed) / ‖P_filtered‖
  int not_reduced = 0;       // steps before the last whose trace the smoother did not reduce
  for (int k = 0; k <= run.last_step; ++k) {
    const kf::matrix<2, 2> P_filtered = recorded.pass().filtered(k).P();
    const kf::matrix<2, 2> P_smoothed = smoothed.estimates[k].P();
    worst_excess =
        std::max(worst_excess, -min_eigenvalue(P_filtered - P_smoothed) / P_filtered.norm());
    // Strictly less before the last step: every later measurement adds information.
    if (k < run.last_step && !(P_smoothed.trace() < P_filtered.trace())) ++not_reduced;
    filtered_sq += std::pow(recorded.pass().filtered(k).x()[0] - run.truth[k][0], 2);
    smoothed_sq += std::pow(smoothed.estimates[k].x()[0] - run.truth[k][0], 2);
  }
  CHECK(worst_excess <= psd_rel_tol);
  CHECK(not_reduced == 0);
  const double filtered_rms = std::sqrt(filtered_sq / (run.last_step + 1));
  const double smoothed_rms = std::sqrt(smoothed_sq / (run.last_step + 1));
  MESSAGE("angle error RMS: filtered " << filtered_rms << " rad, smoothed " << smoothed_rms
                                       << " rad");
  // The start is 0.3 rad off the truth; the smoother carries the later measurements back to it.
  CHECK(smoothed_rms < 0.75 * filtered_rms);
}

// ---------------------------------------------------------------------------------------------
// (d) Bad input: a typed status, never a NaN passed off as an estimate.

TEST_CASE_TEMPLATE("a forward pass refuses a prediction with a bad dt or a non-finite input",
                   Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<driven_pendulum>;
  const pendulum_run run;
  filter_type filter{run.model, run.x0, run.P0};
  kf::forward_pass<filter_type> pass{filter};
  REQUIRE(filter.predict(run.u[1], run.dt));
  const double nan = std::numeric_limits<double>::quiet_NaN();
  const double inf = std::numeric_limits<double>::infinity();
  for (const double dt : {0.0, -0.05, nan, inf})
    CHECK(pass.push(filter, run.u[1], dt) == kf::status::invalid_time_step);
  CHECK(pass.push(filter, kf::vector<1>{nan}, run.dt) == kf::status::non_finite_input);
  CHECK(pass.push(filter, kf::vector<1>{inf}, run.dt) == kf::status::non_finite_input);
  CHECK(pass.size() == 1);
  CHECK(pass.push(filter, run.u[1], run.dt) == kf::status::accepted);
  REQUIRE(pass.size() == 2);
  CHECK(bitwise_equal(pass.filtered(1).x(), filter.x()));
  CHECK(pass.prediction_from(0).dt == run.dt);
  // The same pass, pushed by hand, smooths exactly as a recorder's does.
  kf::recorder<filter_type> recorded{filter_type{run.model, run.x0, run.P0}};
  REQUIRE(recorded.predict(run.u[1], run.dt));
  const auto by_hand = kf::smooth(filter, pass);
  const auto by_recorder = kf::smooth(recorded);
  REQUIRE(by_hand);
  REQUIRE(by_recorder);
  CHECK(bitwise_equal(by_hand.estimates[0].x(), by_recorder.estimates[0].x()));
  CHECK(bitwise_equal(by_hand.estimates[0].stored(), by_recorder.estimates[0].stored()));
}

TEST_CASE_TEMPLATE(
    "smoothing with a model that fails gives a typed status and no estimates: NaN noise, "
    "indefinite noise, a singular prediction",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<linear_process<6>>;
  const constant_velocity_3d cv;
  const auto recorded =
      record(filter_type{cv.process, cv.problem.m0, cv.problem.P0}, cv.sensor, cv.problem, cv.dt);
  const std::size_t first_backward_step = recorded.pass().size() - 2;
  linear_process<6> bad = cv.process;
  kf::status expected = kf::status::accepted;
  SUBCASE("Q holds a NaN") {
    bad.Qd(2, 2) = std::numeric_limits<double>::quiet_NaN();
    expected = kf::status::non_finite_model;
  }
  SUBCASE("Q is not positive semi-definite") {
    bad.Qd = -bad.Qd;
    expected = kf::status::not_positive_definite;
  }
  SUBCASE("the prediction zeroes a component with no process noise: P- is singular") {
    // The smoother gain C = Pxx- (P-)^-1 does not exist; it must say so, not divide by zero.
    bad.A.row(5).setZero();
    bad.Qd.row(5).setZero();
    bad.Qd.col(5).setZero();
    expected = kf::status::not_positive_definite;
  }
  const filter_type with_bad_model{bad, cv.problem.m0, cv.problem.P0};
  const auto smoothed = kf::smooth(with_bad_model, recorded.pass());
  CHECK(smoothed.status == expected);
  CHECK(smoothed.failed_step == first_backward_step);
  CHECK(smoothed.estimates.empty());
}

TEST_CASE_TEMPLATE(
    "the fixed-lag smoother reports a singular prediction, records only accepted steps and "
    "refuses a step outside its window",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<linear_process<6>>;
  const constant_velocity_3d cv;
  linear_process<6> singular = cv.process;
  singular.A.row(5).setZero();
  singular.Qd.row(5).setZero();
  singular.Qd.col(5).setZero();
  kf::fixed_lag_smoother<filter_type, 4> online{
      filter_type{singular, cv.problem.m0, cv.problem.P0}};
  filter_type probe = online.filter();  // a copy: does this variant accept the prediction?
  const bool accepts_singular_prediction = static_cast<bool>(probe.predict(cv.dt));
  const auto predicted = online.predict(cv.dt);
  REQUIRE(static_cast<bool>(predicted) == accepts_singular_prediction);
  if (accepts_singular_prediction) {
    // ekf and sr_ekf carry a singular P- (their predict only needs F P F' + Q); the smoother
    // cannot form its gain from it.
    REQUIRE(online.predict(cv.dt));
    REQUIRE(online.newest() == 2);
    const auto lagged = online.lagged();
    CHECK(lagged.status == kf::status::not_positive_definite);
    CHECK(lagged.failed_step == 1);
    CHECK_FALSE(lagged.estimate.x().allFinite());
  } else {
    // ukf and sr_ukf refuse the prediction itself (factorization_failed, or downdate_failed from
    // sr_ukf's centre-point update of a singular factor): the smoother records nothing, and its
    // window is still step 0 alone.
    CHECK(online.newest() == 0);
    const auto lagged = online.lagged();
    REQUIRE(lagged);
    CHECK(bitwise_equal(lagged.estimate.x(), cv.problem.m0));
  }
  CHECK_THROWS_AS((void)online.smoothed(online.newest() + 1), std::out_of_range);
  kf::fixed_lag_smoother<filter_type, 4> healthy{
      filter_type{cv.process, cv.problem.m0, cv.problem.P0}};
  for (int k = 0; k < 6; ++k) REQUIRE(healthy.predict(cv.dt));
  CHECK(healthy.oldest() == 2);
  CHECK_THROWS_AS((void)healthy.smoothed(1), std::out_of_range);
  CHECK(healthy.smoothed(2));
}

// ---------------------------------------------------------------------------------------------
// The fixed-lag smoother online: no heap.

TEST_CASE_TEMPLATE(
    "predict, update and the smoothed estimates of a fixed-lag smoother never touch the heap",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<linear_process<6>>;
  const constant_velocity_3d cv;
  kf::fixed_lag_smoother<filter_type, 4> online{
      filter_type{cv.process, cv.problem.m0, cv.problem.P0}};
  long allocations = 0;
  int accepted = 0;
  {
    const heap_guard guard;
    bool ok = true;
    for (std::size_t i = 0; ok && i < cv.problem.z.size(); ++i) {
      const auto& [k, z] = cv.problem.z[i];
      while (ok && static_cast<int>(online.newest()) < k)
        ok = static_cast<bool>(online.predict(cv.dt));
      ok = ok && static_cast<bool>(online.update(cv.sensor, z));
      double trace = 0;
      const auto window = online.smooth_window(
          [&](std::size_t, const auto& estimate) { trace += estimate.P().trace(); });
      const auto middle = online.smoothed((online.oldest() + online.newest()) / 2);
      if (ok && online.lagged() && window && middle && trace > 0) ++accepted;
    }
    allocations = guard.allocations();
  }
  CHECK(allocations == 0);
  CHECK(accepted == static_cast<int>(cv.problem.z.size()));
}

TEST_CASE("the heap guard sees an allocation when there is one") {
  long allocations = 0;
  {
    const heap_guard guard;
    Eigen::MatrixXd m(20, 20);
    m.setZero();
    allocations = guard.allocations();
  }
  CHECK(allocations > 0);
}

// ---------------------------------------------------------------------------------------------
// The example of docs/smoothing.md, verbatim (its models are the README's).

TEST_CASE("the example of docs/smoothing.md runs and smooths") {
  // --- docs/smoothing.md: begin
  // Offline: record the forward pass while filtering, smooth it afterwards.
  kf::recorder recorded{
      kf::ekf{constant_velocity{}, kf::vector<2>{0.0, 1.0}, kf::matrix<2, 2>::Identity()}};
  // Online: the estimate of 5 steps ago from everything up to now.
  kf::fixed_lag_smoother<kf::ekf<constant_velocity>, 5> online{recorded.filter()};
  for (int k = 1; k <= 10; ++k) {
    const kf::vector<1> z{0.1 * k};
    if (!recorded.predict(0.1) || !recorded.update(position_fix{}, z)) std::cerr << "rejected\n";
    if (!online.predict(0.1) || !online.update(position_fix{}, z)) std::cerr << "rejected\n";
    if (const auto lagged = online.lagged(); lagged && k >= 5)  // x, P of step k - 5 given 0..k
      std::cout << "step " << lagged.step << ": " << lagged.estimate.x().transpose() << '\n';
  }
  const auto smoothed = kf::smooth(recorded);  // RTS, since the filter is a kf::ekf
  if (!smoothed)
    std::cerr << "smoothing failed at step " << smoothed.failed_step << ": "
              << kf::to_string(smoothed.status) << '\n';
  for (const auto& estimate : smoothed.estimates)  // steps 0..10
    std::cout << estimate.x().transpose()
              << "  sigma = " << estimate.P().diagonal().cwiseSqrt().transpose() << '\n';
  // --- docs/smoothing.md: end
  REQUIRE(smoothed);
  REQUIRE(smoothed.estimates.size() == 11);
  const auto lagged = online.lagged();
  REQUIRE(lagged);
  CHECK(lagged.step == 5);
  // After the last step, the fixed-lag estimate of step 5 is the full smoother's (same data).
  check_same(lagged.estimate, smoothed.estimates[5]);
  // Smoothing tightens the start: step 0 now knows ten later fixes.
  CHECK(smoothed.estimates[0].P()(1, 1) < 0.5 * recorded.pass().filtered(0).P()(1, 1));
}
