// SPDX-License-Identifier: MIT
// States on manifolds: a quaternion AHRS (attitude and gyro bias, stored in 7 numbers, with a
// 6-dimensional error) written once as a kf model and run by all four filters. kf::ekf with
// automatic Jacobians is held to a multiplicative EKF written out by hand; all four are held to
// NEES consistency over Monte Carlo runs, to convergence from a 90° attitude error, and to a unit
// quaternion after a million predicts.
#include <Eigen/Eigenvalues>
#include <cmath>
#include <kf/consistency.hpp>
#include <kf/kf.hpp>
#include <kf/so3.hpp>
#include <numbers>
#include <vector>

#include "support/eigen_doctest.hpp"
#include "support/filter_variants.hpp"
#include "support/quaternion_ahrs.hpp"

using namespace kf::testing;

namespace {

// ---------------------------------------------------------------------------------------------
// The textbook multiplicative EKF for the same discrete model, with its error-state Jacobians
// derived on paper (Solà 2017, "Quaternion kinematics for the error-state Kalman filter", right
// perturbations). With φ = (ω̃ − b̂) dt:
//   δθ' = exp(−φ) δθ − J_r(φ) dt δb,  δb' = δb   ⇒ F = [R(φ)ᵀ  −J_r(φ) dt; 0  I];
//   h(q̂ ⊗ exp(δθ)) = exp(δθ)ᵀ R̂ᵀ v ≈ u + [u]× δθ with u = R̂ᵀ v   ⇒ H = [[u]×  0].
// The update injects the error (q ← q ⊗ exp(δθ), b ← b + δb) and keeps P: the reset's Jacobian
// is I to first order, which is also what kf's x ⊞ K y does.
struct textbook_mekf {
  quaternion q;
  kf::vector<3> b;
  kf::matrix<6, 6> P;

  void predict(const quaternion_ahrs& model, const kf::vector<3>& rate, double dt) {
    const kf::vector<3> turn = (rate - b) * dt;
    kf::matrix<6, 6> F = kf::matrix<6, 6>::Identity();
    F.topLeftCorner<3, 3>() = kf::so3::exp_matrix(turn).transpose();
    F.topRightCorner<3, 3>() = -kf::so3::right_jacobian(turn) * dt;
    q = kf::so3::normalized(kf::so3::multiply(q, kf::so3::exp(turn)));
    P = F * P * F.transpose() + model.Q(kf::vector<7>::Zero(), rate, dt);
  }

  void update(const body_vector& sensor, const kf::vector<3>& z) {
    const kf::vector<3> u = kf::so3::rotate(kf::so3::conjugate(q), sensor.world);
    kf::matrix<3, 6> H = kf::matrix<3, 6>::Zero();
    H.leftCols<3>() = kf::so3::hat(u);
    const kf::matrix<3, 3> R = sensor.R(kf::vector<7>::Zero());
    const kf::matrix<3, 3> S = H * P * H.transpose() + R;
    const kf::matrix<6, 3> K = P * H.transpose() * S.inverse();
    const kf::vector<6> d = K * (z - u);
    q = kf::so3::normalized(kf::so3::multiply(q, kf::so3::exp(kf::vector<3>(d.head<3>()))));
    b += d.tail<3>();
    const kf::matrix<6, 6> IKH = kf::matrix<6, 6>::Identity() - K * H;
    P = IKH * P * IKH.transpose() + K * R * K.transpose();
  }

  kf::vector<7> x() const {
    kf::vector<7> out;
    out << q, b;
    return out;
  }
};

// The sensors are read every tenth gyro sample (10 Hz against 100 Hz).
constexpr int steps_per_fix = 10;

kf::vector<7> start_state() {
  kf::vector<7> x;
  x << 1, 0, 0, 0, 0, 0, 0;
  return x;
}
kf::matrix<6, 6> start_covariance(double attitude_sigma) {
  kf::matrix<6, 6> P = kf::matrix<6, 6>::Zero();
  P.diagonal() << kf::vector<3>::Constant(attitude_sigma * attitude_sigma),
      kf::vector<3>::Constant(0.03 * 0.03);
  return P;
}

// The error of the attitude in radians, |q_true ⊟ q̂|.
double attitude_error(const kf::vector<7>& truth, const kf::vector<7>& estimate) {
  return kf::so3::boxminus(quaternion(truth.head<4>()), quaternion(estimate.head<4>())).norm();
}

}  // namespace

TEST_CASE("a model may declare a tangent smaller than its state: the filters' P is K × K") {
  static_assert(kf::declares_tangent<quaternion_ahrs>);
  static_assert(kf::tangent_dim<quaternion_ahrs> == 6 && kf::state_dim<quaternion_ahrs> == 7);
  static_assert(kf::has_differentiable_transition<quaternion_ahrs>);
  static_assert(kf::has_manifold_operations<quaternion_ahrs>);
  using P_ekf = kf::ekf<quaternion_ahrs>::covariance;
  using P_sr_ukf = kf::sr_ukf<quaternion_ahrs>::covariance;
  static_assert(P_ekf::RowsAtCompileTime == 6 && P_sr_ukf::ColsAtCompileTime == 6);
  static_assert(kf::ukf<quaternion_ahrs>::points == 13);  // 2K + 1 sigma points, not 2N + 1
}

TEST_CASE(
    "on the quaternion AHRS, kf::ekf with automatic Jacobians equals the textbook multiplicative "
    "EKF written by hand, state and covariance, over 1000 steps") {
  const quaternion_ahrs model;
  const kf::matrix<6, 6> P0 = start_covariance(0.2);
  kf::ekf filter{model, start_state(), P0};
  textbook_mekf hand{quaternion{1, 0, 0, 0}, kf::vector<3>::Zero(), P0};
  rotating_body body;
  // A 0.2 rad error about a tilted axis, so that every block of F and H is exercised.
  body.q = kf::so3::exp(kf::vector<3>{0.1, -0.15, 0.08});
  kf::random_generator rng(7);
  // Different but exact algebra for the same quantities (automatic against hand derivatives,
  // the shell's symmetrisation and the Joseph form in both): rounding only, growing like n·ε per
  // step. 1e-9 relative leaves three orders of magnitude over what was measured.
  constexpr double rel_tol = 1e-9;
  double worst = 0;
  for (int k = 1; k <= 1000; ++k) {
    const kf::vector<3> gyro = body.step(model, rng);
    REQUIRE(filter.predict(gyro, body.dt));
    hand.predict(model, gyro, body.dt);
    if (k % steps_per_fix == 0) {
      const kf::vector<3> a = body.sense(accelerometer, rng);
      const kf::vector<3> m = body.sense(magnetometer, rng);
      REQUIRE(filter.update(accelerometer, a));
      hand.update(accelerometer, a);
      REQUIRE(filter.update(magnetometer, m));
      hand.update(magnetometer, m);
    }
    CAPTURE(k);
    REQUIRE(near(filter.x(), hand.x(), 0, rel_tol));
    REQUIRE(near(filter.P(), hand.P, 0, rel_tol));
    worst = std::max(
        {worst, relative_distance(filter.x(), hand.x()), relative_distance(filter.P(), hand.P)});
  }
  MESSAGE("worst relative distance to the hand-written MEKF over 1000 steps: " << worst);
  CHECK(attitude_error(body.x(), filter.x()) < 0.02);  // it tracks: 1° after 10 s
}

namespace {

// One Monte Carlo run of a filter on the rotating body: the NEES at every fix.
template <class Filter>
std::vector<double> nees_run(std::uint64_t seed, int fixes) {
  const quaternion_ahrs model;
  kf::random_generator rng(seed);
  rotating_body body;
  // A consistency test holds a filter to its linear-Gaussian promise, so the prior is narrow
  // enough for first-order updates: from σ = 0.1 rad the first fix (posterior σ ≈ 0.005 rad)
  // carries a second-order error of θ²/2 ≈ 0.005 rad, as large as its own σ, and every variant's
  // NEES starts at 15 and takes seconds to recover. At 0.02 rad that error is 2·10⁻⁴ rad.
  // (Large initial errors are the business of the 90° test below.)
  const kf::matrix<6, 6> P0 = start_covariance(0.02);
  // The truth starts at a random draw from the filter's prior, so the NEES is χ²(6) from step 0.
  const kf::vector<6> e0 =
      P0.llt().matrixL() * kf::vector<6>{rng.normal(), rng.normal(), rng.normal(),
                                         rng.normal(), rng.normal(), rng.normal()};
  const kf::vector<7> truth0 = model.boxplus(start_state(), e0);
  body.q = truth0.head<4>();
  body.bias = truth0.tail<3>();
  Filter filter{model, start_state(), P0};
  std::vector<double> out;
  for (int fix = 0; fix < fixes; ++fix) {
    for (int k = 0; k < steps_per_fix; ++k) REQUIRE(filter.predict(body.step(model, rng), body.dt));
    REQUIRE(filter.update(accelerometer, body.sense(accelerometer, rng)));
    REQUIRE(filter.update(magnetometer, body.sense(magnetometer, rng)));
    out.push_back(kf::nees(filter, body.x()));  // (x_true ⊟ x̂)ᵀ P⁻¹ (x_true ⊟ x̂)
  }
  return out;
}

}  // namespace

TEST_CASE_TEMPLATE(
    "on the quaternion AHRS every variant is consistent: the NEES averaged over 100 Monte Carlo "
    "runs lies in its two-sided 95 % chi-square interval",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<quaternion_ahrs>;
  constexpr int runs = 100, fixes = 60;  // 6 s per run
  std::vector<std::vector<double>> per_run;
  for (int r = 0; r < runs; ++r) per_run.push_back(nees_run<filter_type>(1000 + r, fixes));
  const kf::averaged_statistic s = kf::average_over_runs(per_run, 6);
  MESSAGE("mean NEES " << s.overall_mean << " (6 expected); " << s.fraction_inside() * 100
                       << " % of the fixes inside [" << s.bounds.lower << ", " << s.bounds.upper
                       << "]");
  // The same seeds for every variant, so the runs are the same; at the last fix the average must
  // lie inside its 95 % interval, and over all fixes at least 90 % of them (the fixes' averages
  // are correlated, so the fraction may stray below 95 % by chance, not far).
  CHECK(s.average.back() >= s.bounds.lower);
  CHECK(s.average.back() <= s.bounds.upper);
  CHECK(s.fraction_inside() >= 0.9);
}

TEST_CASE(
    "on the quaternion AHRS the four variants agree: the square-root forms equal their "
    "covariance forms, and the unscented filters the linearising ones within a tenth of σ") {
  const quaternion_ahrs model;
  const kf::matrix<6, 6> P0 = start_covariance(0.1);
  kf::ekf ekf{model, start_state(), P0};
  kf::sr_ekf sr_ekf{model, start_state(), P0};
  kf::ukf ukf{model, start_state(), P0};
  kf::sr_ukf sr_ukf{model, start_state(), P0};
  rotating_body body;
  body.q = kf::so3::exp(kf::vector<3>{0.05, 0.08, -0.1});
  kf::random_generator rng(11);
  for (int k = 1; k <= 600; ++k) {
    const kf::vector<3> gyro = body.step(model, rng);
    REQUIRE(ekf.predict(gyro, body.dt));
    REQUIRE(sr_ekf.predict(gyro, body.dt));
    REQUIRE(ukf.predict(gyro, body.dt));
    REQUIRE(sr_ukf.predict(gyro, body.dt));
    if (k % steps_per_fix == 0) {
      for (const body_vector* sensor : {&accelerometer, &magnetometer}) {
        const kf::vector<3> z = body.sense(*sensor, rng);
        REQUIRE(ekf.update(*sensor, z));
        REQUIRE(sr_ekf.update(*sensor, z));
        REQUIRE(ukf.update(*sensor, z));
        REQUIRE(sr_ukf.update(*sensor, z));
      }
    }
  }
  // The same algebra in two factorisations: rounding only (as in filters_exact_test).
  CHECK(near(sr_ekf.x(), ekf.x(), 0, exact_kf_rel_tol));
  CHECK(near(sr_ekf.P(), ekf.P(), 0, exact_kf_rel_tol));
  CHECK(near(sr_ukf.x(), ukf.x(), 0, exact_kf_rel_tol));
  CHECK(near(sr_ukf.P(), ukf.P(), 0, exact_kf_rel_tol));
  // Linearisation against sigma points: they differ by second-order terms, which on 0.01 s steps
  // and 10 Hz fixes are small against the uncertainty itself.
  const kf::vector<6> d = ekf.model().boxminus(ukf.x(), ekf.x());
  const kf::vector<6> sigma = ekf.P().diagonal().cwiseSqrt();
  CAPTURE(d.transpose());
  CAPTURE(sigma.transpose());
  CHECK((d.cwiseAbs().array() <= 0.1 * sigma.array()).all());
  CHECK(near(ukf.P(), ekf.P(), 0, 0.05));  // the covariances within 5 %
}

TEST_CASE_TEMPLATE("the unscented filters converge from a 90° attitude error with a matching P0",
                   Variant, kf::testing::ukf_variant, kf::testing::sr_ukf_variant) {
  using filter_type = typename Variant::template filter<quaternion_ahrs>;
  const quaternion_ahrs model;
  rotating_body body;
  // 90° about a tilted axis. The matching P0 has σ = 90°/√3 per axis, so that the expected size
  // of the error, √(E|δθ|²), is 90°. (With σ = 90° per axis the default scheme's points, at
  // √6 σ = 220°, would fold over at 180°.)
  body.q =
      kf::so3::exp(kf::vector<3>(kf::vector<3>{1, -1, 0.5}.normalized() * std::numbers::pi / 2));
  filter_type filter{model, start_state(), start_covariance(std::numbers::pi / 2 / std::sqrt(3.0))};
  kf::random_generator rng(5);
  // The first fixes shrink σ to about a degree while the error is still tens of degrees (a
  // Gaussian update through a direction measurement cannot represent that posterior), and the
  // gyro bias absorbs part of the error; what remains is worked off over tens of seconds.
  for (int fix = 0; fix < 600; ++fix) {  // 60 s
    for (int k = 0; k < steps_per_fix; ++k) REQUIRE(filter.predict(body.step(model, rng), body.dt));
    REQUIRE(filter.update(accelerometer, body.sense(accelerometer, rng)));
    REQUIRE(filter.update(magnetometer, body.sense(magnetometer, rng)));
  }
  const double error = attitude_error(body.x(), filter.x());
  const double sigma = std::sqrt(filter.P().template topLeftCorner<3, 3>().trace());
  MESSAGE("attitude error after 60 s: " << error * 180 / std::numbers::pi << "°, σ "
                                        << sigma * 180 / std::numbers::pi << "°");
  CHECK(error < 3 * sigma);  // converged: consistent with its own covariance (a quarter degree)
}

TEST_CASE_TEMPLATE(
    "the quaternion stays a unit quaternion over a million predicts (10⁴ unoptimised)", Variant,
    KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<quaternion_ahrs>;
  const quaternion_ahrs model;
  filter_type filter{model, start_state(), start_covariance(0.1)};
  const kf::vector<3> gyro{0.7, -0.4, 1.1};  // rad/s: 10⁶ steps of 10 ms turn it ~ 2·10⁵ times
  // 10⁶ in the optimised builds (the README's ./scripts/test); the sanitizer and debug builds,
  // which run the same arithmetic 15 to 50 times slower, check memory over 10⁴.
#ifdef NDEBUG
  constexpr int predicts = 1'000'000;
#else
  constexpr int predicts = 10'000;
#endif
  for (int k = 0; k < predicts; ++k) {
    if (!filter.predict(gyro, 0.01)) FAIL("predict " << k << " refused");
    // P grows without updates: restart it every 1000 steps, keeping x (only the norm is tested).
    if (k % 1000 == 999)
      REQUIRE(filter.reset(filter.x(), start_covariance(0.1)) == kf::status::accepted);
  }
  MESSAGE(predicts << " predicts: |q| − 1 = " << filter.x().template head<4>().norm() - 1);
  CHECK(std::abs(filter.x().template head<4>().norm() - 1) <= 1e-12);
}

TEST_CASE_TEMPLATE(
    "on the quaternion AHRS the smoother improves on the filter: smoothed P ≤ filtered P at every "
    "step, and a smaller attitude error",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<quaternion_ahrs>;
  const quaternion_ahrs model;
  rotating_body body;
  body.q = kf::so3::exp(kf::vector<3>{0.03, -0.02, 0.04});
  kf::random_generator rng(17);
  kf::recorder<filter_type> recorded{filter_type{model, start_state(), start_covariance(0.05)}};
  std::vector<kf::vector<7>> truth{body.x()};
  for (int fix = 0; fix < 50; ++fix) {  // 5 s, one recorded step per gyro sample
    for (int k = 0; k < steps_per_fix; ++k) {
      REQUIRE(recorded.predict(body.step(model, rng), body.dt));
      truth.push_back(body.x());
    }
    REQUIRE(recorded.update(accelerometer, body.sense(accelerometer, rng)));
    REQUIRE(recorded.update(magnetometer, body.sense(magnetometer, rng)));
  }
  const auto smoothed = kf::smooth(recorded);
  REQUIRE(smoothed);
  REQUIRE(smoothed.estimates.size() == truth.size());
  // P_filtered − P_smoothed is positive semi-definite: its least eigenvalue is ≥ 0 up to the
  // rounding of two 6 × 6 covariances of size ~1e-4 (1e-12 absolute).
  double least = 1, filtered_sq = 0, smoothed_sq = 0;
  for (std::size_t k = 0; k < truth.size(); ++k) {
    const auto& f = recorded.pass().filtered(k);
    const auto& s = smoothed.estimates[k];
    const kf::matrix<6, 6> gain = f.P() - s.P();
    least = std::min(
        least, Eigen::SelfAdjointEigenSolver<kf::matrix<6, 6>>(gain).eigenvalues().minCoeff());
    filtered_sq += std::pow(attitude_error(truth[k], f.x()), 2);
    smoothed_sq += std::pow(attitude_error(truth[k], s.x()), 2);
  }
  MESSAGE("least eigenvalue of P_filtered − P_smoothed "
          << least << "; attitude RMS filtered " << std::sqrt(filtered_sq / truth.size())
          << " rad, smoothed " << std::sqrt(smoothed_sq / truth.size()));
  CHECK(least >= -1e-12);
  CHECK(smoothed_sq < filtered_sq);
}

TEST_CASE_TEMPLATE(
    "on the quaternion AHRS the fixed-lag smoother's estimate of step k − L is the full "
    "smoother's on the data up to step k",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<quaternion_ahrs>;
  const quaternion_ahrs model;
  constexpr std::size_t L = 15;  // 0.15 s: across a fix
  const filter_type start{model, start_state(), start_covariance(0.05)};
  kf::fixed_lag_smoother<filter_type, L> online{start};
  kf::recorder<filter_type> recorded{start};
  rotating_body body;
  kf::random_generator rng(29);
  for (int fix = 0; fix < 5; ++fix) {
    for (int k = 0; k < steps_per_fix; ++k) {
      const kf::vector<3> gyro = body.step(model, rng);
      REQUIRE(online.predict(gyro, body.dt));
      REQUIRE(recorded.predict(gyro, body.dt));
    }
    for (const body_vector* sensor : {&accelerometer, &magnetometer}) {
      const kf::vector<3> z = body.sense(*sensor, rng);
      REQUIRE(online.update(*sensor, z));
      REQUIRE(recorded.update(*sensor, z));
    }
  }
  const auto full = kf::smooth(recorded);
  REQUIRE(full);
  const auto lagged = online.lagged();
  REQUIRE(lagged);
  REQUIRE(lagged.step == online.newest() - L);
  // The same backward steps on the same estimates: equal to the last bit.
  CHECK(bitwise_equal(lagged.estimate.x(), full.estimates[lagged.step].x()));
  CHECK(bitwise_equal(lagged.estimate.stored(), full.estimates[lagged.step].stored()));
}

TEST_CASE_TEMPLATE(
    "the covariance-health guard bounds a manifold filter's variances in the tangent space",
    Variant, KF_ALL_VARIANTS) {
  using filter_type = typename Variant::template filter<quaternion_ahrs>;
  const quaternion_ahrs model;
  // A ceiling of (1°)² on each attitude error, below the prior's (0.1 rad)²: the guard must clamp
  // P (6 × 6, the tangent's) from the first step, and the filter go on tracking.
  kf::covariance_health<6> policy;
  const double ceiling = std::pow(std::numbers::pi / 180, 2);
  policy.variance_ceiling << ceiling, ceiling, ceiling, 1, 1, 1;
  kf::guarded_filter guarded{filter_type{model, start_state(), start_covariance(0.1)}, policy};
  rotating_body body;
  body.q = kf::so3::exp(kf::vector<3>{0.01, 0.01, -0.01});
  kf::random_generator rng(23);
  double worst_ratio = 0;
  for (int fix = 0; fix < 30; ++fix) {
    for (int k = 0; k < steps_per_fix; ++k) {
      REQUIRE(guarded.predict(body.step(model, rng), body.dt));
      worst_ratio =
          std::max(worst_ratio, guarded.P().diagonal().template head<3>().maxCoeff() / ceiling);
    }
    REQUIRE(guarded.update(accelerometer, body.sense(accelerometer, rng)));
    REQUIRE(guarded.update(magnetometer, body.sense(magnetometer, rng)));
  }
  CHECK(guarded.health().ceiling_corrections >= 1);
  CHECK(worst_ratio <= 1 + 1e-12);  // the clamp sets the variance to its bound, to rounding
  CHECK(std::abs(guarded.x().template head<4>().norm() - 1) <= 1e-12);
  CHECK(attitude_error(body.x(), guarded.x()) < 0.02);
}

// ---------------------------------------------------------------------------------------------
// Angles that wrap, declared: a planar robot whose heading crosses ±π every 12.6 s.

namespace {

// [x, y, heading]: two metres and an angle, stated once; ⊞ and ⊟ come from the pieces.
struct planar_robot : kf::manifold<kf::euclidean<2>, kf::angle> {
  struct input {
    double speed, yaw_rate;  // odometry, m/s and rad/s
  };
  template <class T>
  kf::vector<3, T> f(const kf::vector<3, T>& x, const input& u, double dt) const {
    using std::cos;
    using std::sin;
    return {x[0] + dt * u.speed * cos(x[2]), x[1] + dt * u.speed * sin(x[2]),
            kf::wrap_angle(T(x[2] + dt * u.yaw_rate))};
  }
  kf::matrix<3, 3> Q(const state&, const input&, double dt) const {
    return kf::vector<3>{0.02 * dt, 0.02 * dt, 1e-3 * dt}.asDiagonal();
  }
};

// The same robot written as a plain vector, as a newcomer would without the declaration.
struct planar_robot_as_vector {
  using state = kf::vector<3>;
  using input = planar_robot::input;
  template <class T>
  kf::vector<3, T> f(const kf::vector<3, T>& x, const input& u, double dt) const {
    return planar_robot{}.f(x, u, dt);
  }
  kf::matrix<3, 3> Q(const state& x, const input& u, double dt) const {
    return planar_robot{}.Q(x, u, dt);
  }
};

// A position fix and a compass: two metres and an angle, whose residual wraps.
struct position_and_compass : kf::measurement_space<kf::euclidean<2>, kf::angle> {
  using state = kf::vector<3>;
  template <class T>
  kf::vector<3, T> h(const kf::vector<3, T>& x) const {
    return x;
  }
  kf::matrix<3, 3> R(const state&) const {
    const double compass = 2.0 * std::numbers::pi / 180;
    return kf::vector<3>{0.25, 0.25, compass * compass}.asDiagonal();
  }
};
struct position_and_compass_as_vector {
  using state = kf::vector<3>;
  using measurement = kf::vector<3>;
  template <class T>
  kf::vector<3, T> h(const kf::vector<3, T>& x) const {
    return x;
  }
  kf::matrix<3, 3> R(const state& x) const { return position_and_compass{}.R(x); }
};

// The RMS heading error (degrees) of a filter over 60 s of driving in circles.
template <class Filter, class Sensor>
double heading_rms_degrees(const typename Filter::process_type& model, const Sensor& sensor) {
  const planar_robot robot;
  const planar_robot::input u{2.0, 0.5};
  const double dt = 0.1;
  kf::vector<3> truth{0, 0, 3.0};
  Filter filter{model, truth, kf::vector<3>{0.25, 0.25, 0.01}.asDiagonal().toDenseMatrix()};
  kf::random_generator rng(3);
  const kf::matrix<3, 3> sqrt_Q = robot.Q(truth, u, dt).llt().matrixL();
  const kf::matrix<3, 3> sqrt_R = position_and_compass{}.R(truth).llt().matrixL();
  double sum = 0;
  int crossings = 0;
  constexpr int steps = 600;
  for (int k = 0; k < steps; ++k) {
    const double before = truth[2];
    truth = robot.boxplus(
        robot.f(truth, u, dt),
        kf::vector<3>(sqrt_Q * kf::vector<3>{rng.normal(), rng.normal(), rng.normal()}));
    kf::vector<3> z = truth + sqrt_R * kf::vector<3>{rng.normal(), rng.normal(), rng.normal()};
    z[2] = kf::wrap_angle(z[2]);
    REQUIRE(filter.predict(u, dt));
    REQUIRE(filter.update(sensor, z));
    if (std::abs(truth[2] - before) > std::numbers::pi) ++crossings;  // wrapped at ±π
    const double e = kf::wrap_angle(filter.x()[2] - truth[2]) * 180 / std::numbers::pi;
    sum += e * e;
  }
  REQUIRE(crossings >= 4);  // the scenario crosses the seam: 30 rad of turning in 60 s
  return std::sqrt(sum / steps);
}

}  // namespace

TEST_CASE_TEMPLATE(
    "a heading declared as kf::angle wraps right in every variant; written as a plain vector, the "
    "EKFs' compass residual jumps by 360° at the seam",
    Variant, KF_ALL_VARIANTS) {
  using declared = typename Variant::template filter<planar_robot>;
  using as_vector = typename Variant::template filter<planar_robot_as_vector>;
  const double rms = heading_rms_degrees<declared>(planar_robot{}, position_and_compass{});
  MESSAGE("heading RMS, declared angle: " << rms << "°");
  // The compass alone is 2°; filtered with the odometry the error is about 1°.
  CHECK(rms < 1.5);
  const double rms_vector =
      heading_rms_degrees<as_vector>(planar_robot_as_vector{}, position_and_compass_as_vector{});
  MESSAGE("heading RMS, plain vector: " << rms_vector << "°");
  if constexpr (!kf::unscented_filter<as_vector>) {
    // The run crosses the seam, and without the declaration z − ẑ across it is 360° off. (The
    // unscented filters' plain-vector result depends on whether a crossing falls between a
    // fix's sigma points; on this run they came through, which the declaration does not leave
    // to chance.)
    CHECK(rms_vector > 10 * rms);
  }
}

TEST_CASE(
    "on the quaternion AHRS, the error budget run along kf::ekf's trajectory totals the EKF's P "
    "at every step, and its sources sum to it") {
  const quaternion_ahrs model;
  const kf::matrix<6, 6> P0 = start_covariance(0.2);
  kf::ekf filter{model, start_state(), P0};
  // The sources: P0 split into its attitude and bias blocks, the model's Q into its angle and
  // bias random walks, and the two sensors.
  kf::matrix<6, 6> attitude = kf::matrix<6, 6>::Zero(), bias = kf::matrix<6, 6>::Zero();
  attitude.topLeftCorner<3, 3>() = P0.topLeftCorner<3, 3>();
  bias.bottomRightCorner<3, 3>() = P0.bottomRightCorner<3, 3>();
  kf::error_budget<6> budget({{"initial attitude", attitude}, {"initial gyro bias", bias}});
  rotating_body body;
  body.q = kf::so3::exp(kf::vector<3>{0.1, -0.15, 0.08});
  kf::random_generator rng(11);
  // The budget's total and the EKF's P are the same recursion (F P Fᵀ + Q, then the Joseph form
  // with the optimal gain) from the same F, H and R, the budget linearising through the model's ⊞
  // at the EKF's prior x; they differ by rounding in the order of the products only. The same
  // 1e-9 relative as the hand-written MEKF above.
  constexpr double rel_tol = 1e-9;
  for (int k = 1; k <= 500; ++k) {
    const kf::vector<3> gyro = body.step(model, rng);
    const kf::matrix<6, 6> Q = model.Q(filter.x(), gyro, body.dt);
    kf::matrix<6, 6> angle_walk = kf::matrix<6, 6>::Zero(), bias_walk = kf::matrix<6, 6>::Zero();
    angle_walk.topLeftCorner<3, 3>() = Q.topLeftCorner<3, 3>();
    bias_walk.bottomRightCorner<3, 3>() = Q.bottomRightCorner<3, 3>();
    budget.predict(model, filter.x(), gyro, body.dt,
                   {{"angle random walk", angle_walk}, {"bias random walk", bias_walk}});
    REQUIRE(filter.predict(gyro, body.dt));
    if (k % steps_per_fix == 0) {
      (void)budget.update("accelerometer", model, accelerometer, filter.x());
      REQUIRE(filter.update(accelerometer, body.sense(accelerometer, rng)));
      (void)budget.update("magnetometer", model, magnetometer, filter.x());
      REQUIRE(filter.update(magnetometer, body.sense(magnetometer, rng)));
    }
    CAPTURE(k);
    REQUIRE(near(budget.total(), filter.P(), 0, rel_tol));
    REQUIRE(near(budget.sum_of_sources(), budget.total(), 0, rel_tol));
  }
  // Whose the attitude's uncertainty is after 5 s: every source present, the shares summing to 1.
  kf::matrix<3, 6> C = kf::matrix<3, 6>::Zero();
  C.leftCols<3>().setIdentity();
  const auto table = budget.table(C);
  REQUIRE(table.rows.size() == 6);
  for (int axis = 0; axis < 3; ++axis) {
    double share = 0;
    for (std::size_t r = 0; r < table.rows.size(); ++r) share += table.share(r, axis);
    CHECK(share == doctest::Approx(1).epsilon(1e-12));  // a sum of 6 ratios: rounding only
  }
}

TEST_CASE(
    "on the quaternion AHRS at rest and level, the accelerometer leaves the heading and the "
    "vertical gyro bias unobservable, and the magnetometer makes the error fully observable") {
  const quaternion_ahrs model;
  const kf::vector<7> level = start_state();  // identity attitude, no bias
  const kf::vector<3> no_rate = kf::vector<3>::Zero();
  kf::observability_window<6> accelerometer_only, both;
  for (int k = 0; k < 200; ++k) {  // 2 s at 100 Hz, a fix every tenth step
    if (k > 0) {
      accelerometer_only.propagate(model, level, no_rate, 0.01);
      both.propagate(model, level, no_rate, 0.01);
    }
    if (k % steps_per_fix == 0) {
      accelerometer_only.observe(model, accelerometer, level);
      both.observe(model, accelerometer, level);
      both.observe(model, magnetometer, level);
    }
  }
  // Gravity is seen through [u]× δθ with u vertical: δθ_z never shows; the bias enters through
  // δθ' = δθ − δb dt, so δb_x and δb_y show as a tilt drift and δb_z does not. The error is
  // (δθ, δb) in the body frame, which is the world frame at the identity attitude.
  const auto seen = accelerometer_only.analyse();
  CHECK(seen.rank == 4);
  const Eigen::Matrix<double, 6, Eigen::Dynamic> unseen = seen.unobservable_directions();
  REQUIRE(unseen.cols() == 2);
  for (int j = 0; j < 2; ++j) {
    CAPTURE(j);
    // Each unobservable direction lies in span{δθ_z, δb_z}: the rest of it is rounding.
    CHECK(std::hypot(unseen(2, j), unseen(5, j)) == doctest::Approx(1).epsilon(1e-12));
  }
  CHECK(both.analyse().full_rank());
}
