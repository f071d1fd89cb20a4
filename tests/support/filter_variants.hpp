// SPDX-License-Identifier: MIT
// The four filter variants as type constructors, so that one TEST_CASE_TEMPLATE states a
// property of all of them, plus the README's quick-start models and the shared check that a
// variant reproduces the exact Kalman filter.
#pragma once

#include <algorithm>
#include <kf/kf.hpp>

#include "support/eigen_doctest.hpp"
#include "support/linear_models.hpp"

namespace kf::testing {

// The filter variants, as type constructors, so that one TEST_CASE_TEMPLATE covers them all.
struct ekf_variant {
  template <class Process>
  using filter = kf::ekf<Process>;
  static constexpr bool square_root = kf::filter_traits<filter<linear_process<1>>>::square_root;
};
struct ukf_variant {
  template <class Process>
  using filter = kf::ukf<Process>;
  static constexpr bool square_root = kf::filter_traits<filter<linear_process<1>>>::square_root;
};
struct sr_ekf_variant {
  template <class Process>
  using filter = kf::sr_ekf<Process>;
  static constexpr bool square_root = kf::filter_traits<filter<linear_process<1>>>::square_root;
};
struct sr_ukf_variant {
  template <class Process>
  using filter = kf::sr_ukf<Process>;
  static constexpr bool square_root = kf::filter_traits<filter<linear_process<1>>>::square_root;
};

// Tolerances, with their reasons.
// 100 predict/update cycles of different but exact algebra (Joseph vs standard form, sigma
// points vs Jacobians, QR vs products): rounding grows like n·ε·cond per step, ≈ 1e-13 here.
constexpr double exact_kf_rel_tol = 1e-9;
// The bound for the square-root forms on the Dyer–McReynolds problem.
constexpr double dyer_rel_tol = 1e-6;

template <int N, int M, class Variant>
void check_equals_exact_kalman_filter(std::uint64_t seed) {
  const kf::testing::random_linear_system<N, M> sys(seed);
  using filter_type = typename Variant::template filter<linear_process<N>>;
  filter_type filter{sys.process, sys.x0, sys.P0};
  kf::testing::exact_kalman_filter<N, M> exact{sys.x0, sys.P0};

  kf::random_generator rng(seed + 1);
  kf::vector<N> truth = sys.x0;
  double worst = 0;
  for (int k = 0; k < 100; ++k) {
    truth = sys.process.A * truth + sys.sqrt_Qd * kf::testing::random_matrix<N, 1>(rng);
    const kf::vector<M> z =
        sys.measurement.Hm * truth + sys.sqrt_Rm * kf::testing::random_matrix<M, 1>(rng);
    REQUIRE(filter.predict(1.0));
    exact.predict(sys.process);
    CHECK(near(filter.x(), exact.x, 0, exact_kf_rel_tol));
    CHECK(near(filter.P(), exact.P, 0, exact_kf_rel_tol));
    const auto result = filter.update(sys.measurement, z);
    REQUIRE(result);
    exact.update(sys.measurement, z);
    CAPTURE(k);
    REQUIRE(near(filter.x(), exact.x, 0, exact_kf_rel_tol));
    REQUIRE(near(filter.P(), exact.P, 0, exact_kf_rel_tol));
    worst = std::max(
        {worst, relative_distance(filter.x(), exact.x), relative_distance(filter.P(), exact.P)});
  }
  MESSAGE("N = " << N << ", M = " << M << ": worst relative distance to the exact KF " << worst);
}

// The README's quick-start models: f and h are templates, so the EKFs differentiate them.
struct constant_velocity {
  using state = kf::vector<2>;
  double q = 0.1;
  template <class T>
  kf::vector<2, T> f(const kf::vector<2, T>& x, double dt) const {
    return {x[0] + dt * x[1], x[1]};
  }
  kf::matrix<2, 2> Q(const state&, double dt) const {
    return q * kf::matrix<2, 2>{{dt * dt * dt / 3, dt * dt / 2}, {dt * dt / 2, dt}};
  }
};
struct position_fix {
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  template <class T>
  kf::vector<1, T> h(const kf::vector<2, T>& x) const {
    return kf::vector<1, T>{x[0]};
  }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>{{0.25}}; }
};

}  // namespace kf::testing

#define KF_ALL_VARIANTS                                                            \
  kf::testing::ekf_variant, kf::testing::ukf_variant, kf::testing::sr_ekf_variant, \
      kf::testing::sr_ukf_variant
