// SPDX-License-Identifier: MIT
// On linear-Gaussian systems every variant is the exact Kalman filter: random stable systems of
// sizes 1 and 2 (6 and 13 in their own files), the README's template models (automatic
// differentiation), and models with an input.
#include <algorithm>
#include <cmath>
#include <kf/detail/products.hpp>
#include <kf/kf.hpp>
#include <limits>
#include <numbers>
#include <vector>

#include "support/filter_variants.hpp"

using namespace kf::testing;

TEST_CASE_TEMPLATE(
    "on random stable linear-Gaussian systems every variant equals the exact Kalman "
    "filter over 100 steps",
    Variant, KF_ALL_VARIANTS) {
  SUBCASE("N = 1, M = 1") { check_equals_exact_kalman_filter<1, 1, Variant>(11); }
  SUBCASE("N = 2, M = 1") { check_equals_exact_kalman_filter<2, 1, Variant>(12); }
  // N = 6 and N = 13 are filters_exact_n6.cpp and filters_exact_n13.cpp: one size of
  // every filter per translation unit, since g++'s time grows faster than linearly with the
  // Eigen types a unit instantiates (docs/building.md).
}

TEST_CASE_TEMPLATE(
    "a model written with template f and h runs unchanged in every variant and "
    "gives the exact Kalman filter",
    Variant, KF_ALL_VARIANTS) {
  typename Variant::template filter<constant_velocity> filter{
      constant_velocity{}, kf::vector<2>{0.0, 1.0}, kf::matrix<2, 2>::Identity()};
  linear_process<2> cv;
  cv.A = kf::matrix<2, 2>{{1, 0.1}, {0, 1}};
  cv.Qd = constant_velocity{}.Q(kf::vector<2>::Zero(), 0.1);
  linear_measurement<2, 1> fix;
  fix.Hm = kf::matrix<1, 2>{{1, 0}};
  fix.Rm = kf::matrix<1, 1>{{0.25}};
  kf::testing::exact_kalman_filter<2, 1> exact{kf::vector<2>{0.0, 1.0},
                                               kf::matrix<2, 2>::Identity()};
  for (int k = 1; k <= 10; ++k) {
    REQUIRE(filter.predict(0.1));
    exact.predict(cv);
    const kf::vector<1> z{0.1 * k + 0.05 * std::sin(k)};
    REQUIRE(filter.update(position_fix{}, z));
    exact.update(fix, z);
  }
  CHECK(near(filter.x(), exact.x, 0, exact_kf_rel_tol));
  CHECK(near(filter.P(), exact.P, 0, exact_kf_rel_tol));
}

// ---------------------------------------------------------------------------------------------
// Models with an input: predict(u, dt).

namespace {

// x_{k+1} = A x_k + B u_k + w: linear, so every variant must give the exact Kalman filter.
struct driven_oscillator {
  using state = kf::vector<2>;
  using input = kf::vector<1>;  // a commanded acceleration
  kf::matrix<2, 2> A{{1.0, 0.1}, {-0.1, 0.98}};
  kf::vector<2> B{0.005, 0.1};
  template <class T>
  kf::vector<2, T> f(const kf::vector<2, T>& x, const input& u, double) const {
    return A.cast<T>() * x + (B * u[0]).cast<T>();
  }
  kf::matrix<2, 2> Q(const state&, const input&, double) const {
    return kf::matrix<2, 2>{{1e-4, 0}, {0, 1e-3}};
  }
};

// The input model of docs/writing-a-model.md, verbatim.
struct planar_dead_reckoning {
  using state = kf::vector<3>;  // [x, y, heading]
  struct input {
    double speed, yaw_rate;
  };  // any type; kf only passes it through
  double q_speed = 0.01, q_yaw = 1e-4;

  template <class T>
  kf::vector<3, T> f(const kf::vector<3, T>& x, const input& u, double dt) const {
    using std::cos;
    using std::sin;
    return {x[0] + dt * u.speed * cos(x[2]), x[1] + dt * u.speed * sin(x[2]),
            x[2] + dt * u.yaw_rate};
  }
  kf::matrix<3, 3> Q(const state& x, const input&, double dt) const {
    const double c = std::cos(x[2]), s = std::sin(x[2]);
    const kf::matrix<3, 2> G{{dt * c, 0}, {dt * s, 0}, {0, dt}};
    return G * kf::vector<2>{q_speed / dt, q_yaw / dt}.asDiagonal() * G.transpose();
  }
};

struct position_xy {
  using state = kf::vector<3>;
  using measurement = kf::vector<2>;
  template <class T>
  kf::vector<2, T> h(const kf::vector<3, T>& x) const {
    return {x[0], x[1]};
  }
  kf::matrix<2, 2> R(const state&) const { return 0.5 * kf::matrix<2, 2>::Identity(); }
};

}  // namespace

TEST_CASE_TEMPLATE(
    "a model with an input predicts with predict(u, dt) and, when linear, equals "
    "the exact Kalman filter",
    Variant, KF_ALL_VARIANTS) {
  const driven_oscillator model;
  typename Variant::template filter<driven_oscillator> filter{model, kf::vector<2>{1.0, 0.0},
                                                              kf::matrix<2, 2>::Identity()};
  kf::testing::exact_kalman_filter<2, 1> exact{kf::vector<2>{1.0, 0.0},
                                               kf::matrix<2, 2>::Identity()};
  linear_process<2> homogeneous{model.A,
                                model.Q(kf::vector<2>::Zero(), kf::vector<1>::Zero(), 0.1)};
  linear_measurement<2, 1> sensor{kf::matrix<1, 2>{{1.0, 0.0}}, kf::matrix<1, 1>{{0.04}}};
  for (int k = 0; k < 30; ++k) {
    const kf::vector<1> u{std::cos(0.3 * k)};
    REQUIRE(filter.predict(u, 0.1));
    exact.predict(homogeneous);
    exact.x += model.B * u[0];
    const kf::vector<1> z{std::sin(0.2 * k)};
    REQUIRE(filter.update(sensor, z));
    exact.update(sensor, z);
  }
  CHECK(near(filter.x(), exact.x, 0, exact_kf_rel_tol));
  CHECK(near(filter.P(), exact.P, 0, exact_kf_rel_tol));

  const kf::vector<2> x_before = filter.x();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  CHECK(filter.predict(kf::vector<1>{nan}, 0.1).status == kf::status::non_finite_input);
  CHECK(bitwise_equal(filter.x(), x_before));
}

TEST_CASE_TEMPLATE(
    "the documentation's dead-reckoning model runs in every variant and the "
    "variants agree",
    Variant, KF_ALL_VARIANTS) {
  const kf::vector<3> x0{0, 0, 0.3};
  const kf::matrix<3, 3> P0 = kf::vector<3>{1.0, 1.0, 0.01}.asDiagonal();
  typename Variant::template filter<planar_dead_reckoning> filter{planar_dead_reckoning{}, x0, P0};
  kf::ekf reference{planar_dead_reckoning{}, x0, P0};
  for (int k = 0; k < 200; ++k) {
    const planar_dead_reckoning::input u{2.0, 0.1};
    REQUIRE(filter.predict(u, 0.05));
    REQUIRE(reference.predict(u, 0.05));
    if (k % 10 == 9) {
      const double t = 0.05 * (k + 1);
      const kf::vector<2> z{20 * std::sin(0.1 * t + 0.3) - 20 * std::sin(0.3),
                            -20 * std::cos(0.1 * t + 0.3) + 20 * std::cos(0.3)};
      REQUIRE(filter.update(position_xy{}, z));
      REQUIRE(reference.update(position_xy{}, z));
    }
  }
  // The EKF and the unscented filters linearise differently; on this mildly nonlinear
  // trajectory they agree to a small fraction of the 1σ uncertainty.
  const kf::vector<3> sigma = reference.P().diagonal().cwiseSqrt();
  CHECK(((filter.x() - reference.x()).cwiseQuotient(sigma).cwiseAbs().array() < 0.05).all());
  CHECK(near(filter.P(), reference.P(), 0, 0.05));
}

// ---------------------------------------------------------------------------------------------
// A model's joint linearize(x, dt) replaces f, F and Q in the EKFs.

namespace {

// Its linearize doubles Q against its own Q(): a filter that called Q() would give the exact
// filter with Qd, one that calls linearize the exact filter with 2 Qd, so the test tells which.
struct jointly_linearized : linear_process<2> {
  kf::transition<2> linearize(const state& x, double) const { return {A * x, A, 2.0 * Qd}; }
};

template <class Filter>
void check_uses_joint_linearization() {
  jointly_linearized model;
  model.A = kf::matrix<2, 2>{{1.0, 0.1}, {0.0, 1.0}};
  model.Qd = kf::matrix<2, 2>{{0.01, 0.002}, {0.002, 0.04}};
  static_assert(kf::has_joint_linearization<jointly_linearized>);
  Filter filter{model, kf::vector<2>{0.0, 1.0}, kf::matrix<2, 2>::Identity()};
  linear_process<2> doubled{model.A, 2.0 * model.Qd};
  linear_measurement<2, 1> fix{kf::matrix<1, 2>{{1.0, 0.0}}, kf::matrix<1, 1>{{0.25}}};
  kf::testing::exact_kalman_filter<2, 1> exact{kf::vector<2>{0.0, 1.0},
                                               kf::matrix<2, 2>::Identity()};
  for (int k = 1; k <= 20; ++k) {
    REQUIRE(filter.predict(0.1));
    exact.predict(doubled);
    const kf::vector<1> z{0.1 * k + 0.05 * std::sin(k)};
    REQUIRE(filter.update(fix, z));
    exact.update(fix, z);
  }
  CHECK(near(filter.x(), exact.x, 0, exact_kf_rel_tol));
  CHECK(near(filter.P(), exact.P, 0, exact_kf_rel_tol));
}

}  // namespace

TEST_CASE("ekf and sr_ekf call a model's joint linearize instead of its f, F and Q") {
  SUBCASE("ekf") { check_uses_joint_linearization<kf::ekf<jointly_linearized>>(); }
  SUBCASE("sr_ekf") { check_uses_joint_linearization<kf::sr_ekf<jointly_linearized>>(); }
}

// ---------------------------------------------------------------------------------------------
// kf::ekf's update evaluates the Joseph form multiplied out, P − K H P − (K H P)ᵀ + (K L)(K L)ᵀ
// with L Lᵀ = S (detail/products.hpp), in O(N²M). It is the printed form
// (I − K H) P (I − K H)ᵀ + K R Kᵀ for every K, and where a variance shrinks by more than a factor
// of 100 the filter evaluates the printed form instead.

namespace {

using wide = long double;
template <int R, int C>
using wide_matrix = Eigen::Matrix<wide, R, C>;

/// The printed Joseph form in long double: the reference both evaluations in double are held to.
template <int N, int M>
kf::matrix<N, N> printed_joseph(const kf::matrix<N, N>& P, const kf::matrix<N, M>& K,
                                const kf::matrix<M, N>& H, const kf::matrix<M, M>& R) {
  const wide_matrix<N, N> A =
      wide_matrix<N, N>::Identity() - K.template cast<wide>() * H.template cast<wide>();
  const wide_matrix<N, N> posterior =
      A * P.template cast<wide>() * A.transpose() +
      K.template cast<wide>() * R.template cast<wide>() * K.transpose().template cast<wide>();
  return posterior.template cast<double>();
}

}  // namespace

TEST_CASE(
    "the Joseph form multiplied out is the printed Joseph form for any gain, optimal or not") {
  constexpr int N = 13;
  constexpr int M = 5;
  kf::random_generator rng{2026};
  for (int trial = 0; trial < 20; ++trial) {
    CAPTURE(trial);
    const kf::matrix<N, N> P = random_spd<N>(rng);
    const kf::matrix<M, N> H = random_matrix<M, N>(rng);
    const kf::matrix<M, M> R = random_spd<M>(rng);
    const kf::matrix<M, M> S = H * P * H.transpose() + R;
    const kf::matrix<M, M> L = S.llt().matrixL();  // Eigen's Cholesky, not kf's
    const kf::matrix<N, M> optimal = P * H.transpose() * S.inverse();
    // A random gain, and the optimal one disturbed by 10 %: the identity holds for every K.
    for (const kf::matrix<N, M>& K :
         {kf::matrix<N, M>(random_matrix<N, M>(rng)), optimal,
          kf::matrix<N, M>(optimal +
                           0.1 * optimal.norm() / std::sqrt(N * M) * random_matrix<N, M>(rng))}) {
      const kf::matrix<N, N> expanded =
          kf::detail::joseph_posterior(P, K, kf::matrix<N, M>(P * H.transpose()), L);
      CHECK(expanded == expanded.transpose());  // exactly symmetric, by construction
      // 1e-13: each entry passes through three sums of M = 5 products (K L, L (K L)ᵀ, K W) and
      // three additions, of terms no larger than about 10 (P's eigenvalues lie in [1, 5], K's
      // entries are of order 1): a few tens of ε ≈ 2e-16 of the result's norm; ten times that.
      CHECK(relative_distance(expanded, printed_joseph(P, K, H, R)) <= 1e-13);
    }
  }
}

TEST_CASE(
    "a precise fix on a wide prior: kf::ekf keeps the posterior to rounding, where the "
    "multiplied-out Joseph form alone keeps two digits") {
  // Two positions known to 1e5 (variance 1e10), a velocity to 1, correlated; a fix of both
  // positions with R = 1e-4: the posterior variances are 1e-4 of the fix, 1e-14 of the prior.
  // Rounded at the prior's scale, ε·1e10 ≈ 2e-6, the multiplied-out form keeps two digits of
  // them; the printed form, whose (I − K H) is of order 1e-14 there, keeps all.
  using model = linear_process<3>;
  const kf::matrix<3, 3> P0{{1e10, 2e9, 1e4}, {2e9, 1e10, -3e4}, {1e4, -3e4, 1}};
  linear_measurement<3, 2> fix;
  fix.Hm = kf::matrix<2, 3>{{1, 0, 0}, {0, 1, 0}};
  fix.Rm = 1e-4 * kf::matrix<2, 2>::Identity();  // diagonal: the sequential update applies
  // P⁺ = (P⁻¹ + Hᵀ R⁻¹ H)⁻¹, the information form, in long double.
  const wide_matrix<3, 3> information =
      P0.cast<wide>().inverse() +
      fix.Hm.transpose().cast<wide>() * fix.Rm.cast<wide>().inverse() * fix.Hm.cast<wide>();
  const kf::matrix<3, 3> expected = information.inverse().cast<double>();
  // The error of each entry in units of the posterior's σᵢσⱼ.
  const auto scaled_error = [&](const kf::matrix<3, 3>& P) {
    double worst = 0;
    for (int i = 0; i < 3; ++i)
      for (int j = 0; j < 3; ++j)
        worst = std::max(
            worst, std::abs(P(i, j) - expected(i, j)) / std::sqrt(expected(i, i) * expected(j, j)));
    return worst;
  };

  SUBCASE("the multiplied-out form alone") {
    const kf::matrix<2, 2> S = fix.Hm * P0 * fix.Hm.transpose() + fix.Rm;
    const kf::matrix<3, 2> K = P0 * fix.Hm.transpose() * S.inverse();
    const kf::matrix<2, 2> L = S.llt().matrixL();
    const kf::matrix<3, 3> expanded =
        kf::detail::joseph_posterior(P0, K, kf::matrix<3, 2>(P0 * fix.Hm.transpose()), L);
    MESSAGE("multiplied out: scaled error " << scaled_error(expanded));
    CHECK(scaled_error(expanded) > 1e-4);  // what the filter must not return
  }
  for (const bool sequential : {false, true}) {
    CAPTURE(sequential);
    kf::filter_options options;
    options.sequential_updates = sequential;
    options.min_innovation_rcond = 0.0;  // the fix's S is well-conditioned; the guard is not tested
    kf::ekf<model> filter{model{}, kf::vector<3>::Zero(), P0, options};
    REQUIRE(filter.update(fix, kf::vector<2>{3.0, -2.0}));
    MESSAGE("kf::ekf (sequential " << sequential << "): scaled error " << scaled_error(filter.P()));
    // 1e-13: the printed form rounds at the posterior's own scale, a few ε of σᵢσⱼ (measured:
    // 2e-20 for the vector update, 1e-16 for the sequential one), and the gain's error, ε·cond(S)
    // with cond(S) ≈ 1.5, enters only to second order; 1e-13 is 10⁻¹¹ of the 1e-2 the
    // multiplied-out form alone gets.
    CHECK(scaled_error(filter.P()) <= 1e-13);
  }
}

// ---------------------------------------------------------------------------------------------
// A measurement model may return its H as a kf::selection (kf/selection.hpp); the EKF then
// gathers rows and columns of P instead of multiplying by H.

namespace {

/// Both components of a 2-state, in reverse order, with H written out.
struct picks_dense : linear_measurement<2, 2> {
  picks_dense() {
    Hm = kf::selection<1, 0>::dense<2>();
    Rm = kf::matrix<2, 2>{{0.3, 0.0}, {0.0, 0.2}};
  }
};

/// The same measurement with H declared as the selection.
struct picks_selected : picks_dense {
  kf::selection<1, 0> H(const state&) const { return {}; }
};

static_assert(kf::has_selection_jacobian<picks_selected>);
static_assert(!kf::has_selection_jacobian<picks_dense>);

/// Equal entry by entry (0 and −0 alike): a gather and a product by a unit row give the same
/// number, the other terms of the product being exact zeros.
template <class A, class B>
bool equal_entries(const Eigen::MatrixBase<A>& a, const Eigen::MatrixBase<B>& b) {
  return (a.array() == b.array()).all();
}

}  // namespace

TEST_CASE_TEMPLATE(
    "a measurement whose H is a kf::selection gives every variant the filter of its dense H, "
    "entry for entry",
    Variant, KF_ALL_VARIANTS) {
  const random_linear_system<2, 1> sys(17);
  for (const bool sequential : {false, true}) {
    CAPTURE(sequential);
    kf::filter_options options;
    options.sequential_updates = sequential;
    using filter_type = typename Variant::template filter<linear_process<2>>;
    filter_type dense{sys.process, sys.x0, sys.P0, options};
    filter_type selected{sys.process, sys.x0, sys.P0, options};
    for (int k = 0; k < 20; ++k) {
      REQUIRE(dense.predict(0.1));
      REQUIRE(selected.predict(0.1));
      const kf::vector<2> z{std::sin(0.3 * k), std::cos(0.2 * k)};
      const auto a = dense.update(picks_dense{}, z);
      const auto b = selected.update(picks_selected{}, z);
      REQUIRE(a);
      REQUIRE(b);
      CHECK(equal_entries(a.innovation_covariance, b.innovation_covariance));
      CHECK(a.nis == b.nis);
    }
    CHECK(equal_entries(dense.x(), selected.x()));
    CHECK(equal_entries(dense.P(), selected.P()));
  }
}

TEST_CASE("kf::selection stands for the rows of the identity it selects") {
  using H = kf::selection<3, 1, 1>;
  static_assert(H::rows == 3 && H::max_index == 3);
  const kf::matrix<3, 5> expected{{0, 0, 0, 1, 0}, {0, 1, 0, 0, 0}, {0, 1, 0, 0, 0}};
  CHECK(H::dense<5>() == expected);
  static_assert(kf::selection_of<H, 3, 4>);
  static_assert(!kf::selection_of<H, 3, 3>);  // index 3 is not below 3
  static_assert(!kf::selection_of<H, 2, 5>);  // three rows, not two
}

// ---------------------------------------------------------------------------------------------
// A process model may declare which entries of F may be nonzero (kf/sparsity.hpp); kf::ekf then
// forms F P Fᵀ + Q from them alone, and refuses an F that breaks the declaration.

namespace {

/// Position and velocity in 3-D: p⁺ = p + dt v, v⁺ = 0.99 v, with v_x also driven by v_y: F is
/// the identity's pattern plus four entries. A 7th state is forgotten at each step (F(6, 6) = 0,
/// a declared entry that happens to be zero) and renewed by Q.
constexpr auto cv_pattern = kf::sparsity<7, 7>::identity().with({{0, 3}, {1, 4}, {2, 5}, {3, 4}});

struct dense_cv : linear_process<7> {
  dense_cv() {
    A.setZero();
    A.topLeftCorner<6, 6>().setIdentity();
    A(0, 3) = A(1, 4) = A(2, 5) = 0.1;
    A(3, 3) = A(4, 4) = A(5, 5) = 0.99;
    A(3, 4) = 0.05;
    // Q: white acceleration (the position–velocity terms off the diagonal) and a forgotten state.
    Qd.setZero();
    for (int i = 0; i < 3; ++i) {
      Qd(i, i) = 1e-3 / 3;
      Qd(i, i + 3) = Qd(i + 3, i) = 1e-2 / 2;
      Qd(i + 3, i + 3) = 1e-1;
    }
    Qd(6, 6) = 1.0;
  }
};

/// The same model with F's and Q's patterns declared.
struct sparse_cv : dense_cv {
  static constexpr auto F_sparsity = cv_pattern;
  static constexpr auto Q_sparsity =
      kf::sparsity<7, 7>::identity().with({{0, 3}, {3, 0}, {1, 4}, {4, 1}, {2, 5}, {5, 2}});
};

static_assert(kf::declares_F_sparsity<sparse_cv> && kf::declares_Q_sparsity<sparse_cv>);

/// A diagonal Q, declared so: its positive semi-definiteness is its diagonal's sign alone.
struct diagonal_noise_cv : dense_cv {
  static constexpr auto Q_sparsity = kf::sparsity<7, 7>::identity();
  diagonal_noise_cv() {
    const kf::vector<7> q = Qd.diagonal();
    Qd = q.asDiagonal();
  }
};

/// A pattern with blocks and a row without nonzeros (row 6).
constexpr auto holed_pattern =
    kf::sparsity<7, 7>::none()
        .with({{0, 0}, {1, 1}, {2, 2}, {3, 3}, {0, 3}, {1, 4}, {2, 5}, {3, 4}, {5, 0}})
        .with_block(4, 0, 2, 3)
        .with({{4, 4}, {5, 5}});
static_assert(!kf::declares_F_sparsity<dense_cv>);

}  // namespace

TEST_CASE("kf::sparsity says which entries may be nonzero") {
  constexpr auto p = kf::sparsity<3, 4>::none().with({{0, 1}}).with_block(1, 2, 2, 2);
  static_assert(p.count() == 5);
  static_assert(p.at(0, 1) && !p.at(0, 0) && p.at(1, 2) && p.at(2, 3) && !p.at(1, 1));
  static_assert(p.count_in_row(0) == 1 && p.count_in_row(1) == 2);
  static_assert(kf::sparsity<2, 2>::identity().count() == 2);
  static_assert(kf::sparsity<2, 3>::dense().count() == 6);
  static_assert(cv_pattern.count() == 11 && cv_pattern.count_in_row(6) == 1);
  // Compressed rows: row 0's columns are 0 and 3, in order.
  constexpr const auto& rows = kf::detail::compressed_rows<cv_pattern>::value;
  static_assert(rows.start[0] == 0 && rows.start[1] == 2 && rows.column[0] == 0 &&
                rows.column[1] == 3 && rows.start[7] == 11);
}

TEST_CASE("F P Fᵀ + Q from F's declared nonzeros is the dense product, exactly symmetric") {
  // Random F inside a pattern with blocks and an empty row, random SPD P and symmetric Q. Each
  // entry of a sum of n products rounds by at most about n ε of the sum of the products' magnitudes
  // (|F| |P| |F|ᵀ + |Q|): the bound, with n = 7 terms a pass and two passes.
  static_assert(holed_pattern.count_in_row(6) == 0 && holed_pattern.count() == 16);
  constexpr double bound = 2 * 7 * std::numeric_limits<double>::epsilon();
  kf::random_generator rng(23);
  for (int trial = 0; trial < 20; ++trial) {
    kf::matrix<7, 7> F = kf::matrix<7, 7>::Zero();
    const kf::matrix<7, 7> values = random_matrix<7, 7>(rng);
    for (int r = 0; r < 7; ++r)
      for (int c = 0; c < 7; ++c)
        if (holed_pattern.at(r, c)) F(r, c) = values(r, c);
    const kf::matrix<7, 7> G = random_matrix<7, 7>(rng);
    const kf::matrix<7, 7> P = G * G.transpose() + 0.1 * kf::matrix<7, 7>::Identity();
    const kf::matrix<7, 7> B = random_matrix<7, 7>(rng);
    const kf::matrix<7, 7> Q = 0.5 * (B + B.transpose());
    const kf::matrix<7, 7> dense = F * P * F.transpose() + Q;
    const kf::matrix<7, 7> sparse = kf::detail::sparse_sandwich_plus<holed_pattern>(F, P, Q);
    const kf::matrix<7, 7> scale =
        F.cwiseAbs() * P.cwiseAbs() * F.cwiseAbs().transpose() + Q.cwiseAbs();
    CHECK(((sparse - dense).cwiseAbs().array() <= bound * scale.array()).all());
    CHECK(sparse == sparse.transpose());
    CHECK(kf::detail::finite_and_zero_outside<holed_pattern>(F));
    F(6, 0) = 1e-300;  // one entry outside, however small
    CHECK_FALSE(kf::detail::finite_and_zero_outside<holed_pattern>(F));
  }
}

TEST_CASE("kf::ekf with F's sparsity declared is the filter of the dense F, to rounding") {
  // The sparse and the dense F P Fᵀ are the same sums in another order: the two filters agree
  // to a few ε of P's scale after 50 steps (1e-12 relative, the speed issue's bound).
  const kf::vector<7> x0 = kf::vector<7>::LinSpaced(7, -1.0, 1.0);
  const kf::matrix<7, 7> P0 = kf::vector<7>::Constant(2.0).asDiagonal();
  kf::ekf dense{dense_cv{}, x0, P0};
  kf::ekf sparse{sparse_cv{}, x0, P0};
  linear_measurement<7, 2> position;
  position.Hm(0, 0) = position.Hm(1, 1) = 1.0;
  position.Rm = 0.01 * kf::matrix<2, 2>::Identity();
  for (int k = 0; k < 50; ++k) {
    REQUIRE(dense.predict(0.1));
    REQUIRE(sparse.predict(0.1));
    CHECK(sparse.P() == sparse.P().transpose());
    if (k % 5 == 4) {
      const kf::vector<2> z{std::sin(0.1 * k), std::cos(0.1 * k)};
      REQUIRE(dense.update(position, z));
      REQUIRE(sparse.update(position, z));
    }
  }
  CHECK(near(sparse.x(), dense.x(), 1e-15, 1e-12));
  CHECK(near(sparse.P(), dense.P(), 1e-15, 1e-12));
}

TEST_CASE("an F or a Q that breaks its declared sparsity is refused and the filter is unchanged") {
  const kf::vector<7> x0 = kf::vector<7>::Constant(0.5);
  const kf::matrix<7, 7> P0 = kf::matrix<7, 7>::Identity();
  const double nan = std::numeric_limits<double>::quiet_NaN();
  struct step_case {
    bool in_F;  // the entry is F's, else Q's (Q's entry set on both sides: Q stays symmetric)
    int row, col;
    double value;
    kf::status expected;
  };
  for (const auto& c : {step_case{true, 0, 1, 1e-9, kf::status::outside_declared_sparsity},
                        step_case{true, 6, 0, 1.0, kf::status::outside_declared_sparsity},
                        step_case{true, 0, 1, nan, kf::status::non_finite_model},
                        step_case{true, 0, 3, nan, kf::status::non_finite_model},
                        step_case{false, 0, 1, 1e-9, kf::status::outside_declared_sparsity},
                        step_case{false, 0, 1, nan, kf::status::non_finite_model},
                        step_case{false, 0, 3, 1.0, kf::status::not_positive_definite}}) {
    CAPTURE(c.in_F);
    CAPTURE(c.row);
    CAPTURE(c.col);
    sparse_cv model;
    if (c.in_F) {
      model.A(c.row, c.col) = c.value;
    } else {
      model.Qd(c.row, c.col) = model.Qd(c.col, c.row) = c.value;  // 1.0 at (0, 3): indefinite
    }
    kf::ekf filter{model, x0, P0};
    CHECK(filter.predict(0.1).status == c.expected);
    CHECK(bitwise_equal(filter.x(), x0));
    CHECK(bitwise_equal(filter.P(), P0));
    if (!c.in_F) {  // the other three check Q with its pattern too (F is kf::ekf's alone)
      kf::ukf unscented{model, x0, P0};
      CHECK(unscented.predict(0.1).status == c.expected);
      CHECK(bitwise_equal(unscented.x(), x0));
      CHECK(bitwise_equal(unscented.P(), P0));
      kf::sr_ekf square_root{model, x0, P0};
      const kf::matrix<7, 7> S0 = square_root.sqrt_P();
      CHECK(square_root.predict(0.1).status == c.expected);
      CHECK(bitwise_equal(square_root.x(), x0));
      CHECK(bitwise_equal(square_root.sqrt_P(), S0));
      kf::sr_ukf square_root_unscented{model, x0, P0};
      CHECK(square_root_unscented.predict(0.1).status == c.expected);
      CHECK(bitwise_equal(square_root_unscented.x(), x0));
      CHECK(bitwise_equal(square_root_unscented.sqrt_P(), S0));
    }
  }
  // A declared diagonal Q: one negative variance is refused, zero variances are not (a
  // semi-definite Q), and an entry off the diagonal is outside the pattern.
  struct diagonal_case {
    int row, col;
    double value;
    kf::status expected;
  };
  for (const auto& c : {diagonal_case{4, 4, -1e-12, kf::status::not_positive_definite},
                        diagonal_case{4, 4, 0.0, kf::status::accepted},
                        diagonal_case{2, 5, 1e-3, kf::status::outside_declared_sparsity}}) {
    CAPTURE(c.row);
    CAPTURE(c.value);
    diagonal_noise_cv model;
    model.Qd(c.row, c.col) = model.Qd(c.col, c.row) = c.value;
    kf::ekf filter{model, x0, P0};
    CHECK(filter.predict(0.1).status == c.expected);
    if (c.expected != kf::status::accepted) CHECK(bitwise_equal(filter.P(), P0));
    kf::sr_ekf square_root{model, x0, P0};  // √Q as the square roots of the diagonal
    CHECK(square_root.predict(0.1).status == c.expected);
  }
  // That √Q is the one psd_square_root finds for the same Q undeclared: the square-root filters
  // run bitwise alike with and without the declaration.
  diagonal_noise_cv declared;
  dense_cv undeclared;
  undeclared.Qd = declared.Qd;
  kf::sr_ekf a{declared, x0, P0};
  kf::sr_ekf b{undeclared, x0, P0};
  kf::sr_ukf c{declared, x0, P0};
  kf::sr_ukf d{undeclared, x0, P0};
  for (int k = 0; k < 10; ++k) {
    REQUIRE(a.predict(0.1));
    REQUIRE(b.predict(0.1));
    REQUIRE(c.predict(0.1));
    REQUIRE(d.predict(0.1));
  }
  CHECK(bitwise_equal(a.sqrt_P(), b.sqrt_P()));
  CHECK(bitwise_equal(c.sqrt_P(), d.sqrt_P()));
}
