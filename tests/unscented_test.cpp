// SPDX-License-Identifier: MIT
// The unscented building blocks: the sigma-point schemes reproduce the mean and covariance they
// are drawn from, their weights are the documented ones, bad parameters are refused by name, the
// unscented transform beats linearisation on the polar map, and the rank-one Cholesky update is
// exact and fails cleanly.
// unscented_test is four translation units (unscented_test.cpp, unscented_stacked.cpp,
// unscented_sr_ukf.cpp, unscented_robustness.cpp), each instantiating the filters at few sizes:
// g++'s compile time grows faster than linearly with the Eigen types one unit instantiates
// (docs/building.md measures it).
#include <algorithm>
#include <array>
#include <cmath>
#include <kf/sigma_points.hpp>
#include <kf/simd.hpp>
#include <kf/sr_ukf.hpp>
#include <kf/ukf.hpp>
#include <limits>
#include <numbers>
#include <string>
#include <type_traits>

#include "support/eigen_doctest.hpp"
#include "support/linear_models.hpp"

using kf::testing::bitwise_equal;
using kf::testing::linear_process;
using kf::testing::near;
using kf::testing::random_spd;
using kf::testing::relative_distance;

namespace {

// Tolerances, with their reasons.
// Sums of at most 27 weighted O(1) terms reproducing x and P: a few ulps per term.
constexpr double moment_rel_tol = 1e-14;
constexpr double moment_abs_tol = 1e-14;
// A rank-one update against refactoring the updated matrix: both backward stable, κ(A) ≤ ~100.
constexpr double cholupdate_rel_tol = 1e-13;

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
// Sigma points evaluated together: f_batch and kf::in_lanes.

namespace {

// f_batch against f: the same operations, xsimd's sin and cos for libm's (each within an ulp or
// two of the exact value), over one step of a pendulum.
constexpr double batch_rel_tol = 1e-14;
// Two filter runs whose predicted points differ by that much: 40 steps of the unscented filters'
// well-conditioned algebra keep the difference within a few hundred ulps.
constexpr double batched_filter_rel_tol = 1e-12;

/// A pendulum whose length is a state: a template f with sin, cos and a division, so that every
/// lane does work a libm call would.
struct pendulum {
  using state = kf::vector<3>;  // angle, rate, length
  template <class T>
  kf::vector<3, T> f(const kf::vector<3, T>& x, double dt) const {
    using std::cos, std::sin;
    const T a = -9.81 * sin(x[0]) / x[2] - 0.1 * x[1] * cos(x[0]);
    return {x[0] + dt * x[1] + 0.5 * dt * dt * a, x[1] + dt * a, x[2]};
  }
  kf::matrix<3, 3> Q(const state&, double dt) const {
    return kf::vector<3>{1e-6, 1e-3, 1e-8}.asDiagonal() * dt;
  }
};

/// The same pendulum with f over all points at once, written by kf::in_lanes; it counts its
/// calls, so that the test sees the filters take it.
struct batched_pendulum : pendulum {
  int* calls = nullptr;
  template <int P>
  kf::matrix<3, P> f_batch(const kf::matrix<3, P>& points, double dt) const {
    ++*calls;
    return kf::in_lanes(points, [&](const auto& x) { return f(x, dt); });
  }
};

/// The angle, measured.
struct angle_sensor {
  using state = kf::vector<3>;
  using measurement = kf::vector<1>;
  measurement h(const state& x) const { return measurement{x[0]}; }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>::Constant(1e-4); }
};

/// in_lanes(points, f) column by column against f, for a column count C.
template <int C>
double in_lanes_error(std::uint64_t seed) {
  kf::random_generator rng(seed);
  kf::matrix<3, C> points = kf::testing::random_matrix<3, C>(rng);
  points.row(2).array() = points.row(2).array().abs() + 0.5;  // lengths away from zero
  const pendulum model;
  const kf::matrix<3, C> batched =
      kf::in_lanes(points, [&](const auto& x) { return model.f(x, 0.01); });
  double worst = 0;
  for (int i = 0; i < C; ++i) {
    const kf::vector<3> y = model.f(kf::vector<3>(points.col(i)), 0.01);
    worst = std::max(worst, relative_distance(kf::vector<3>(batched.col(i)), y));
  }
  return worst;
}

/// ukf or sr_ukf on the batched pendulum against the same filter on the scalar one: 40
/// predicts, a fix of the angle every fourth.
template <class ScalarFilter, class BatchedFilter>
void check_batched_filter_equals_scalar() {
  int calls = 0;
  batched_pendulum batched;
  batched.calls = &calls;
  const kf::vector<3> x0{0.3, 0.0, 1.2};
  const kf::matrix<3, 3> P0 = kf::vector<3>{0.01, 0.04, 0.001}.asDiagonal();
  ScalarFilter scalar_filter{pendulum{}, x0, P0};
  BatchedFilter batched_filter{batched, x0, P0};
  for (int k = 0; k < 40; ++k) {
    REQUIRE(scalar_filter.predict(0.05).status == kf::status::accepted);
    REQUIRE(batched_filter.predict(0.05).status == kf::status::accepted);
    if (k % 4 == 3) {
      const kf::vector<1> z{0.3 * std::cos(0.2 * k)};
      REQUIRE(scalar_filter.update(angle_sensor{}, z).status == kf::status::accepted);
      REQUIRE(batched_filter.update(angle_sensor{}, z).status == kf::status::accepted);
    }
  }
  CHECK(calls == 40);  // every predict took the batch, and only the predicts
  CHECK(relative_distance(batched_filter.x(), scalar_filter.x()) <= batched_filter_rel_tol);
  CHECK(relative_distance(batched_filter.P(), scalar_filter.P()) <= batched_filter_rel_tol);
  CHECK(relative_distance(scalar_filter.x(), x0) > 0.1);  // the run moved: the check is not idle
}

}  // namespace

TEST_CASE("kf::in_lanes is f at every column, whatever the batch width divides") {
  // 1 column (one partial batch), 7 (a model's 2N + 1 at N = 3), 8 and 16 (whole AVX-512
  // batches), 27 (the hydrofoil's points): the padding lanes are dropped.
  static_assert(kf::has_batched_transition<batched_pendulum, 7>);
  static_assert(!kf::has_batched_transition<pendulum, 7>);
  CHECK(in_lanes_error<1>(1) <= batch_rel_tol);
  CHECK(in_lanes_error<7>(2) <= batch_rel_tol);
  CHECK(in_lanes_error<8>(3) <= batch_rel_tol);
  CHECK(in_lanes_error<16>(4) <= batch_rel_tol);
  CHECK(in_lanes_error<27>(5) <= batch_rel_tol);
}

TEST_CASE("kf::clamp clamps every lane and leaves a NaN lane NaN, as std::clamp does") {
  using batch = kf::simd_batch<double>;
  constexpr int W = static_cast<int>(batch::size);
  std::array<double, W> in{}, out{};
  for (int j = 0; j < W; ++j) in[static_cast<std::size_t>(j)] = -2.0 + 0.75 * j;
  in[1] = std::numeric_limits<double>::quiet_NaN();
  kf::clamp(batch::load_unaligned(in.data()), -1.0, 1.0).store_unaligned(out.data());
  for (int j = 0; j < W; ++j) {
    CAPTURE(j);
    const double expected = std::clamp(in[static_cast<std::size_t>(j)], -1.0, 1.0);
    if (std::isnan(expected))
      CHECK(std::isnan(out[static_cast<std::size_t>(j)]));
    else
      CHECK(out[static_cast<std::size_t>(j)] == expected);
  }
}

TEST_CASE("ukf and sr_ukf take a model's f_batch, and give what f point by point gives") {
  check_batched_filter_equals_scalar<kf::ukf<pendulum>, kf::ukf<batched_pendulum>>();
  check_batched_filter_equals_scalar<kf::sr_ukf<pendulum>, kf::sr_ukf<batched_pendulum>>();
}

// ---------------------------------------------------------------------------------------------
// Fresh sigma points at every update.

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
