// SPDX-License-Identifier: MIT
// On linear-Gaussian systems every variant is the exact Kalman filter: random stable systems of
// sizes 1 and 2 (6 and 13 in their own files), the README's template models (automatic
// differentiation), and models with an input.
#include <cmath>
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
