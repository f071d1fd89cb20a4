// SPDX-License-Identifier: MIT
// Every variant on the Dyer–McReynolds ill-conditioned update; the bad-input matrix of
// docs/robustness.md (a typed status that leaves x and P bitwise unchanged, errors at
// construction); reset; the NIS gate; sequential scalar updates.
#include <algorithm>
#include <cmath>
#include <fstream>
#include <initializer_list>
#include <iterator>
#include <kf/kf.hpp>
#include <limits>
#include <numbers>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>
#include <vector>

#include "support/bad_input_matrix.hpp"
#include "support/filter_variants.hpp"

using namespace kf::testing;

// ---------------------------------------------------------------------------------------------
// Dyer & McReynolds (1969), as posed by Grewal & Andrews: P0 = I₃, H = [[1,1,1],[1,1,1+δ]],
// R = δ²I₂, one update. As δ → 0, δ² vanishes next to 1 in double precision and the conventional
// covariance update breaks down; square-root forms keep going.

namespace {

struct dyer_measurement {
  using state = kf::vector<3>;
  using measurement = kf::vector<2>;
  double delta = 1e-1;
  measurement h(const state& x) const { return H(x) * x; }
  kf::matrix<2, 3> H(const state&) const { return kf::matrix<2, 3>{{1, 1, 1}, {1, 1, 1 + delta}}; }
  kf::matrix<2, 2> R(const state&) const { return delta * delta * kf::matrix<2, 2>::Identity(); }
};

// P⁺ = (I + Hᵀ H / δ²)⁻¹ in closed form, evaluated without cancellation. In the orthonormal basis
// v = (1, −1, 0)/√2 (the null space of H), u₁ = (1, 1, 0)/√2, u₂ = (0, 0, 1): P⁺ = v vᵀ + U M⁻¹ Uᵀ
// with A = (HU)ᵀ(HU) = [[a, b], [b, c]], a = 4, b = √2 (2 + δ), c = 2 + 2δ + δ², det A = 2δ²
// exactly, hence M⁻¹ = (I + A/δ²)⁻¹ = [[δ² + c, −b], [−b, δ² + a]] / (δ² + a + c + 2).
kf::matrix<3, 3> dyer_posterior(double d) {
  const double s = std::numbers::sqrt2;
  const double a = 4;
  const double b = s * (2 + d);
  const double c = 2 + 2 * d + d * d;
  const double den = d * d + a + c + 2;
  const kf::matrix<2, 2> Minv{{(d * d + c) / den, -b / den}, {-b / den, (d * d + a) / den}};
  const kf::vector<3> v{1 / s, -1 / s, 0};
  kf::matrix<3, 2> U;
  U << 1 / s, 0, 1 / s, 0, 0, 1;
  return v * v.transpose() + U * Minv * U.transpose();
}

}  // namespace

TEST_CASE_TEMPLATE(
    "the Dyer–McReynolds ill-conditioned update: square-root forms stay exact to "
    "1e-6 down to δ = 1e-9, conventional forms report their breakdown",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<linear_process<3>>;
  for (int e = 1; e <= 12; ++e) {
    const double delta = std::pow(10.0, -e);
    CAPTURE(delta);
    filter_type filter{linear_process<3>{}, kf::vector<3>::Zero(), kf::matrix<3, 3>::Identity()};
    const kf::matrix<3, 3> P_before = filter.P();
    const kf::vector<3> x_true{0.3, -0.2, 0.5};
    const dyer_measurement m{delta};
    const auto result = filter.update(m, m.h(x_true));
    const kf::matrix<3, 3> expected = dyer_posterior(delta);
    const double error = relative_distance(filter.P(), expected);
    MESSAGE("δ = " << delta << ": status " << kf::to_string(result.status)
                   << ", relative error of P " << error);
    if constexpr (Variant::square_root) {
      const kf::matrix<3, 3> S = filter.sqrt_P();
      CHECK(S.allFinite());
      CHECK(S.isLowerTriangular(0.0));
      CHECK((S.diagonal().array() >= 0).all());
      if (delta >= 1e-9) {
        REQUIRE(result);
        CHECK(error <= dyer_rel_tol);
      }
    }
    if (result) {
      // Whatever a variant accepts it must have got right: a breakdown is never silent. Below
      // δ = 1e-9 the square-root forms degrade gracefully (measured: 9e-6 at 1e-11, 5e-5 at
      // 1e-12, rounding of the pre-array amplified by cond ≈ 1/δ²·ε): a bound of 1e-3 there.
      CHECK(error <= (delta >= 1e-9 ? dyer_rel_tol : 1e-3));
    } else {
      CHECK(bitwise_equal(filter.P(), P_before));
      CHECK(bitwise_equal(filter.x(), kf::vector<3>::Zero()));
    }
    if (delta == 1e-1) CHECK(result);
    if (!Variant::square_root && delta <= 1e-9) {
      // δ² is below ε next to 1: H P Hᵀ + R has lost its information and the conventional form
      // must say so.
      CHECK_FALSE(result);
    }
  }
}

// ---------------------------------------------------------------------------------------------
// One state measured twice in one update, H = [[1, 0, 0], [1, 0, 0]], R = r I, with r far below
// the prior: the innovation covariance [[P₀₀ + r, P₀₀], [P₀₀, P₀₀ + r]] is singular to within r.
// The posterior is known in closed form (Sherman–Morrison on P⁻¹ + Hᵀ R⁻¹ H = P⁻¹ + (2/r) e₀e₀ᵀ):
// P⁺ = P − P e₀ e₀ᵀ P / (P₀₀ + r/2), evaluated below without cancellation. kf::sr_ukf's Joseph
// form used to accept it with P₀₀ 13 times too large (double, r = 1e-16) up to 1.6e14 times
// (float, r = 1e-14): its gain, solved from the ill-conditioned Syy, carried Syy's condition into
// the difference χ − K Z. Every outcome must be right or a typed refusal that changes nothing.

namespace {

template <class T>
struct still_state {
  using state = kf::vector<3, T>;
  template <class U>
  kf::vector<3, U> f(const kf::vector<3, U>& x, T) const {
    return x;
  }
  kf::matrix<3, 3, T> Q(const state&, T) const { return kf::matrix<3, 3, T>::Zero(); }
};

template <class T>
struct measured_twice {
  using state = kf::vector<3, T>;
  using measurement = kf::vector<2, T>;
  T r;
  template <class U>
  kf::vector<2, U> h(const kf::vector<3, U>& x) const {
    return {x[0], x[0]};
  }
  kf::matrix<2, 2, T> R(const state&) const { return r * kf::matrix<2, 2, T>::Identity(); }
};

template <class T>
kf::matrix<3, 3, T> twice_prior() {
  return kf::matrix<3, 3, T>{{T(2), T(0.3), T(0)}, {T(0.3), T(1), T(0.1)}, {T(0), T(0.1), T(0.5)}};
}

// The closed form in double from the prior's values (exact in either scalar's inputs): the row
// and column of state 0 scale by (r/2)/(P₀₀ + r/2); the rest subtracts P_i0 P_0j/(P₀₀ + r/2),
// which is no smaller than the result there.
kf::matrix<3, 3> twice_posterior(const kf::matrix<3, 3>& P, double r) {
  const double d = P(0, 0) + r / 2;
  kf::matrix<3, 3> out;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      out(i, j) = (i == 0 || j == 0) ? P(i, j) * (r / 2) / d : P(i, j) - P(i, 0) * P(0, j) / d;
  out(0, 0) = P(0, 0) * (r / 2) / d;
  return out;
}

// The largest error of P⁺ in units of the posterior's own standard deviations,
// max |P_ij − E_ij| / √(E_ii E_jj): a relative error that a tiny variance does not hide.
template <class T>
double scaled_error(const kf::matrix<3, 3, T>& P, const kf::matrix<3, 3>& E) {
  double worst = 0;
  for (int i = 0; i < 3; ++i)
    for (int j = 0; j < 3; ++j)
      worst = std::max(worst, std::abs(double(P(i, j)) - E(i, j)) / std::sqrt(E(i, i) * E(j, j)));
  return worst;
}

template <class Variant, class T>
void check_measured_twice(std::initializer_list<T> noise) {
  using filter_type = typename Variant::template filter<still_state<T>>;
  const kf::matrix<3, 3> prior = twice_prior<T>().template cast<double>();
  for (const T r : noise) {
    CAPTURE(double(r));
    filter_type filter{still_state<T>{}, kf::vector<3, T>::Zero(), twice_prior<T>()};
    const auto before = filter.P();
    const auto result = filter.update(measured_twice<T>{r}, kf::vector<2, T>{T(0.1), T(0.1)});
    const double error = scaled_error(filter.P(), twice_posterior(prior, double(r)));
    // The data fix the posterior to within its conditioning: the two measurements' information
    // outweighs the prior's by κ = 2 P₀₀ / r. A backward-stable square-root update is off by about
    // ε √κ in units of the posterior σ (measured: SR-EKF 8e-8 in double at r = 1e-18, where
    // ε √κ = 2e-7; 0.047 in float at r = 1e-10, where it is 0.012); a covariance-form update,
    // which squares the condition, by about ε κ (UKF 3.6e-9 in double at r = 1e-8, where
    // ε κ = 4e-8; 3.4e-3 in float at r = 1e-4, where it is 2.4e-3). Ten times that is the bound,
    // and never more than 0.1: an answer off by a tenth of the posterior σ is wrong whatever the
    // conditioning, and must be a refusal. The failure this test records was an error of 12
    // (double) and up to 1e14 (float).
    const double kappa = 2 * prior(0, 0) / double(r);
    const double tolerance = std::min(0.1, 10 * std::numeric_limits<T>::epsilon() *
                                               (Variant::square_root ? std::sqrt(kappa) : kappa));
    MESSAGE(std::string(kf::filter_traits<filter_type>::name)
            << std::string(sizeof(T) == 4 ? " float" : " double") << " r = " << double(r) << ": "
            << kf::to_string(result.status) << ", scaled error of P " << error << " (bound "
            << tolerance << ")");
    if (result) {
      CHECK(error <= tolerance);
    } else {
      CHECK(bitwise_equal(filter.P(), before));
      CHECK(bitwise_equal(filter.x(), kf::vector<3, T>::Zero()));
    }
    // kf::sr_ukf, whose default joint form takes Syy, the gain and S⁺ from one QR, answers at
    // every r (measured), and to rounding: 2.4e-14 in double at r = 1e-18, 1.4e-7 in float.
    // 1e-12 and 1e-6 leave 40 and 7 times that, and are 10¹³ and 10⁷ below the Joseph form's
    // error of 12 that this test was written for.
    if constexpr (std::is_same_v<Variant, sr_ukf_variant>) {
      CHECK(result);
      CHECK(error <= (std::is_same_v<T, double> ? 1e-12 : 1e-6));
    }
    // The conventional forms in float: at r = 2e-6 the guard's estimate of S's reciprocal
    // condition, (min Lᵢᵢ / max Lᵢᵢ)² ≈ 2r/P₀₀ = 2e-6, is a fifth of the float default (1e-5),
    // where their gain would keep ε/rcond ≈ 3 %: refused. (Under the old single default, 1e-10,
    // it was accepted.)
    if constexpr (!Variant::square_root && std::is_same_v<T, float>)
      if (r == 2e-6f) CHECK(result.status == kf::status::ill_conditioned);
  }
}

}  // namespace

TEST_CASE_TEMPLATE(
    "a state measured twice with a tiny R: every variant, in double and float, is right or "
    "refuses with x and P unchanged",
    Variant, KF_ALL_VARIANTS) {
  SUBCASE("double") { check_measured_twice<Variant, double>({1e-8, 1e-12, 1e-16, 1e-18}); }
  SUBCASE("float") { check_measured_twice<Variant, float>({1e-4f, 2e-6f, 1e-8f, 1e-10f, 1e-14f}); }
}

// ---------------------------------------------------------------------------------------------
// The bad-input matrix (docs/robustness.md; support/bad_input_matrix.hpp, shared with the float
// table of filters_robustness_float.cpp) and models that throw.

namespace {

constexpr double not_a_number = std::numeric_limits<double>::quiet_NaN();
constexpr double infinity = std::numeric_limits<double>::infinity();

}  // namespace

TEST_CASE(
    "a model that throws in f, Q, h or R: every filter passes the exception on with x and P "
    "bitwise unchanged, and goes on as if it had not happened") {
  check_throwing_model<kf::ekf<faulty_process<double>>>(false);
  check_throwing_model<kf::ukf<faulty_process<double>>>(false);
  check_throwing_model<kf::sr_ekf<faulty_process<double>>>(false);
  check_throwing_model<kf::sr_ukf<faulty_process<double>>>(false);
  check_throwing_model<kf::sr_ukf<faulty_process<double>>>(true);
}

TEST_CASE(
    "the bad-input matrix: every case gets a typed status or std::invalid_argument, leaves the "
    "filter bitwise unchanged, and matches the table of docs/robustness.md") {
  const std::string table = render_bad_input_table<double>();
  check_filter_independent_rows(table);
  const std::string documented = documented_bad_input_table<double>();
  if (documented != table) MESSAGE("the table as measured, for docs/robustness.md:\n" << table);
  CHECK(documented == table);
}

TEST_CASE("the Householder triangularisation does not overflow below DBL_MAX") {
  // [[b, 0], [0, 1], [b, b]] has AᵀA = [[2b², b²], [b², b² + 1]]: T Tᵀ/b² = [[2, 1], [1, 1 +
  // 1/b²]]. With b = 1e154, vᵀv of the first column (≈ 4b²) overflows; the factor must still be
  // right.
  for (const double b : {1.0, 1e154, 1e300, 1e-160, 1e-310}) {
    CAPTURE(b);
    const kf::matrix<3, 2> A{{b, 0.0}, {0.0, 1.0}, {b, b}};
    const kf::matrix<2, 2> T = kf::detail::lower_triangularize(A);
    const kf::matrix<2, 2> expected{{std::sqrt(2.0) * b, 0.0},
                                    {b / std::sqrt(2.0), std::sqrt(b * b / 2 + 1.0)}};
    // About ten roundings relative to b; for a subnormal b the rounding is absolute, a few
    // subnormal ulps.
    constexpr double tol = 1e-14;
    const double abs_tol = 8 * std::numeric_limits<double>::denorm_min();
    CHECK(T.allFinite());
    CHECK(near(T(0, 0), expected(0, 0), abs_tol, tol));
    CHECK(near(T(1, 0), expected(1, 0), abs_tol, tol));
    if (b * b / 2 + 1.0 < infinity) CHECK(near(T(1, 1), expected(1, 1), abs_tol, tol));
  }
}

namespace {

/// The QR of [D; Lᵀ] that uses the triangle (kf::sr_ekf's and kf::sr_ukf's time updates) against
/// the dense QR of the same stacked pre-array: the same factor, entry by entry, when the
/// pre-array has full rank (the factor with a non-negative diagonal is then unique); otherwise
/// the same T Tᵀ.
template <int Rows, int N>
void check_triangle_qr(const kf::matrix<Rows, N>& D, const kf::matrix<N, N>& L,
                       bool full_rank = true) {
  kf::matrix<Rows + N, N> pre;
  pre.template topRows<Rows>() = D;
  pre.template bottomRows<N>() = L.transpose();
  const kf::matrix<N, N> dense = kf::detail::lower_triangularize(pre);
  const kf::matrix<N, N> structured = kf::detail::lower_triangularize_with_factor(D, L);
  // Both are backward-stable QRs of one well-conditioned pre-array (a few dozen roundings per
  // entry), and their factors agree to that, relative to the pre-array's largest entry.
  const double scale = pre.cwiseAbs().maxCoeff();
  CHECK(structured.allFinite());
  if (full_rank) {
    CHECK((structured - dense).cwiseAbs().maxCoeff() <= 1e-13 * scale);
  } else {
    const double unit = scale > 0 ? scale : 1.0;  // no overflow in T Tᵀ
    const kf::matrix<N, N> a = structured / unit, b = dense / unit;
    CHECK((a * a.transpose() - b * b.transpose()).cwiseAbs().maxCoeff() <= 1e-13);
  }
  CHECK(structured.isLowerTriangular(0.0));
  CHECK((structured.diagonal().array() >= 0.0).all());
}

}  // namespace

namespace {

/// The lower Cholesky factor of a symmetric positive definite A, in long double (64-bit mantissa,
/// exponents to ±4932: AᵀA of a double array neither overflows nor underflows there).
template <int N>
Eigen::Matrix<long double, N, N> long_double_cholesky(const Eigen::Matrix<long double, N, N>& A) {
  Eigen::Matrix<long double, N, N> L = Eigen::Matrix<long double, N, N>::Zero();
  for (int j = 0; j < N; ++j) {
    long double d = A(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    L(j, j) = std::sqrt(d);
    for (int i = j + 1; i < N; ++i) {
      long double s = A(i, j);
      for (int k = 0; k < j; ++k) s -= L(i, k) * L(j, k);
      L(i, j) = s / L(j, j);
    }
  }
  return L;
}

}  // namespace

TEST_CASE("kf's Cholesky factor and its reciprocal pivots equal a long-double Cholesky") {
  kf::random_generator rng(5);
  for (int trial = 0; trial < 20; ++trial) {
    CAPTURE(trial);
    const kf::matrix<13, 13> A = random_spd<13>(rng);
    kf::matrix<13, 13> L = A;
    kf::vector<13> inv_pivot;
    REQUIRE(kf::detail::cholesky_in_place(L, inv_pivot));
    const kf::matrix<13, 13> expected =
        long_double_cholesky<13>(A.cast<long double>()).cast<double>();
    // random_spd's A has eigenvalues in [1, 5]: its factor is well-conditioned, and each entry
    // passes through ≤ 13 products and a square root and a reciprocal: 1e-14 of the largest.
    CHECK((L - expected).cwiseAbs().maxCoeff() <= 1e-14 * expected.cwiseAbs().maxCoeff());
    CHECK(L.isLowerTriangular(0.0));
    // 1/Lᵢᵢ as √(1/dᵢ): two roundings from the reciprocal of the returned pivot.
    CHECK((inv_pivot.cwiseProduct(L.diagonal()).array() - 1.0).abs().maxCoeff() <= 4e-16);
  }
  // Not positive definite: refused, at the pivot that is zero or negative or not a number.
  const kf::matrix<2, 2> singular{{1.0, 1.0}, {1.0, 1.0}};
  const kf::matrix<2, 2> indefinite{{1.0, 2.0}, {2.0, 1.0}};
  const kf::matrix<2, 2> nan_pivot{{1.0, 0.0}, {0.0, not_a_number}};
  for (const kf::matrix<2, 2>& bad : {singular, indefinite, nan_pivot}) {
    CAPTURE(bad);
    kf::matrix<2, 2> L = bad;
    CHECK_FALSE(kf::detail::cholesky_in_place(L));
  }
}

TEST_CASE("the innovation's factor, NIS and gain equal long-double computations, in any units") {
  // kf::detail::factored_innovation factors S scaled to unit diagonal, and solves with the
  // reciprocal pivots. S in mixed units, D Sₙ D with D from 1e-6 to 1e4 (positions in radians
  // next to velocities); the references in long double.
  kf::random_generator rng(9);
  const kf::vector<5> units{1e-6, 1.0, 1e4, 0.01, 100.0};
  for (int trial = 0; trial < 20; ++trial) {
    CAPTURE(trial);
    const kf::matrix<5, 5> S = units.asDiagonal() * random_spd<5>(rng) * units.asDiagonal();
    const kf::detail::factored_innovation<5, double> factored(S, 0.0);
    REQUIRE(factored.status() == kf::status::accepted);
    const Eigen::Matrix<long double, 5, 5> Sl = S.cast<long double>();
    const Eigen::Matrix<long double, 5, 5> L = long_double_cholesky<5>(Sl);
    // Row i of the factor is of the order of √Sᵢᵢ: each entry within 1e-14 of it (a few dozen
    // roundings; Sₙ's eigenvalues lie in [1, 5] up to the scaling).
    const kf::matrix<5, 5> factor = factored.factor();
    for (int i = 0; i < 5; ++i)
      CHECK(static_cast<double>(
                (factor.row(i).cast<long double>() - L.row(i)).cwiseAbs().maxCoeff()) <=
            1e-14 * std::sqrt(S(i, i)));
    const kf::vector<5> y = units.cwiseProduct(kf::testing::random_matrix<5, 1>(rng));
    const long double nis = y.cast<long double>().dot(Sl.llt().solve(y.cast<long double>()));
    CHECK(std::abs(static_cast<double>(factored.nis(y) - nis)) <= 1e-13 * static_cast<double>(nis));
    // K = B S⁻¹ column by column (each an independent solve): relative to the column's norm.
    const kf::matrix<13, 5> B = kf::testing::random_matrix<13, 5>(rng) * units.asDiagonal();
    const kf::matrix<13, 5> K = factored.right_solve(B);
    const Eigen::Matrix<long double, 13, 5> expected =
        Sl.llt().solve(B.cast<long double>().transpose()).transpose();
    for (int j = 0; j < 5; ++j)
      CHECK(static_cast<double>((K.col(j).cast<long double>() - expected.col(j)).norm() /
                                expected.col(j).norm()) <= 1e-13);
  }
  // Not positive definite, or not finite: refused.
  const kf::matrix<2, 2> indefinite{{1.0, 2.0}, {2.0, 1.0}};
  CHECK(kf::detail::factored_innovation<2, double>(indefinite, 0.0).status() ==
        kf::status::not_positive_definite);
  const kf::matrix<2, 2> huge_off_diagonal{{1e-300, 1e300}, {1e300, 1e-300}};  // Sₙ's 1e600
  CHECK(kf::detail::factored_innovation<2, double>(huge_off_diagonal, 0.0).status() ==
        kf::status::not_positive_definite);
  const kf::matrix<2, 2> singular{{4.0, 2.0}, {2.0, 1.0}};
  CHECK(kf::detail::factored_innovation<2, double>(singular, 0.0).status() ==
        kf::status::not_positive_definite);
}

TEST_CASE("the Householder factor equals the long-double Cholesky factor of AᵀA at every scale") {
  // An independent computation: T with T Tᵀ = AᵀA is unique for A of full rank (non-negative
  // diagonal). The pre-arrays have kf::sr_ukf's shape (26 deviations over 13 states), at scales
  // from near the smallest normal number to near the largest, where ‖x‖² of a column under- or
  // overflows (each reflector is formed from its column scaled to max 1), some with a column
  // 1e-5 of the others (the factor is column by column the same, scaled).
  kf::random_generator rng(17);
  for (const double scale : {1e-300, 1e-200, 1e-150, 1e-10, 1.0, 1e10, 1e150, 1e200, 1e300}) {
    for (int trial = 0; trial < 12; ++trial) {
      CAPTURE(scale);
      CAPTURE(trial);
      kf::matrix<26, 13> A = kf::testing::random_matrix<26, 13>(rng);
      if (trial % 2 == 1) A.col(trial % 13) *= 1e-5;
      const Eigen::Matrix<long double, 13, 13> AtA =
          A.cast<long double>().transpose() * A.cast<long double>();
      const Eigen::Matrix<long double, 13, 13> expected =
          long_double_cholesky<13>(AtA) * static_cast<long double>(scale);
      const kf::matrix<26, 13> scaled = A * scale;
      const kf::matrix<13, 13> T = kf::detail::lower_triangularize(scaled);
      REQUIRE(T.allFinite());
      // Backward-stable QR: errors of a few dozen roundings of the largest entry (AᵀA's condition
      // number, about 1e11 with the small column, enters the long-double reference at
      // ε = 5e-20, not the double QR).
      const long double largest = expected.cwiseAbs().maxCoeff();
      CHECK(static_cast<double>((T.cast<long double>() - expected).cwiseAbs().maxCoeff() /
                                largest) <= 1e-13);
    }
  }
}

TEST_CASE("the QR that starts from a triangle equals the dense QR of the stacked pre-array") {
  kf::random_generator rng(31);
  for (int trial = 0; trial < 20; ++trial) {
    CAPTURE(trial);
    const kf::matrix<13, 13> L_full = random_spd<13>(rng).llt().matrixL();
    const kf::matrix<13, 13> FS = kf::testing::random_matrix<13, 13>(rng);
    const kf::matrix<26, 13> deviations = kf::testing::random_matrix<26, 13>(rng);
    check_triangle_qr<13, 13>(FS, L_full);          // kf::sr_ekf's [F S, √Q]ᵀ
    check_triangle_qr<26, 13>(deviations, L_full);  // kf::sr_ukf's 26 deviations and √Q
    kf::matrix<13, 13> L_diagonal = L_full.diagonal().asDiagonal();
    check_triangle_qr<13, 13>(FS, L_diagonal);  // a diagonal Q
    L_diagonal(4, 4) = 0.0;                     // a semi-definite Q: a zero pivot
    check_triangle_qr<13, 13>(FS, L_diagonal);
  }
  // A column that is zero in both blocks (a state with no uncertainty and no noise) is skipped, as
  // by the dense QR (the factor is then one of many: the same T Tᵀ); and the scaling keeps huge
  // and tiny pre-arrays finite.
  kf::matrix<3, 3> D{{1.0, 0.0, 2.0}, {0.5, 0.0, -1.0}, {0.0, 0.0, 3.0}};
  const kf::matrix<3, 3> L{{2.0, 0.0, 0.0}, {0.0, 0.0, 0.0}, {1.0, 0.0, 0.5}};
  check_triangle_qr<3, 3>(D, L, false);
  D(1, 1) = 0.25;  // now of full rank
  for (const double b : {1.0, 1e154, 1e300, 1e-160, 1e-300}) {
    CAPTURE(b);
    check_triangle_qr<3, 3>(kf::matrix<3, 3>(b * D), kf::matrix<3, 3>(b * L));
  }
  check_triangle_qr<3, 3>(kf::matrix<3, 3>::Zero(), kf::matrix<3, 3>::Zero(), false);
}

TEST_CASE_TEMPLATE("a filter can be reset to a new x and P, and refuses a bad one", Variant,
                   KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  filter_type filter{constant_velocity{}, kf::vector<2>{0.0, 1.0}, kf::matrix<2, 2>::Identity()};
  const kf::vector<2> x{4.0, 5.0};
  const kf::vector<2> origin = kf::vector<2>::Zero();
  const kf::vector<2> not_finite{not_a_number, 0.0};
  const kf::matrix<2, 2> P{{3.0, 0.5}, {0.5, 2.0}};
  const kf::matrix<2, 2> indefinite{{1.0, 2.0}, {2.0, 1.0}};
  REQUIRE(filter.reset(x, P) == kf::status::accepted);
  CHECK(bitwise_equal(filter.x(), x));
  // The square-root forms give S Sᵀ of P's Cholesky factor: a few roundings of numbers near 1.
  CHECK(near(filter.P(), P, 0, 1e-14));
  const auto before = filter.P();
  CHECK(filter.reset(not_finite, P) == kf::status::non_finite_input);
  CHECK(filter.reset(origin, indefinite) == kf::status::not_positive_definite);
  CHECK(bitwise_equal(filter.P(), before));
  CHECK(bitwise_equal(filter.x(), x));
  if constexpr (Variant::square_root) {
    const kf::matrix<2, 2> upper{{1.0, 0.1}, {0.0, 1.0}};
    const kf::matrix<2, 2> zero_pivot{{1.0, 0.0}, {0.5, 0.0}};
    const kf::matrix<2, 2> overflowing{{1e200, 0.0}, {0.0, 1.0}};
    CHECK(filter.reset_sqrt(origin, upper) == kf::status::not_positive_definite);
    CHECK(filter.reset_sqrt(origin, zero_pivot) == kf::status::not_positive_definite);
    CHECK(filter.reset_sqrt(origin, overflowing) == kf::status::non_finite_model);  // S Sᵀ = ∞
    CHECK(bitwise_equal(filter.P(), before));
    const kf::matrix<2, 2> S{{2.0, 0.0}, {0.5, 1.0}};
    REQUIRE(filter.reset_sqrt(x, S) == kf::status::accepted);
    CHECK(bitwise_equal(filter.sqrt_P(), S));
  }
}

// ---------------------------------------------------------------------------------------------
// The gate, the reported innovation, sequential updates.

namespace {

template <class Filter>
struct snapshot {
  kf::vector<2> x;
  kf::matrix<2, 2> P;
  explicit snapshot(const Filter& f) : x(f.x()), P(f.P()) {}
  bool unchanged(const Filter& f) const {
    return bitwise_equal(f.x(), x) && bitwise_equal(f.P(), P);
  }
};

}  // namespace

TEST_CASE_TEMPLATE("the chi-square gate rejects an outlier and passes ordinary measurements",
                   Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<constant_velocity>;
  filter_type filter{constant_velocity{}, kf::vector<2>{0.0, 1.0}, kf::matrix<2, 2>::Identity(),
                     kf::filter_options{.gate_probability = 0.999}};
  REQUIRE(filter.predict(0.1));
  const snapshot<filter_type> before(filter);
  // S ≈ 1.26 here, so a 50 m jump has NIS ≈ 2000 ≫ χ²_{0.999}(1) = 10.83.
  const auto outlier = filter.update(position_fix{}, kf::vector<1>{50.0});
  CHECK(outlier.status == kf::status::gated);
  CHECK(outlier.nis > kf::chi_square_quantile(0.999, 1));
  CHECK(before.unchanged(filter));
  const auto ordinary = filter.update(position_fix{}, kf::vector<1>{0.3});
  CHECK(ordinary);
  CHECK(ordinary.nis < kf::chi_square_quantile(0.999, 1));
}

TEST_CASE_TEMPLATE("an update reports its innovation, innovation covariance and NIS", Variant,
                   KF_ALL_VARIANTS) {
  typename Variant::template filter<constant_velocity> filter{
      constant_velocity{}, kf::vector<2>{0.0, 1.0}, kf::matrix<2, 2>{{2.0, 0.5}, {0.5, 1.0}}};
  const auto result = filter.update(position_fix{}, kf::vector<1>{1.5});
  REQUIRE(result);
  // y = 1.5 − 0 ; S = P₀₀ + R = 2.25 ; NIS = y²/S = 1.
  constexpr double tol = 1e-14;  // a few roundings of numbers near 1
  CHECK(near(result.innovation[0], 1.5, tol, tol));
  CHECK(near(result.innovation_covariance(0, 0), 2.25, tol, tol));
  CHECK(near(result.nis, 1.0, tol, tol));
}

TEST_CASE_TEMPLATE("sequential scalar updates of a diagonal-R measurement equal the vector update",
                   Variant, ekf_variant, sr_ekf_variant) {
  kf::testing::random_linear_system<6, 3> sys(77);
  sys.measurement.Rm = kf::vector<3>{0.2, 0.5, 1.5}.asDiagonal();
  using filter_type = typename Variant::template filter<linear_process<6>>;
  filter_type vector_form{sys.process, sys.x0, sys.P0};
  filter_type sequential{sys.process, sys.x0, sys.P0,
                         kf::filter_options{.sequential_updates = true}};
  kf::random_generator rng(78);
  for (int k = 0; k < 20; ++k) {
    REQUIRE(vector_form.predict(1.0));
    REQUIRE(sequential.predict(1.0));
    const kf::vector<3> z = kf::testing::random_matrix<3, 1>(rng);
    const auto a = vector_form.update(sys.measurement, z);
    const auto b = sequential.update(sys.measurement, z);
    REQUIRE(a);
    REQUIRE(b);
    CHECK(near(a.nis, b.nis, 0, exact_kf_rel_tol));
  }
  CHECK(near(sequential.x(), vector_form.x(), 0, exact_kf_rel_tol));
  CHECK(near(sequential.P(), vector_form.P(), 0, exact_kf_rel_tol));
}
