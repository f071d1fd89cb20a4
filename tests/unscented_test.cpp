// SPDX-License-Identifier: MIT
// The unscented filters and their building blocks: the sigma-point schemes reproduce the mean and
// covariance they are drawn from, the unscented transform beats linearisation on the polar map,
// every update draws fresh sigma points, the rank-one Cholesky update is exact and fails cleanly,
// and the square-root UKF equals the UKF (and survives Dyer–McReynolds in its Joseph form).
#include <cmath>
#include <kf/sigma_points.hpp>
#include <kf/sr_ukf.hpp>
#include <kf/ukf.hpp>
#include <numbers>
#include <string>
#include <type_traits>

#include "support/eigen_doctest.hpp"
#include "support/linear_models.hpp"

using kf::testing::bitwise_equal;
using kf::testing::linear_measurement;
using kf::testing::linear_process;
using kf::testing::near;
using kf::testing::relative_distance;

// Every class template member compiles, for double and float models.
template class kf::ukf<linear_process<3, double>>;
template class kf::ukf<linear_process<3, float>>;
template class kf::sr_ukf<linear_process<3, double>>;
template class kf::sr_ukf<linear_process<3, float>>;
template class kf::sr_ukf<linear_process<3, double>, kf::spherical_cubature>;

namespace {

// Tolerances, with their reasons.
// Sums of at most 27 weighted O(1) terms reproducing x and P: a few ulps per term.
constexpr double moment_rel_tol = 1e-14;
constexpr double moment_abs_tol = 1e-14;
// Exact algebra computed two ways (sequential vs stacked update, QR vs products, sigma points vs
// Jacobians) over at most 100 steps: rounding of order n·ε·cond per step stays far below this.
constexpr double exact_rel_tol = 1e-9;
// A single step computed two ways: no accumulation over steps.
constexpr double one_step_rel_tol = 1e-12;
// A rank-one update against refactoring the updated matrix: both backward stable, κ(A) ≤ ~100.
constexpr double cholupdate_rel_tol = 1e-13;
// The bound for the square-root forms on the Dyer–McReynolds problem.
constexpr double dyer_rel_tol = 1e-6;

template <int N>
kf::matrix<N, N> random_spd(kf::random_generator& rng) {
  const kf::matrix<N, N> B = kf::testing::random_matrix<N, N>(rng);
  return B * B.transpose() / N + kf::matrix<N, N>::Identity();
}

/// The message of the std::invalid_argument that f throws, or "" when it throws none.
template <class F>
std::string invalid_argument_message(F&& f) {
  try {
    f();
  } catch (const std::invalid_argument& e) {
    return e.what();
  }
  return "";
}

template <int N, class Scheme>
void check_scheme_moments(const Scheme& scheme, std::uint64_t seed) {
  CAPTURE(N);
  kf::random_generator rng(seed);
  const kf::vector<N> x = kf::testing::random_matrix<N, 1>(rng);
  const kf::matrix<N, N> P = random_spd<N>(rng);
  const kf::matrix<N, N> L = P.llt().matrixL();
  const auto w = scheme.template weights<N>();
  static_assert(decltype(w)::count == Scheme::template count<N>);
  CHECK(near(w.Wm.sum(), 1.0, moment_abs_tol, moment_rel_tol));
  const auto chi = kf::sigma_points(w, x, L);
  const kf::vector<N> mean = chi * w.Wm;
  kf::matrix<N, N> cov = kf::matrix<N, N>::Zero();
  for (int i = 0; i < w.count; ++i)
    cov += w.Wc[i] * (chi.col(i) - x) * (chi.col(i) - x).transpose();
  CHECK(near(mean, x, moment_abs_tol, moment_rel_tol));
  CHECK(near(cov, P, moment_abs_tol, moment_rel_tol));
  // The same through the manifold path (⊞ = +, mean relative to the first point).
  const kf::vector<N> mean_ref = kf::detail::weighted_mean(
      w.Wm, chi,
      [](const kf::vector<N>& a, const kf::vector<N>& d) { return kf::vector<N>(a + d); },
      [](const kf::vector<N>& a, const kf::vector<N>& b) { return kf::vector<N>(a - b); });
  CHECK(near(mean_ref, x, moment_abs_tol, moment_rel_tol));
}

template <class Scheme>
void check_scheme_all_sizes(const Scheme& scheme) {
  check_scheme_moments<1>(scheme, 11);
  check_scheme_moments<2>(scheme, 12);
  check_scheme_moments<6>(scheme, 16);
  check_scheme_moments<13>(scheme, 23);
}

}  // namespace

// ---------------------------------------------------------------------------------------------
// Sigma-point schemes.

TEST_CASE("sigma-point schemes: weights sum to 1 and reproduce mean and covariance exactly") {
  SUBCASE("merwe_scaled defaults") { check_scheme_all_sizes(kf::merwe_scaled{}); }
  SUBCASE("merwe_scaled alpha = 0.5, kappa = 1") {
    check_scheme_all_sizes(kf::merwe_scaled{.alpha = 0.5, .beta = 2.0, .kappa = 1.0});
  }
  SUBCASE("julier kappa = 0") { check_scheme_all_sizes(kf::julier{}); }
  SUBCASE("julier kappa = 0.5") { check_scheme_all_sizes(kf::julier{0.5}); }
  SUBCASE("spherical_cubature") { check_scheme_all_sizes(kf::spherical_cubature{}); }
}

TEST_CASE("sigma-point schemes: the documented weights") {
  // merwe_scaled defaults: λ = 0, so Wm₀ = 0, Wc₀ = 2, Wᵢ = 1/(2N), γ = √N.
  const auto m = kf::merwe_scaled{}.weights<4>();
  CHECK(m.Wm[0] == 0.0);
  CHECK(m.Wc[0] == 2.0);
  CHECK(m.Wm[1] == 0.125);
  CHECK(m.gamma == 2.0);
  CHECK((m.Wc.tail<8>().array() > 0).all());
  // julier κ = 1, N = 2: N + κ = 3, W₀ = 1/3, Wᵢ = 1/6.
  const auto j = kf::julier{1.0}.weights<2>();
  CHECK(near(j.Wm[0], 1.0 / 3.0, 0, 1e-15));
  CHECK(near(j.Wc[3], 1.0 / 6.0, 0, 1e-15));
  const auto c = kf::spherical_cubature{}.weights<5>();
  static_assert(decltype(c)::count == 10 && !decltype(c)::has_center);
  CHECK(c.Wm[9] == 0.1);
}

TEST_CASE("sigma-point schemes: bad parameters throw at filter construction, naming them") {
  using process = linear_process<3>;
  const kf::vector<3> x0 = kf::vector<3>::Zero();
  const kf::matrix<3, 3> P0 = kf::matrix<3, 3>::Identity();
  const auto ukf_message = [&](auto scheme) {
    return invalid_argument_message([&] { kf::ukf f{process{}, x0, P0, scheme}; });
  };
  const auto sr_message = [&](auto scheme) {
    return invalid_argument_message([&] { kf::sr_ukf f{process{}, x0, P0, scheme}; });
  };
  for (const double alpha : {0.0, -0.5, 1.5, std::nan("")}) {
    CAPTURE(alpha);
    CHECK(ukf_message(kf::merwe_scaled{.alpha = alpha}).find("alpha") != std::string::npos);
    CHECK(sr_message(kf::merwe_scaled{.alpha = alpha}).find("alpha") != std::string::npos);
  }
  CHECK(ukf_message(kf::merwe_scaled{.beta = -1.0}).find("beta") != std::string::npos);
  CHECK(ukf_message(kf::merwe_scaled{.kappa = -3.0}).find("kappa") != std::string::npos);
  CHECK(ukf_message(kf::julier{-3.0}).find("kappa") != std::string::npos);
  CHECK(sr_message(kf::julier{-4.0}).find("kappa") != std::string::npos);
  // N + κ > 0 is checked in the filter's own dimension: κ = −2 is fine for N = 3.
  CHECK(ukf_message(kf::julier{-2.0}).empty());
  CHECK(ukf_message(kf::merwe_scaled{.alpha = 1e-3}).empty());
  // The shared construction checks.
  CHECK(invalid_argument_message([&] {
          kf::ukf f{process{}, x0, P0, kf::filter_options{.gate_probability = 1.5}};
        }).find("gate_probability") != std::string::npos);
  CHECK(invalid_argument_message([&] {
          kf::ukf f{process{}, kf::vector<3>{0, std::nan(""), 0}, P0};
        }).find("x0") != std::string::npos);
  CHECK(invalid_argument_message([&] {
          kf::sr_ukf f{process{}, x0, kf::matrix<3, 3>(-P0)};
        }).find("P0") != std::string::npos);
  CHECK(invalid_argument_message([&] {
          kf::sr_ukf f{process{}, x0, P0, kf::merwe_scaled{}, {}, kf::sr_update_form(7)};
        }).find("form") != std::string::npos);
}

TEST_CASE("class template argument deduction picks the scheme") {
  using process = linear_process<2>;
  const kf::vector<2> x0 = kf::vector<2>::Zero();
  const kf::matrix<2, 2> P0 = kf::matrix<2, 2>::Identity();
  static_assert(std::is_same_v<decltype(kf::ukf{process{}, x0, P0}), kf::ukf<process>>);
  static_assert(
      std::is_same_v<decltype(kf::ukf{process{}, x0, P0, kf::filter_options{}}), kf::ukf<process>>);
  static_assert(std::is_same_v<decltype(kf::ukf{process{}, x0, P0, kf::spherical_cubature{}}),
                               kf::ukf<process, kf::spherical_cubature>>);
  static_assert(
      std::is_same_v<decltype(kf::ukf{process{}, x0, P0, kf::julier{1.0}, kf::filter_options{}}),
                     kf::ukf<process, kf::julier>>);
  static_assert(std::is_same_v<decltype(kf::sr_ukf{process{}, x0, P0}), kf::sr_ukf<process>>);
  static_assert(std::is_same_v<decltype(kf::sr_ukf{process{}, x0, P0, kf::spherical_cubature{}}),
                               kf::sr_ukf<process, kf::spherical_cubature>>);
  static_assert(std::is_same_v<decltype(kf::sr_ukf{process{}, x0, P0, kf::filter_options{},
                                                   kf::sr_update_form::downdate}),
                               kf::sr_ukf<process>>);
  const kf::sr_ukf f{process{}, x0, P0, kf::merwe_scaled{}, {}, kf::sr_update_form::downdate};
  CHECK(f.update_form() == kf::sr_update_form::downdate);
}

// ---------------------------------------------------------------------------------------------
// The unscented transform of the polar-to-Cartesian map.

TEST_CASE(
    "unscented transform of polar to Cartesian: closed-form moments, better than linearised") {
  // r ~ N(r̄, σr²) and b ~ N(μ, σb²) independent; y = (r cos b, r sin b).
  // For b ~ N(μ, σ²): E[e^{i b}] = e^{i μ − σ²/2}, so E[cos b] = cos μ e^{−σ²/2},
  // E[sin b] = sin μ e^{−σ²/2}, and with 2b ~ N(2μ, 4σ²): E[cos 2b] = cos 2μ e^{−2σ²},
  // E[sin 2b] = sin 2μ e^{−2σ²}. Independence factors every moment into an r part and a b part:
  //   E[y₁] = r̄ cos μ e^{−σb²/2},   E[y₂] = r̄ sin μ e^{−σb²/2},
  //   E[y₁²] = (r̄² + σr²)(1 + cos 2μ e^{−2σb²})/2,   E[y₂²] = (r̄² + σr²)(1 − cos 2μ e^{−2σb²})/2,
  //   E[y₁ y₂] = (r̄² + σr²) sin 2μ e^{−2σb²}/2,
  // and the covariance is E[y yᵀ] − E[y] E[y]ᵀ.
  const double r_mean = 1.0;
  const double sigma_r = 0.02;
  const double mu = std::numbers::pi / 2;
  const double sigma_b = 15.0 * std::numbers::pi / 180;
  const double Er2 = r_mean * r_mean + sigma_r * sigma_r;
  const double e1 = std::exp(-sigma_b * sigma_b / 2);
  const double e2 = std::exp(-2 * sigma_b * sigma_b);
  const kf::vector<2> mean_true{r_mean * std::cos(mu) * e1, r_mean * std::sin(mu) * e1};
  kf::matrix<2, 2> cov_true;
  cov_true(0, 0) = Er2 * (1 + std::cos(2 * mu) * e2) / 2 - mean_true[0] * mean_true[0];
  cov_true(1, 1) = Er2 * (1 - std::cos(2 * mu) * e2) / 2 - mean_true[1] * mean_true[1];
  cov_true(0, 1) = Er2 * std::sin(2 * mu) * e2 / 2 - mean_true[0] * mean_true[1];
  cov_true(1, 0) = cov_true(0, 1);

  const auto g = [](const kf::vector<2>& p) {
    return kf::vector<2>{p[0] * std::cos(p[1]), p[0] * std::sin(p[1])};
  };
  const kf::vector<2> x{r_mean, mu};
  const kf::matrix<2, 2> L = kf::vector<2>{sigma_r, sigma_b}.asDiagonal();

  // Linearised: g(x̄) and J P Jᵀ.
  kf::matrix<2, 2> J;
  J << std::cos(mu), -r_mean * std::sin(mu), std::sin(mu), r_mean * std::cos(mu);
  const kf::vector<2> mean_lin = g(x);
  const kf::matrix<2, 2> cov_lin = J * L * L.transpose() * J.transpose();
  const double mean_err_lin = (mean_lin - mean_true).norm();
  const double cov_err_lin = relative_distance(cov_lin, cov_true);

  const auto transform = [&](const auto& w) {
    const auto chi = kf::sigma_points(w, x, L);
    kf::matrix<2, std::remove_cvref_t<decltype(w)>::count> Y;
    for (int i = 0; i < Y.cols(); ++i) Y.col(i) = g(chi.col(i));
    const kf::vector<2> mean = Y * w.Wm;
    const auto D = (Y.colwise() - mean).eval();
    const kf::matrix<2, 2> cov = D * w.Wc.asDiagonal() * D.transpose();
    return std::pair{mean, cov};
  };

  // The default scheme puts the bearing points at μ ± √2 σb with weight 1/4: Σ W δ⁴ = 2σb⁴
  // against the Gaussian's 3σb⁴, so the mean's first neglected term is σb⁴/24 of sin/cos's
  // Taylor series (≈ 2.0e-4), and the covariance's is of the same order relative to σb².
  const double mean_tol_default = 1.5 * std::pow(sigma_b, 4) / 24;
  // Its covariance: Var(y₁) = E[r²] E[sin² δb] with δb = b − μ, where the UT gives
  // sin²(√2 σb)/2 = σb² − (2/3)σb⁴ + … against (1 − e^{−2σb²})/2 = σb² − σb⁴ + …, an error of
  // σb⁴/3 per entry (Var(y₂) errs by the same order): ‖ΔC‖_F ≲ √2 σb⁴/3 ≈ 2.2e-3.
  const double cov_tol_default = 1.5 * std::sqrt(2.0) * std::pow(sigma_b, 4) / 3;
  // Julier's κ = 3 − N (here 1) matches the Gaussian's fourth moment: the mean's error is then
  // the sixth-order term (15 − 9) σb⁶/720 ≈ 2.7e-6.
  const double mean_tol_kurtosis = 1.5 * 6 * std::pow(sigma_b, 6) / 720;

  const auto [mean_ut, cov_ut] = transform(kf::merwe_scaled{}.weights<2>());
  const auto [mean_k, cov_k] = transform(kf::julier{1.0}.weights<2>());
  const double mean_err_ut = (mean_ut - mean_true).norm();
  const double cov_err_ut = relative_distance(cov_ut, cov_true);
  const double mean_err_k = (mean_k - mean_true).norm();
  const double cov_err_k = relative_distance(cov_k, cov_true);
  MESSAGE("polar: linearised mean error "
          << mean_err_lin << ", covariance " << cov_err_lin << " rel; merwe_scaled " << mean_err_ut
          << ", " << cov_err_ut << "; julier{1} " << mean_err_k << ", " << cov_err_k);
  CHECK(mean_err_ut <= mean_tol_default);
  CHECK((cov_ut - cov_true).norm() <= cov_tol_default);
  CHECK(mean_err_k <= mean_tol_kurtosis);
  CHECK(mean_err_ut < mean_err_lin / 100);
  CHECK(cov_err_ut < cov_err_lin);
  CHECK(cov_err_k < cov_err_lin);
}

// ---------------------------------------------------------------------------------------------
// Fresh sigma points at every update.

namespace {

template <class Filter>
void check_two_updates_equal_stacked(Filter first, Filter second) {
  constexpr int N = 4;
  kf::random_generator rng(77);
  linear_measurement<N, 2> m1;
  m1.Hm = kf::testing::random_matrix<2, N>(rng);
  m1.Rm = random_spd<2>(rng) * 0.3;
  linear_measurement<N, 1> m2;
  m2.Hm = kf::testing::random_matrix<1, N>(rng);
  m2.Rm(0, 0) = 0.2;
  linear_measurement<N, 3> stacked;
  stacked.Hm << m1.Hm, m2.Hm;
  stacked.Rm.setZero();
  stacked.Rm.template topLeftCorner<2, 2>() = m1.Rm;
  stacked.Rm(2, 2) = m2.Rm(0, 0);
  const kf::vector<2> z1{0.4, -1.1};
  const kf::vector<1> z2{0.7};
  const kf::vector<3> z{z1[0], z1[1], z2[0]};

  // A predict first, so that a filter reusing the predict step's sigma points would be caught.
  REQUIRE(first.predict(0.1));
  REQUIRE(second.predict(0.1));
  REQUIRE(first.update(m1, z1));
  REQUIRE(first.update(m2, z2));
  REQUIRE(second.update(stacked, z));
  CHECK(near(first.x(), second.x(), 0, one_step_rel_tol));
  CHECK(near(first.P(), second.P(), 0, one_step_rel_tol));
}

}  // namespace

TEST_CASE("two updates in a row equal one update with the stacked measurement") {
  constexpr int N = 4;
  kf::random_generator rng(5);
  linear_process<N> process;
  process.A = 0.9 * kf::matrix<N, N>::Identity() + 0.1 * kf::testing::random_matrix<N, N>(rng);
  process.Qd = 0.05 * random_spd<N>(rng);
  const kf::vector<N> x0 = kf::testing::random_matrix<N, 1>(rng);
  const kf::matrix<N, N> P0 = random_spd<N>(rng);
  SUBCASE("ukf") {
    check_two_updates_equal_stacked(kf::ukf{process, x0, P0}, kf::ukf{process, x0, P0});
  }
  SUBCASE("ukf, cubature") {
    const kf::ukf f{process, x0, P0, kf::spherical_cubature{}};
    check_two_updates_equal_stacked(f, f);
  }
  SUBCASE("sr_ukf, Joseph form") {
    check_two_updates_equal_stacked(kf::sr_ukf{process, x0, P0}, kf::sr_ukf{process, x0, P0});
  }
  SUBCASE("sr_ukf, downdate form") {
    const kf::sr_ukf f{process, x0, P0, kf::filter_options{}, kf::sr_update_form::downdate};
    check_two_updates_equal_stacked(f, f);
  }
}

// ---------------------------------------------------------------------------------------------
// Rank-one Cholesky update and downdate.

TEST_CASE("cholesky_update: update and downdate equal refactoring") {
  constexpr int N = 5;
  kf::random_generator rng(3);
  const kf::matrix<N, N> A = random_spd<N>(rng);
  const kf::vector<N> v = kf::testing::random_matrix<N, 1>(rng);
  const kf::matrix<N, N> L = A.llt().matrixL();
  const kf::matrix<N, N> L_plus_expected = kf::matrix<N, N>(A + v * v.transpose()).llt().matrixL();

  kf::matrix<N, N> L_plus = L;
  REQUIRE(kf::detail::cholesky_update(L_plus, v, 1.0));
  CHECK(near(L_plus, L_plus_expected, 0, cholupdate_rel_tol));
  CHECK(L_plus.isLowerTriangular(0.0));

  // Downdating by the same v returns to L.
  kf::matrix<N, N> L_back = L_plus;
  REQUIRE(kf::detail::cholesky_update(L_back, v, -1.0));
  CHECK(near(L_back, L, 0, cholupdate_rel_tol));

  // σ other than ±1 scales v vᵀ (Eigen's rankUpdate convention).
  kf::matrix<N, N> L_scaled = L;
  REQUIRE(kf::detail::cholesky_update(L_scaled, v, 0.3));
  const kf::matrix<N, N> L_scaled_expected =
      kf::matrix<N, N>(A + 0.3 * v * v.transpose()).llt().matrixL();
  CHECK(near(L_scaled, L_scaled_expected, 0, cholupdate_rel_tol));
  Eigen::LLT<kf::matrix<N, N>> eigen_llt(A);
  eigen_llt.rankUpdate(v, 0.3);
  CHECK(near(L_scaled, kf::matrix<N, N>(eigen_llt.matrixL()), 0, cholupdate_rel_tol));
}

TEST_CASE(
    "cholesky_update: a downdate that would make the factor indefinite leaves it bitwise "
    "unchanged") {
  constexpr int N = 5;
  kf::random_generator rng(4);
  const kf::matrix<N, N> A = random_spd<N>(rng);
  const kf::matrix<N, N> L = A.llt().matrixL();
  // L Lᵀ − v vᵀ = L (I − c cᵀ) Lᵀ for v = L c is indefinite iff ‖c‖ ≥ 1. With every cₖ = 0.6 the
  // first columns downdate fine (Σ_{j≤k} cⱼ² < 1 for k < 2) and the failure comes at column 2,
  // after columns 0 and 1 were rewritten in the working copy.
  const kf::vector<N> c = kf::vector<N>::Constant(0.6);
  const kf::vector<N> v = L * c;
  kf::matrix<N, N> L_try = L;
  CHECK_FALSE(kf::detail::cholesky_update(L_try, v, -1.0));
  CHECK(bitwise_equal(L_try, L));
  // Non-finite input fails too, and leaves the factor alone.
  kf::matrix<N, N> L_nan = L;
  CHECK_FALSE(kf::detail::cholesky_update(
      L_nan, kf::vector<N>(kf::vector<N>::Constant(std::nan(""))), 1.0));
  CHECK(bitwise_equal(L_nan, L));
}

// ---------------------------------------------------------------------------------------------
// sr_ukf against ukf, and on Dyer–McReynolds.

TEST_CASE("sr_ukf equals ukf (and the exact Kalman filter) on a random linear-Gaussian model") {
  constexpr int N = 4;
  constexpr int M = 2;
  const kf::testing::random_linear_system<N, M> sys(2024);
  kf::random_generator noise(99);
  const auto run = [&](auto ukf_filter, auto sr_filter) {
    kf::testing::exact_kalman_filter<N, M> exact{sys.x0, sys.P0};
    kf::vector<N> x_true = sys.x0;
    const kf::matrix<N, N> sqrt_Q = sys.process.Qd.llt().matrixL();
    const kf::matrix<M, M> sqrt_R = sys.measurement.Rm.llt().matrixL();
    for (int k = 0; k < 100; ++k) {
      x_true = sys.process.A * x_true + sqrt_Q * kf::testing::random_matrix<N, 1>(noise);
      const kf::vector<M> z =
          sys.measurement.Hm * x_true + sqrt_R * kf::testing::random_matrix<M, 1>(noise);
      REQUIRE(ukf_filter.predict(1.0));
      REQUIRE(sr_filter.predict(1.0));
      exact.predict(sys.process);
      const auto r1 = ukf_filter.update(sys.measurement, z);
      const auto r2 = sr_filter.update(sys.measurement, z);
      REQUIRE(r1);
      REQUIRE(r2);
      exact.update(sys.measurement, z);
      CHECK(near(r1.nis, r2.nis, 0, exact_rel_tol));
      CHECK(near(r1.innovation_covariance, r2.innovation_covariance, 0, exact_rel_tol));
    }
    CHECK(near(sr_filter.x(), ukf_filter.x(), 0, exact_rel_tol));
    CHECK(near(sr_filter.P(), ukf_filter.P(), 0, exact_rel_tol));
    CHECK(near(ukf_filter.x(), exact.x, 0, exact_rel_tol));
    CHECK(near(ukf_filter.P(), exact.P, 0, exact_rel_tol));
    const kf::matrix<N, N> S = sr_filter.sqrt_P();
    CHECK(S.isLowerTriangular(0.0));
    CHECK((S.diagonal().array() > 0).all());
  };
  SUBCASE("merwe_scaled, Joseph form") {
    run(kf::ukf{sys.process, sys.x0, sys.P0}, kf::sr_ukf{sys.process, sys.x0, sys.P0});
  }
  SUBCASE("merwe_scaled, downdate form") {
    run(kf::ukf{sys.process, sys.x0, sys.P0},
        kf::sr_ukf{sys.process, sys.x0, sys.P0, {}, kf::sr_update_form::downdate});
  }
  SUBCASE("merwe_scaled alpha = 0.1 (Wc0 < 0: the centre point downdates)") {
    const kf::merwe_scaled scheme{.alpha = 0.1};
    REQUIRE(scheme.weights<N>().Wc[0] < 0);
    run(kf::ukf{sys.process, sys.x0, sys.P0, scheme},
        kf::sr_ukf{sys.process, sys.x0, sys.P0, scheme});
  }
  SUBCASE("spherical_cubature") {
    run(kf::ukf{sys.process, sys.x0, sys.P0, kf::spherical_cubature{}},
        kf::sr_ukf{sys.process, sys.x0, sys.P0, kf::spherical_cubature{}});
  }
}

namespace {

/// The Dyer–McReynolds measurement: P0 = I₃, H = [[1, 1, 1], [1, 1, 1 + δ]], R = δ² I₂.
struct dyer_measurement {
  using state = kf::vector<3>;
  using measurement = kf::vector<2>;
  double delta;
  measurement h(const state& x) const {
    return {x[0] + x[1] + x[2], x[0] + x[1] + (1 + delta) * x[2]};
  }
  kf::matrix<2, 2> R(const state&) const { return delta * delta * kf::matrix<2, 2>::Identity(); }
};

/// P⁺ = I − Hᵀ (H Hᵀ + δ² I)⁻¹ H in closed form (simplified symbolically so that no term
/// cancels): with D = 2(δ² + δ + 4), P⁺₁₁ = P⁺₂₂ = (2δ² + 2δ + 5)/D, P⁺₁₂ = −3/D,
/// P⁺₁₃ = P⁺₂₃ = −(δ + 2)/D, P⁺₃₃ = (δ² + 4)/D.
kf::matrix<3, 3> dyer_posterior(double d) {
  const double D = 2 * (d * d + d + 4);
  const double a = (2 * d * d + 2 * d + 5) / D;
  const double b = -3 / D;
  const double c = -(d + 2) / D;
  const double e = (d * d + 4) / D;
  return kf::matrix<3, 3>{{a, b, c}, {b, a, c}, {c, c, e}};
}

}  // namespace

TEST_CASE(
    "sr_ukf on Dyer–McReynolds: the joint and Joseph forms stay exact to 1e-6 down to δ = 1e-9") {
  for (const auto form :
       {kf::sr_update_form::joint, kf::sr_update_form::joseph, kf::sr_update_form::downdate}) {
    const bool joseph = form != kf::sr_update_form::downdate;  // either array form
    for (int e = 1; e <= 12; ++e) {
      const double delta = std::pow(10.0, -e);
      CAPTURE(joseph);
      CAPTURE(delta);
      kf::sr_ukf filter{linear_process<3>{}, kf::vector<3>::Zero(), kf::matrix<3, 3>::Identity(),
                        kf::filter_options{}, form};
      const kf::matrix<3, 3> S_before = filter.sqrt_P();
      const dyer_measurement m{delta};
      const auto result = filter.update(m, m.h(kf::vector<3>{0.3, -0.2, 0.5}));
      const double error = relative_distance(filter.P(), dyer_posterior(delta));
      MESSAGE((form == kf::sr_update_form::joint ? "joint   "
               : joseph                          ? "joseph  "
                                                 : "downdate")
              << " δ = " << delta << ": " << kf::to_string(result.status)
              << ", relative error of P " << error);
      const kf::matrix<3, 3> S = filter.sqrt_P();
      CHECK(S.allFinite());
      CHECK(S.isLowerTriangular(0.0));
      CHECK((S.diagonal().array() > 0).all());
      if (result) {
        CHECK(error <= dyer_rel_tol);  // whatever is accepted is right
      } else {
        CHECK((result.status == kf::status::downdate_failed ||
               result.status == kf::status::ill_conditioned));
        CHECK(bitwise_equal(filter.sqrt_P(), S_before));
        CHECK(bitwise_equal(filter.x(), kf::vector<3>::Zero()));
      }
      if (joseph && delta >= 1e-9) CHECK(result);
    }
  }
  // Below δ ≈ 1e-10 the rounding of h at the sigma points exceeds the information of the update:
  // the guard (min_innovation_rcond) rejects it; turned off, the update goes through with a valid
  // factor and the accuracy that rounding leaves.
  kf::sr_ukf unguarded{linear_process<3>{}, kf::vector<3>::Zero(), kf::matrix<3, 3>::Identity(),
                       kf::filter_options{.min_innovation_rcond = 0.0}};
  const dyer_measurement m{1e-11};
  CHECK(unguarded.update(m, m.h(kf::vector<3>{0.3, -0.2, 0.5})));
  CHECK((unguarded.sqrt_P().diagonal().array() > 0).all());
}

TEST_CASE("sr_ukf: a failing downdate reports downdate_failed and leaves x and S bitwise alone") {
  // Dyer–McReynolds under the downdate form, δ from 1e-8 down (the information guard off, so that
  // the downdate is what decides): the posterior variance along (1, 1, 1) is ~δ², below ε of the
  // prior's, so removing K Syy column by column needs √(L_kk² − v_k²) of a difference lost to
  // rounding. Where exactly it first fails moves with the rounding of the factors (1e-8 or
  // 1e-9); that it fails in this range, and what it then leaves behind, does not.
  bool failed = false;
  for (const double delta : {1e-8, 1e-9, 1e-10, 1e-11, 1e-12}) {
    kf::sr_ukf filter{linear_process<3>{}, kf::vector<3>{0.1, 0.2, 0.3},
                      kf::matrix<3, 3>::Identity(), kf::filter_options{.min_innovation_rcond = 0.0},
                      kf::sr_update_form::downdate};
    const kf::vector<3> x_before = filter.x();
    const kf::matrix<3, 3> S_before = filter.sqrt_P();
    const dyer_measurement m{delta};
    const auto result = filter.update(m, kf::vector<2>{0.6, 0.6});
    if (result) continue;
    CAPTURE(delta);
    CHECK(result.status == kf::status::downdate_failed);
    CHECK(bitwise_equal(filter.x(), x_before));
    CHECK(bitwise_equal(filter.sqrt_P(), S_before));
    // The innovation part of the result was filled before the failure.
    CHECK(std::isfinite(result.nis));
    failed = true;
    break;
  }
  CHECK(failed);
}

// ---------------------------------------------------------------------------------------------
// States and measurements that wrap.

namespace {

double wrap(double a) { return std::remainder(a, 2 * std::numbers::pi); }

/// A heading θ that wraps at ±π, constant over time.
struct heading_process {
  using state = kf::vector<1>;
  state f(const state& x, double) const { return x; }
  kf::matrix<1, 1> Q(const state&, double) const { return kf::matrix<1, 1>{0.01 * 0.01}; }
  state boxplus(const state& x, const state& dx) const { return state{wrap(x[0] + dx[0])}; }
  state boxminus(const state& a, const state& b) const { return state{wrap(a[0] - b[0])}; }
};

struct heading_measurement {
  using state = kf::vector<1>;
  using measurement = kf::vector<1>;
  measurement h(const state& x) const { return x; }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>{0.1 * 0.1}; }
  measurement residual(const measurement& z, const measurement& zhat) const {
    return measurement{wrap(z[0] - zhat[0])};
  }
};

template <class Filter>
void check_heading_across_the_seam(Filter filter) {
  // Prior at π − 0.05 with σ = 0.1: sigma points straddle ±π. The measurement −π + 0.05 is
  // 0.1 away across the seam; with R = P the posterior is the midpoint, π (≡ −π).
  constexpr double seam_tol = 1e-12;  // one step of exact algebra on numbers of order π
  REQUIRE(filter.predict(1.0));
  const auto result = filter.update(heading_measurement{}, kf::vector<1>{-std::numbers::pi + 0.05});
  REQUIRE(result);
  CHECK(near(result.innovation[0], 0.1, seam_tol, 0));
  const double expected_var = 1.0 / (1.0 / (0.1 * 0.1 + 0.01 * 0.01) + 1.0 / (0.1 * 0.1));
  const double expected_x = wrap(
      std::numbers::pi - 0.05 + (0.1 * 0.1 + 0.01 * 0.01) / (0.1 * 0.1 + 0.01 * 0.01 + 0.01) * 0.1);
  CHECK(near(wrap(filter.x()[0] - expected_x), 0.0, seam_tol, 0));
  CHECK(near(filter.P()(0, 0), expected_var, 0, seam_tol));
}

}  // namespace

TEST_CASE("the unscented filters use the model's boxplus/boxminus and residual") {
  const kf::vector<1> x0{std::numbers::pi - 0.05};
  const kf::matrix<1, 1> P0{0.1 * 0.1};
  SUBCASE("ukf") { check_heading_across_the_seam(kf::ukf{heading_process{}, x0, P0}); }
  SUBCASE("sr_ukf") { check_heading_across_the_seam(kf::sr_ukf{heading_process{}, x0, P0}); }
  SUBCASE("sr_ukf, cubature") {
    check_heading_across_the_seam(kf::sr_ukf{heading_process{}, x0, P0, kf::spherical_cubature{}});
  }
}

// ---------------------------------------------------------------------------------------------
// Bad input and rejected steps.

TEST_CASE_TEMPLATE("the unscented filters reject bad input with x and P bitwise unchanged", Filter,
                   kf::ukf<linear_process<2>>, kf::sr_ukf<linear_process<2>>) {
  linear_process<2> process;
  Filter filter{process, kf::vector<2>{1, 2}, kf::matrix<2, 2>{{1.0, 0.2}, {0.2, 0.5}}};
  const kf::vector<2> x_before = filter.x();
  const kf::matrix<2, 2> P_before = filter.P();
  const auto unchanged = [&] {
    return bitwise_equal(filter.x(), x_before) && bitwise_equal(filter.P(), P_before);
  };
  CHECK(filter.predict(0.0).status == kf::status::invalid_time_step);
  CHECK(filter.predict(std::nan("")).status == kf::status::invalid_time_step);
  CHECK(unchanged());
  linear_measurement<2, 1> m;
  m.Hm << 1, 0;
  CHECK(filter.update(m, kf::vector<1>{std::nan("")}).status == kf::status::non_finite_input);
  CHECK(unchanged());
  m.Rm(0, 0) = -1;
  CHECK(filter.update(m, kf::vector<1>{0.5}).status == kf::status::not_positive_definite);
  CHECK(unchanged());
  m.Rm(0, 0) = 1;
  process.Qd(0, 0) = std::nan("");
  filter.model() = process;
  CHECK(filter.predict(1.0).status == kf::status::non_finite_model);
  CHECK(unchanged());
  process.Qd(0, 0) = -1;
  filter.model() = process;
  CHECK(filter.predict(1.0).status == kf::status::not_positive_definite);
  CHECK(unchanged());
}

TEST_CASE("float models run through the unscented filters") {
  // Single precision: ε ≈ 1.2e-7; one predict and update of a 3-state model.
  constexpr double float_rel_tol = 1e-5;
  linear_process<3, float> process;
  process.A(0, 1) = 0.1f;
  linear_measurement<3, 1, float> m;
  m.Hm << 1, 0, 0;
  const kf::vector<3, float> x0{0.1f, 0.2f, 0.3f};
  const kf::matrix<3, 3, float> P0 = kf::matrix<3, 3, float>::Identity();
  kf::ukf a{process, x0, P0};
  kf::sr_ukf b{process, x0, P0};
  kf::sr_ukf c{process, x0, P0, kf::filter_options{}, kf::sr_update_form::downdate};
  REQUIRE(a.predict(1.0f));
  REQUIRE(b.predict(1.0f));
  REQUIRE(c.predict(1.0f));
  REQUIRE(a.update(m, kf::vector<1, float>{0.5f}));
  REQUIRE(b.update(m, kf::vector<1, float>{0.5f}));
  REQUIRE(c.update(m, kf::vector<1, float>{0.5f}));
  CHECK(near(a.P().cast<double>(), b.P().cast<double>(), 0, float_rel_tol));
  CHECK(near(a.P().cast<double>(), c.P().cast<double>(), 0, float_rel_tol));
  CHECK(near(a.x().cast<double>(), b.x().cast<double>(), 0, float_rel_tol));
}

// A scheme whose non-centre covariance weights are negative: a valid unscented transform for the
// conventional UKF (its sums take any sign), but one whose square roots do not exist. kf::sr_ukf
// and its unscented RTS smoother share one implementation of the square-root sigma-point steps
// (kf/detail/sigma_square_root.hpp): the filter refuses the scheme at construction, naming it,
// so no smoother can be built over one it would have had to round to zero.
struct negative_outer_weights {
  template <int N>
  static constexpr int count = 2 * N + 1;
  void validate(int) const {}
  template <int N, class Scalar = double>
  kf::sigma_weights<N, 2 * N + 1, Scalar> weights() const {
    kf::sigma_weights<N, 2 * N + 1, Scalar> w;
    // Wm sums to 1 and 2 γ² Wcᵢ = 1 fails on purpose only in sign: Wcᵢ = −1/(2N), γ² = N.
    w.Wm.setConstant(Scalar(1) / Scalar(2 * N));
    w.Wm[0] = 0;
    w.Wc.setConstant(-Scalar(1) / Scalar(2 * N));
    w.Wc[0] = 2;
    w.gamma = std::sqrt(Scalar(N));
    return w;
  }
};

TEST_CASE("sr_ukf refuses a scheme with a negative non-centre covariance weight, naming it") {
  const linear_process<2> process;
  const kf::vector<2> x0 = kf::vector<2>::Zero();
  const kf::matrix<2, 2> P0 = kf::matrix<2, 2>::Identity();
  std::string message;
  try {
    kf::sr_ukf filter{process, x0, P0, negative_outer_weights{}};
  } catch (const std::invalid_argument& e) {
    message = e.what();
  }
  CHECK(message.starts_with("kf::sr_ukf: the scheme's covariance weights Wc must be non-negative"));
  // The conventional UKF takes it: its covariance sums need no square roots.
  CHECK_NOTHROW(kf::ukf{process, x0, P0, negative_outer_weights{}});
}
