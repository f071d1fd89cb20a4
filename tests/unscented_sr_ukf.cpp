// SPDX-License-Identifier: MIT
// The square-root UKF equals the UKF and the exact Kalman filter on a random linear-Gaussian
// model, stays exact on Dyer–McReynolds in its array forms, leaves x and S bitwise alone when a
// downdate fails, and (with kf::ukf) uses the model's boxplus, boxminus and residual.
// unscented_test is four translation units (unscented_test.cpp, unscented_stacked.cpp,
// unscented_sr_ukf.cpp, unscented_robustness.cpp), each instantiating the filters at few sizes:
// g++'s compile time grows faster than linearly with the Eigen types one unit instantiates
// (docs/building.md measures it).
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

// Exact algebra computed two ways (QR vs products, sigma points vs the exact filter) over at most
// 100 steps: rounding of order n·ε·cond per step stays far below this.
constexpr double exact_rel_tol = 1e-9;
// The bound for the square-root forms on the Dyer–McReynolds problem.
constexpr double dyer_rel_tol = 1e-6;

}  // namespace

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
