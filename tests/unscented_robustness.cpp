// SPDX-License-Identifier: MIT
// The unscented filters on bad input and in float: every rejected step leaves x and P bitwise
// unchanged, float models run and agree with double, and a scheme whose non-centre covariance
// weight is negative is refused by kf::sr_ukf, naming it.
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
using kf::testing::linear_measurement;
using kf::testing::linear_process;
using kf::testing::near;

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
