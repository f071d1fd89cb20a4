// SPDX-License-Identifier: MIT
// No heap inside predict and update: Eigen's own allocations are trapped with
// EIGEN_RUNTIME_NO_MALLOC (its check is an eigen_assert, re-routed here so that it counts in
// Release builds too), and every other allocation by a counting global operator new.
// clang-format off: it must precede every Eigen include
#include "support/heap_accounting.hpp"
// clang-format on

#include <kf/kf.hpp>

#include "support/eigen_doctest.hpp"
#include "support/linear_models.hpp"
#include "support/quaternion_ahrs.hpp"

using kf::testing::heap_guard;
using kf::testing::operator_new_calls;

namespace {

// A 13-state nonlinear model of the hydrofoil's size, with a template f and h so the EKFs use
// automatic differentiation (the dual numbers must stay on the stack too).
struct rotating_13 {
  using state = kf::vector<13>;
  template <class T>
  kf::vector<13, T> f(const kf::vector<13, T>& x, double dt) const {
    using std::cos;
    using std::sin;
    kf::vector<13, T> y = x;
    for (int i = 0; i + 1 < 13; i += 2) {
      y[i] = cos(dt * x[12]) * x[i] - sin(dt * x[12]) * x[i + 1];
      y[i + 1] = sin(dt * x[12]) * x[i] + cos(dt * x[12]) * x[i + 1];
    }
    return y;
  }
  kf::matrix<13, 13> Q(const state&, double dt) const {
    return 1e-4 * dt * kf::matrix<13, 13>::Identity();
  }
};

struct five_components {
  using state = kf::vector<13>;
  using measurement = kf::vector<5>;
  template <class T>
  kf::vector<5, T> h(const kf::vector<13, T>& x) const {
    using std::atan2;
    return kf::vector<5, T>{x[3], x[5], x[6], x[7], atan2(x[8], T(1.0) + x[0] * x[0])};
  }
  kf::matrix<5, 5> R(const state&) const { return 0.01 * kf::matrix<5, 5>::Identity(); }
};

struct ekf_variant {
  template <class P>
  using filter = kf::ekf<P>;
};
struct ukf_variant {
  template <class P>
  using filter = kf::ukf<P>;
};
struct sr_ekf_variant {
  template <class P>
  using filter = kf::sr_ekf<P>;
};
struct sr_ukf_variant {
  template <class P>
  using filter = kf::sr_ukf<P>;
};

}  // namespace

TEST_CASE_TEMPLATE("predict and update of a 13-state filter never touch the heap", Variant,
                   ekf_variant, ukf_variant, sr_ekf_variant, sr_ukf_variant) {
  kf::vector<13> x0;
  for (int i = 0; i < 13; ++i) x0[i] = 0.1 * (i + 1);
  typename Variant::template filter<rotating_13> filter{rotating_13{}, x0,
                                                        kf::matrix<13, 13>::Identity()};
  SUBCASE("nonlinear model, automatic differentiation") {
    long allocations = 0;
    {
      const heap_guard guard;
      for (int k = 0; k < 100; ++k) {
        const bool predicted = static_cast<bool>(filter.predict(0.01));
        const bool updated = static_cast<bool>(
            filter.update(five_components{}, kf::vector<5>{0.4, 0.6, 0.7, 0.8, 0.5}));
        if (!predicted || !updated) break;
      }
      allocations = guard.allocations();
    }
    CHECK(allocations == 0);
  }
  SUBCASE("a rejected update does not allocate either") {
    long allocations = 0;
    {
      const heap_guard guard;
      const double nan = std::numeric_limits<double>::quiet_NaN();
      const auto result = filter.update(five_components{}, kf::vector<5>{nan, 0, 0, 0, 0});
      allocations = guard.allocations();
      CHECK_FALSE(result);
    }
    CHECK(allocations == 0);
  }
}

TEST_CASE_TEMPLATE(
    "predict and update of a manifold model (the quaternion AHRS: 7 stored, 6 in the tangent) "
    "never touch the heap",
    Variant, ekf_variant, ukf_variant, sr_ekf_variant, sr_ukf_variant) {
  using kf::testing::accelerometer;
  using kf::testing::magnetometer;
  kf::vector<7> x0;
  x0 << 1, 0, 0, 0, 0, 0, 0;
  kf::matrix<6, 6> P0 = 0.01 * kf::matrix<6, 6>::Identity();
  typename Variant::template filter<kf::testing::quaternion_ahrs> filter{
      kf::testing::quaternion_ahrs{}, x0, P0};
  const kf::vector<3> gyro{0.1, -0.2, 0.3};
  const kf::vector<3> down = accelerometer.h(x0), field = magnetometer.h(x0);
  long allocations = 0;
  int steps = 0;
  {
    const heap_guard guard;
    for (; steps < 100; ++steps) {
      const bool predicted = static_cast<bool>(filter.predict(gyro, 0.01));
      const bool updated = static_cast<bool>(filter.update(accelerometer, down)) &&
                           static_cast<bool>(filter.update(magnetometer, field));
      if (!predicted || !updated) break;
    }
    allocations = guard.allocations();
  }
  CHECK(steps == 100);  // every step accepted, so all of predict and update ran
  CHECK(allocations == 0);
}

TEST_CASE("the allocation counters see an allocation when there is one") {
  // The guard must be able to fail: a dynamic-size Eigen matrix inside it is caught.
  long allocations = 0;
  {
    const heap_guard guard;
    Eigen::MatrixXd m(20, 20);
    m.setZero();
    allocations = guard.allocations();
  }
  CHECK(allocations > 0);
}
