// SPDX-License-Identifier: MIT
// Every unscented update draws fresh sigma points: two updates in a row equal one update with the
// stacked measurement, in kf::ukf (both schemes) and kf::sr_ukf (both array forms).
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

using kf::testing::linear_measurement;
using kf::testing::linear_process;
using kf::testing::near;
using kf::testing::random_spd;

namespace {

// A single step computed two ways: no accumulation over steps.
constexpr double one_step_rel_tol = 1e-12;

}  // namespace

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
