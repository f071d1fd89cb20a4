// SPDX-License-Identifier: MIT
// Tests of the hydrofoil AHRS/INS (examples/hydrofoil) against its specification
// (docs/spec/hydrofoil-ahrs.md): the convention checks of A§1, the error model against finite
// differences and against the nonlinear algorithm in a turn, the filter's accuracy and
// consistency on the FAST scenario, the reproducibility of the seeded simulation, and the same
// system as one total-state kf model (kf_model/ins_model.hpp) run by kf's four filters.
#include <Eigen/Cholesky>
#include <Eigen/Geometry>
#include <Eigen/LU>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <limits>
#include <stdexcept>
#include <string>
#include <vector>

#include "hydrofoil/app/report.hpp"
#include "hydrofoil/article/article_filter.hpp"
#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/article/nominal.hpp"
#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/kf_model/measurements.hpp"
#include "hydrofoil/runs/article_run.hpp"
#include "hydrofoil/runs/budget.hpp"
#include "hydrofoil/runs/kf_run.hpp"
#include "hydrofoil/runs/names.hpp"
#include "hydrofoil/runs/run.hpp"
#include "hydrofoil/runs/run_filter.hpp"
#include "hydrofoil/sim/scenario.hpp"
#include "hydrofoil/sim/sensors.hpp"
#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/earth.hpp"
#include "hydrofoil/spec/frames.hpp"
#include "kf/autodiff.hpp"
#include "kf/detail/expm.hpp"
#include "kf/discretize.hpp"
#include "kf/ekf.hpp"
#include "kf/random.hpp"
#include "support/eigen_doctest.hpp"

using namespace hydrofoil;
using kf::testing::bitwise_equal;
using kf::testing::near;
using ix = error_model::index;

namespace {

// Tolerances, each with its reason.
constexpr double exact_tol = 1e-12;   // closed forms of a few flops on O(1..10) values
constexpr double fd_h = 1e-6;         // central-difference step of the angle derivatives [rad]
constexpr double fd_tol = 1e-8;       // central difference: O(h²) truncation + O(ε/h) rounding
constexpr double fd_time_h = 1e-4;    // time step of the scenario derivatives [s]
constexpr double fd_time_tol = 1e-6;  // O(h² |x'''|) with rates ≤ 1 rad/s, plus ε|x|/h
constexpr double linear_model_tol = 0.03;  // spec A§3: the coupled F matches the algorithm to 3 %

/// Times that cover idle, take-off, cruise, the three turns and landing of FAST.
const std::vector<double> sample_times{30.0, 75.0, 100.0, 200.0, 330.0, 600.0, 890.0, 1100.0};

/// Central difference of a scalar function.
template <class Function>
double derivative(Function f, double x, double h) {
  return (f(x + h) - f(x - h)) / (2 * h);
}

/// [omega ×] = Cᵀ dC/dt by central differences of the scenario's C(t).
vec3 body_rate_by_differences(const scenario& sc, double t) {
  auto Ct = [&](double s) {
    const kinematics k = sc.at(s);
    return C(k.K, k.psi, k.theta);
  };
  const mat3 dC = (Ct(t + fd_time_h) - Ct(t - fd_time_h)) / (2 * fd_time_h);
  const mat3 Omega = Ct(t).transpose() * dC;
  return vec3{Omega(2, 1), Omega(0, 2), Omega(1, 0)};
}

/// A linearization point from the truth of FAST at time t (rates, velocity, specific force).
linearization_point truth_point_at(double t) {
  const kinematics k = scenario::fast().at(t);
  return truth_point(derive_truth(k, phi0, lambda0));
}

/// Cruise epochs (120 s ≤ t ≤ 1080 s).
std::vector<epoch> cruise(const run_result& r) {
  std::vector<epoch> out;
  for (const epoch& e : r.epochs)
    if (e.t >= cruise_begin && e.t <= cruise_end) out.push_back(e);
  return out;
}

}  // namespace

// ---------------------------------------------------------------------------------------------
TEST_CASE("kf::random_generator is xoshiro256** seeded by splitmix64, pinned bit for bit") {
  std::uint64_t state = 0;
  CHECK(kf::detail::splitmix64(state) == 0xe220a8397b1dcdafULL);  // the reference first output

  kf::random_generator r(20240601);
  CHECK(r() == 0x59761096949c683dULL);
  CHECK(r() == 0x7e436068556fab29ULL);
  CHECK(r() == 0xe6a51fbfd60edd06ULL);

  // Golden normals: the polar method with kf's own logarithm gives these bits everywhere.
  kf::random_generator n(20240601);
  CHECK(n.normal() == -2.1880759546215613);
  CHECK(n.normal() == -0.09860897805850459);
  CHECK(n.normal() == 0.88516244450361847);
  CHECK(n.normal() == 0.16842962956374785);
}

TEST_CASE("kf's portable logarithm agrees with libm to a few ulp") {
  constexpr double log_tol = 4 * 2.220446049250313e-16;  // ≲ 2 ulp each of libm and ours
  kf::random_generator r(7);
  for (int i = 0; i < 2000; ++i) {
    const double x = std::ldexp(r.uniform() + 1e-300, static_cast<int>(r() % 200) - 100);
    CAPTURE(x);
    CHECK(near(kf::detail::portable_log(x), std::log(x), 0.0, log_tol));
  }
  CHECK(kf::detail::portable_log(1.0) == 0.0);
}

TEST_CASE("uniform() lies in the unit interval and normal() has zero mean and unit variance") {
  constexpr int draws = 200000;
  constexpr double moment_tol = 5.0 / 447.0;  // 5 sigma of a mean of 2e5 unit-variance draws
  kf::random_generator r(11);
  double mean = 0, var = 0, umin = 1, umax = 0;
  for (int i = 0; i < draws; ++i) {
    const double u = r.uniform();
    umin = std::min(umin, u);
    umax = std::max(umax, u);
    const double x = r.normal();
    mean += x;
    var += x * x;
  }
  mean /= draws;
  var = var / draws - mean * mean;
  CHECK(umin >= 0.0);
  CHECK(umax < 1.0);
  CHECK(std::abs(mean) < moment_tol);
  CHECK(std::abs(var - 1.0) < 2 * moment_tol);  // variance estimate: sigma sqrt(2/n)
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("B, D, E are the derivatives of C with respect to K, psi and theta (spec A§1)") {
  for (const double t : sample_times) {
    const kinematics k = scenario::fast().at(t);
    const mat3 dK = (C(k.K + fd_h, k.psi, k.theta) - C(k.K - fd_h, k.psi, k.theta)) / (2 * fd_h);
    const mat3 dpsi = (C(k.K, k.psi + fd_h, k.theta) - C(k.K, k.psi - fd_h, k.theta)) / (2 * fd_h);
    const mat3 dth = (C(k.K, k.psi, k.theta + fd_h) - C(k.K, k.psi, k.theta - fd_h)) / (2 * fd_h);
    CAPTURE(t);
    CHECK(near(B(k.K, k.psi, k.theta), dK, fd_tol, 0.0));
    CHECK(near(D(k.K, k.psi, k.theta), dpsi, fd_tol, 0.0));
    CHECK(near(E(k.K, k.psi, k.theta), dth, fd_tol, 0.0));
    const mat3 Cm = C(k.K, k.psi, k.theta);
    CHECK(near(Cm.transpose() * Cm, mat3::Identity(), exact_tol, 0.0));
    CHECK(near(Cm.determinant(), 1.0, exact_tol, 0.0));
  }
  // At K = psi = theta = 0 the body frame coincides with NhE; the semi-bound axes turn with K.
  CHECK(near(C(0, 0, 0), mat3::Identity(), 0.0, 0.0));
  CHECK(near(C(0.7, 0, 0).col(0), x_g(0.7), exact_tol, 0.0));
  CHECK(near(C(0.7, 0, 0).col(2), z_g(0.7), exact_tol, 0.0));
}

TEST_CASE("eq. (1): the z body rate from Cᵀ dC/dt is psi' cos theta + K' sin theta cos psi") {
  for (const double t : sample_times) {
    const kinematics k = scenario::fast().at(t);
    const vec3 omega = body_rate_by_differences(scenario::fast(), t);
    CAPTURE(t);
    const double wz = k.psi_dot * std::cos(k.theta) + k.K_dot * std::sin(k.theta) * std::cos(k.psi);
    const double wy = k.psi_dot * std::sin(k.theta) - k.K_dot * std::cos(k.psi) * std::cos(k.theta);
    CHECK(near(omega[2], wz, fd_time_tol, 0.0));
    CHECK(near(omega[1], wy, fd_time_tol, 0.0));
    // The simulated gyro adds z_b·(Omega_ie + omega_en) (spec A§5 item 6, B§4).
    const truth_sample s = derive_truth(k, phi0, lambda0);
    const double earth = s.C.col(2).dot(Omega_ie(phi0) + omega_en(k.v, phi0));
    CHECK(near(s.omega_z, wz + earth, exact_tol, 0.0));
  }
}

TEST_CASE("gravity seen by the accelerometers: W = Cᵀ g e_h, W_z = −g cos psi sin theta") {
  for (const double t : sample_times) {
    const kinematics k = scenario::fast().at(t);
    const vec3 W = C(k.K, k.psi, k.theta).transpose() * (g * e_h);
    CAPTURE(t);
    CHECK(near(W[0], g * std::sin(k.psi), exact_tol, 0.0));
    CHECK(near(W[1], g * std::cos(k.psi) * std::cos(k.theta), exact_tol, 0.0));
    CHECK(near(W[2], -g * std::cos(k.psi) * std::sin(k.theta), exact_tol, 0.0));
    // Complete z specific force of the CM without Earth terms (spec A§1 check 2).
    const vec3 f = C(k.K, k.psi, k.theta).transpose() * (k.v_dot + g * e_h);
    const double Wz = -(g + k.h.x_ddot) * std::cos(k.psi) * std::sin(k.theta) +
                      k.u * k.K_dot * std::cos(k.theta) +
                      k.u_dot * std::sin(k.psi) * std::sin(k.theta);
    CHECK(near(f[2], Wz, exact_tol, 0.0));
  }
}

TEST_CASE("eq. (5) equals (2 Omega_ie + omega_en) × v + g e_h in the right-handed NhE frame") {
  kf::random_generator r(5);
  for (int i = 0; i < 100; ++i) {
    const vec3 v{20 * r.normal(), 2 * r.normal(), 20 * r.normal()};
    const double phi = (r.uniform() - 0.5) * 160 * deg;
    const vec3 expected = (2 * Omega_ie(phi) + omega_en(v, phi)).cross(v) + g * e_h;
    CAPTURE(phi);
    CHECK(near(a_k(v, phi), expected, exact_tol, 0.0));
  }
}

TEST_CASE("the scenario's closed-form derivatives match finite differences (spec B§2)") {
  for (const scenario sc : {scenario::fast(), scenario::slow(), scenario::constant_speed(7.0)}) {
    for (const double t : sample_times) {
      const kinematics k = sc.at(t);
      auto at = [&](double s) { return sc.at(s); };
      CAPTURE(t);
      CHECK(near(k.K_dot, derivative([&](double s) { return at(s).K; }, t, fd_time_h), fd_time_tol,
                 0.0));
      CHECK(near(k.u_dot, derivative([&](double s) { return at(s).u; }, t, fd_time_h), fd_time_tol,
                 0.0));
      CHECK(near(k.psi_dot, derivative([&](double s) { return at(s).psi; }, t, fd_time_h),
                 fd_time_tol, 0.0));
      CHECK(near(k.h.x_dot, derivative([&](double s) { return at(s).h.x; }, t, fd_time_h),
                 fd_time_tol, 0.0));
      CHECK(near(k.h.x_ddot, derivative([&](double s) { return at(s).h.x_dot; }, t, fd_time_h),
                 fd_time_tol, 0.0));
      for (int i = 0; i < 3; ++i)
        CHECK(near(k.v_dot[i], derivative([&](double s) { return at(s).v[i]; }, t, fd_time_h),
                   fd_time_tol, 0.0));
    }
  }
  // Landmarks of FAST: 18 m/s cruise, 60° start heading, 90° after turn 1, 360° back after turn 3.
  const scenario fast = scenario::fast();
  CHECK(near(fast.u(600), 18.0, exact_tol, 0.0));
  CHECK(near(scenario::K(0), 60 * deg, exact_tol, 0.0));
  CHECK(near(scenario::K(400) - scenario::K(0), 90 * deg, exact_tol, 0.0));
  CHECK(near(scenario::K(1000) - scenario::K(700), 360 * deg, exact_tol, 0.0));
}

TEST_CASE("f22 and f23 are the partial derivatives of eq. (2) (spec A§1 check 4)") {
  const error_model model;
  for (const double t : sample_times) {
    const linearization_point p = truth_point_at(t);
    // eq. (2) with the body rate held at its value: psi' = omega/cos theta − K' tan theta cos psi.
    const double omega =
        p.psi_dot * std::cos(p.theta) + p.K_dot * std::sin(p.theta) * std::cos(p.psi);
    auto eq2 = [&](double psi, double theta) {
      return omega / std::cos(theta) - p.K_dot * std::tan(theta) * std::cos(psi);
    };
    const error_model::matrix F = model.F_article(p);
    CAPTURE(t);
    CHECK(near(F(ix::dpsi, ix::dpsi),
               derivative([&](double s) { return eq2(s, p.theta); }, p.psi, fd_h), fd_tol, 0.0));
    CHECK(near(F(ix::dpsi, ix::dtheta),
               derivative([&](double s) { return eq2(p.psi, s); }, p.theta, fd_h), fd_tol, 0.0));
  }
}

TEST_CASE("the roll coupling k is the gradient of the roll formula (spec A§3)") {
  const error_model model;
  for (const double t : sample_times) {
    const linearization_point p = truth_point_at(t);
    const double Wz = p.W[2];
    auto roll = [&](double K, double psi, const vec3& v) {
      return roll_formula(Wz, p.K_dot, v.dot(x_g(K)), p.theta, psi, 0.0);
    };
    const error_model::state k = model.k(p);
    CAPTURE(t);
    // theta_prev on the right side is held: the coupling is through v_xg, psi and K.
    const double cth = std::cos(roll(p.K, p.psi, p.v)), cprev = std::cos(p.theta);
    const double scale = cprev / cth;  // equals 1 on the truth (theta_prev = theta)
    const double dv = 1e-4;            // m/s
    CHECK(near(k[ix::dvN] * scale,
               (roll(p.K, p.psi, p.v + dv * e_x) - roll(p.K, p.psi, p.v - dv * e_x)) / (2 * dv),
               fd_tol, 1e-6));
    CHECK(near(k[ix::dvE] * scale,
               (roll(p.K, p.psi, p.v + dv * e_z) - roll(p.K, p.psi, p.v - dv * e_z)) / (2 * dv),
               fd_tol, 1e-6));
    CHECK(near(k[ix::dK] * scale,
               derivative([&](double s) { return roll(s, p.psi, p.v); }, p.K, fd_h), fd_tol, 1e-6));
  }
}

TEST_CASE("the AoA coefficients a and the log row H_log are the gradients of their formulas") {
  error_model model;
  model.F_variant = error_model::variant::literal;  // the uncoupled gradient of alpha itself
  for (const double t : {200.0, 330.0, 890.0}) {
    const linearization_point p = truth_point_at(t);
    auto alpha = [&](const error_model::state& x) {
      const vec3 v = p.v + x.segment<3>(ix::dvN);
      return angle_of_attack(C(p.K + x[ix::dK], p.psi + x[ix::dpsi], p.theta + x[ix::dtheta]), v);
    };
    auto log = [&](const error_model::state& x) {
      const vec3 v = p.v + x.segment<3>(ix::dvN);
      return C(p.K + x[ix::dK], p.psi + x[ix::dpsi], p.theta + x[ix::dtheta]).col(0).dot(v);
    };
    const error_model::state a = model.a(p);
    const kf::matrix<1, error_model::size> H = model.H_log(p);
    for (int i = ix::dK; i <= ix::dvE; ++i) {
      error_model::state e = error_model::state::Zero();
      e[i] = fd_h;
      CAPTURE(t);
      CAPTURE(i);
      CHECK(near(a[i], (alpha(e) - alpha(-e)) / (2 * fd_h), fd_tol, 1e-6));
      CHECK(near(H(0, i), (log(e) - log(-e)) / (2 * fd_h), 1e-6, 1e-7));  // log ~ 18 m/s
    }
  }
}

// ---------------------------------------------------------------------------------------------
TEST_CASE("expm and Van Loan are exact on a double integrator driven by white acceleration") {
  using M2 = kf::matrix<2, 2>;
  const M2 F{{0, 1}, {0, 0}};
  const kf::matrix<2, 1> G{{0}, {1}};
  const kf::matrix<1, 1> Qc{{0.3}};
  const double h = 0.1;
  const kf::discrete_model<2> d = kf::discretize_van_loan(F, G, Qc, h);
  CHECK(near(d.Phi, M2{{1, h}, {0, 1}}, exact_tol, 0.0));
  const M2 Qd_exact = 0.3 * M2{{h * h * h / 3, h * h / 2}, {h * h / 2, h}};
  CHECK(near(d.Qd, Qd_exact, exact_tol, 0.0));
  // A rotation generator: expm gives cos and sin (a case that needs scaling and squaring).
  const double a = 3.0;
  const M2 rot = kf::detail::expm(M2{{0, -a}, {a, 0}});
  CHECK(near(rot, M2{{std::cos(a), -std::sin(a)}, {std::sin(a), std::cos(a)}}, 1e-13, 0.0));
}

TEST_CASE(
    "the error model's Phi and Qd by kf::discretize_van_loan are Van Loan's formula, and Phi is "
    "the exponential of F dt") {
  constexpr double van_loan_tol = 1e-13;  // two roundings of a 26×26 Padé exponential, rel. to ‖·‖
  constexpr int n = error_model::size;
  const error_model model;
  for (const double t : {200.0, 890.0}) {
    const linearization_point p = truth_point_at(t);
    const error_model::matrix F = model.F(p);
    const error_model::noise_matrix G = model.G(p);
    const kf::discrete_model<n> d = kf::discretize_van_loan(F, G, model.Qc(), block_dt);
    kf::matrix<2 * n, 2 * n> M = kf::matrix<2 * n, 2 * n>::Zero();
    M.topLeftCorner<n, n>() = -F * block_dt;
    M.topRightCorner<n, n>() = G * model.Qc() * G.transpose() * block_dt;
    M.bottomRightCorner<n, n>() = F.transpose() * block_dt;
    const kf::matrix<2 * n, 2 * n> Ex = kf::detail::expm(M);
    const error_model::matrix Phi = Ex.bottomRightCorner<n, n>().transpose();
    const error_model::matrix Qd = Phi * Ex.topRightCorner<n, n>();
    CAPTURE(t);
    CHECK(near(d.Phi, Phi, 0.0, van_loan_tol));
    CHECK(near(d.Qd, Qd, 0.0, 1e3 * van_loan_tol));  // Qd: products of entries 1e-14..1
    CHECK(near(d.Phi, kf::detail::expm(error_model::matrix(F * block_dt)), 0.0, van_loan_tol));
  }
}

TEST_CASE("the sensor table reads the article as spec A§4 says (reading A by default)") {
  const sensor_table A = sensor_table::article();
  const sensor_table Bt = sensor_table::article(sensor_table::reading::B);
  constexpr double rel = 1e-12;                                   // unit conversions only
  CHECK(near(A.gyro.sample_sigma(), 30 * deg / hour, 0.0, rel));  // per-sample sigma, reading A
  CHECK(near(Bt.gyro.sample_sigma(), 3 * deg / hour, 0.0, rel));  // reading B: the table value
  CHECK(near(A.acc_x.sample_sigma(), 2e-3 * g, 0.0, rel));
  CHECK(near(A.acc_y.sample_sigma(), 5e-4 * g, 0.0, rel));
  CHECK(near(A.gyro.sqrt_Q, 1.6160e-8, 0.0, 1e-4));  // spec: 1.62e-8 rad/s/√s
  CHECK(A.gyro.run_to_run == Bt.gyro.run_to_run);
}

TEST_CASE("P0 carries the levelling correlations with the signs of spec A§3") {
  const error_model model;
  const error_model::matrix P = model.P0(3 * deg, 2 * deg, phi0);
  CHECK(P(ix::dpsi, ix::bWx) > 0);
  CHECK(P(ix::dtheta, ix::bWz) < 0);
  CHECK(P.llt().info() == Eigen::Success);
  CHECK(near(std::sqrt(P(ix::dK, ix::dK)), 1 * deg, exact_tol, 0.0));
  const error_model::matrix Pd = model.P0(3 * deg, 2 * deg, phi0, error_model::p0_mode::diag);
  CHECK(near(Pd, error_model::matrix(Pd.diagonal().asDiagonal()), 0.0, 0.0));
  CHECK(near(Pd.diagonal(), P.diagonal(), 0.0, 0.0));
}

// ---------------------------------------------------------------------------------------------
namespace {

/// A small initial error propagated through an interval of FAST twice, with perfect sensors:
/// as the difference of two nominal runs (nonlinear) and by the linear model x' = F x
/// (F of `variant` along the reference run, Phi = expm(F dt) per 100 Hz step).
struct propagated_error {
  error_model::state nonlinear, linear;
  double roll_nonlinear = 0, roll_linear = 0;
};

propagated_error propagate_small_error(error_model::variant variant, double t0, double t1) {
  truth_generator truth(scenario::fast());
  sensors perfect(sensor_table::perfect(), 1);
  while (truth.k() < std::lround(t0 / dt_imu)) truth.advance();
  const truth_sample& s0 = truth.sample();
  const initial_conditions ic{s0.kin.psi, s0.kin.v, s0.phi, s0.lambda, s0.kin.h.x};
  error_model::state x0 = error_model::state::Zero();
  x0[ix::dK] = 0.01 * deg;
  x0[ix::dpsi] = 0.002 * deg;
  x0[ix::dvN] = 0.005;
  x0[ix::dvE] = -0.004;
  initial_conditions ic2 = ic;
  ic2.psi += x0[ix::dpsi];
  ic2.v += x0.segment<3>(ix::dvN);
  corrections c2;
  c2.dK_acc = -x0[ix::dK];  // K = K_m − dK_acc

  const imu_sample m0 = perfect.measure(s0);
  nominal_algorithm ref(m0, ic), per(m0, ic2, c2);
  error_model model;
  model.table = sensor_table::perfect();
  model.F_variant = variant;
  error_model::state x = x0;
  while (truth.k() < std::lround(t1 / dt_imu)) {
    truth.advance();
    const imu_sample m = perfect.measure(truth.sample());
    ref.step(m);
    per.step(m);
    x = kf::detail::expm(error_model::matrix(model.F(ref.state().point()) * dt_imu)) * x;
  }
  const nominal_state &a = per.state(), &b = ref.state();
  propagated_error out;
  out.nonlinear = error_model::state::Zero();
  out.nonlinear << a.K - b.K, a.psi - b.psi, 0.0, a.v - b.v, a.phi - b.phi, a.h - b.h,
      a.lambda - b.lambda, 0, 0, 0, 0;
  out.linear = x;
  out.linear[ix::dtheta] = 0.0;  // x3 stays zero: the roll error here is all coupling, k·x
  out.roll_nonlinear = a.theta - b.theta;
  error_model coupled = model;
  coupled.F_variant = error_model::variant::coupled;
  out.roll_linear = coupled.k(ref.state().point()).dot(x);
  return out;
}

double relative_error(double linear, double nonlinear) {
  return std::abs(linear - nonlinear) / std::abs(nonlinear);
}

}  // namespace

TEST_CASE("in turn 1 the coupled F propagates a small error like the nonlinear algorithm, to 3 %") {
  // 290-370 s: 10 s of straight cruise, the 90° starboard turn (300-360 s), 10 s after it.
  // Trim and the horizontal channels are compared; the vertical channel differs by ~5 % because
  // the error model drops the Coriolis (Eötvös) terms of eq. (5) (spec A§5 item 5).
  const propagated_error e = propagate_small_error(error_model::variant::coupled, 290.0, 370.0);
  CAPTURE(e.linear.transpose());
  CAPTURE(e.nonlinear.transpose());
  CHECK(relative_error(e.linear[ix::dpsi], e.nonlinear[ix::dpsi]) < linear_model_tol);
  CHECK(relative_error(e.linear[ix::dvN], e.nonlinear[ix::dvN]) < linear_model_tol);
  CHECK(relative_error(e.linear[ix::dvE], e.nonlinear[ix::dvE]) < linear_model_tol);
  CHECK(relative_error(e.linear[ix::dphi], e.nonlinear[ix::dphi]) < linear_model_tol);
  CHECK(relative_error(e.linear[ix::dlambda], e.nonlinear[ix::dlambda]) < linear_model_tol);
  CHECK(near(e.linear[ix::dK], e.nonlinear[ix::dK], 1e-12, 0.0));  // heading error is constant
  CHECK(relative_error(e.roll_linear, e.roll_nonlinear) < linear_model_tol);  // k·x = roll error
}

TEST_CASE("in turn 1 the article-literal F misses the growth of the error (spec A§3)") {
  const propagated_error e = propagate_small_error(error_model::variant::literal, 290.0, 370.0);
  CAPTURE(e.linear.transpose());
  CAPTURE(e.nonlinear.transpose());
  // The literal model lacks dv'' = K'² dv; in a 90° turn it misses a factor of order exp(pi/2).
  const double miss = std::max(relative_error(e.linear[ix::dvN], e.nonlinear[ix::dvN]),
                               relative_error(e.linear[ix::dvE], e.nonlinear[ix::dvE]));
  CHECK(miss > 10 * linear_model_tol);
}

// ---------------------------------------------------------------------------------------------
namespace {

// Requirements of the article (spec Part B §6, A§5 item 15): 1 sigma.
constexpr double trim_requirement = 0.5 * deg;
constexpr double aoa_requirement = 0.5 * deg;
constexpr double height_requirement = 0.1;    // m
constexpr double consistency_sigmas = 4.0;    // |e| < 4 sigma ...
constexpr double consistent_fraction = 0.97;  // ... on most epochs (Gaussian: 99.99 %; margin
                                              // for the unmodelled white heading and roll noise)

double fraction_within(const std::vector<epoch>& es, double (*err)(const epoch&),
                       double (*sig)(const epoch&)) {
  int inside = 0;
  for (const epoch& e : es) inside += std::abs(err(e)) < consistency_sigmas * sig(e);
  return static_cast<double>(inside) / static_cast<double>(es.size());
}
double trim_error(const epoch& e) { return e.trim_est - e.trim_true; }
double trim_sigma(const epoch& e) { return e.trim_sigma; }
double aoa_error(const epoch& e) { return e.aoa_est - e.aoa_true; }
double aoa_sigma(const epoch& e) { return e.aoa_sigma; }
double height_error(const epoch& e) { return e.height_est - e.height_true; }
double height_sigma(const epoch& e) { return e.height_sigma; }

const run_result& fast_coupled() {
  static const run_result r = simulate(run_options{});
  return r;
}

}  // namespace

TEST_CASE("on FAST the coupled filter meets the trim, AoA and height requirements in cruise") {
  const std::vector<epoch> c = cruise(fast_coupled());
  REQUIRE(c.size() == 961);
  for (const epoch& e : c) {
    CAPTURE(e.t);
    CHECK(e.trim_sigma < trim_requirement);
    CHECK(e.aoa_sigma < aoa_requirement);
    CHECK(e.height_sigma < height_requirement);
    CHECK(std::abs(trim_error(e)) < trim_requirement);
    CHECK(std::abs(aoa_error(e)) < aoa_requirement);
  }
  CHECK(fraction_within(c, trim_error, trim_sigma) > consistent_fraction);
  CHECK(fraction_within(c, aoa_error, aoa_sigma) > consistent_fraction);
  CHECK(fraction_within(c, height_error, height_sigma) > consistent_fraction);
  // The height sigma is set by the pseudo-measurement (A§5 item 3): below one sigma_hm.
  CHECK(c.back().height_sigma < 0.2);
}

TEST_CASE("on FAST every sensor bias is observable: P_ii(1080 s)/P_ii(0) well below 1") {
  constexpr double observable_ratio = 0.05;  // sigma at least 4.5× below its run-to-run value
  const epoch end = cruise(fast_coupled()).back();
  for (const int i : {int(ix::bwz), int(ix::bWx), int(ix::bWy), int(ix::bWz)}) {
    CAPTURE(i);
    CHECK(end.var_ratio[i] < observable_ratio);
    CHECK(std::abs(end.error[i]) < consistency_sigmas * end.sigma[i]);
  }
}

TEST_CASE("in the 360° turn the article-literal F diverges while the coupled F does not") {
  run_options o;
  o.F_variant = error_model::variant::literal;
  o.t_end = 1000.0;
  const run_result literal = simulate(o);
  auto worst_trim_ratio = [](const run_result& r) {
    double worst = 0;
    for (const epoch& e : r.epochs)
      if (e.t >= 800 && e.t <= 1000)
        worst = std::max(worst, std::abs(trim_error(e)) / e.trim_sigma);
    return worst;
  };
  const double coupled_ratio = worst_trim_ratio(fast_coupled());
  const double literal_ratio = worst_trim_ratio(literal);
  CAPTURE(coupled_ratio);
  CAPTURE(literal_ratio);
  CHECK(coupled_ratio < consistency_sigmas);
  CHECK(literal_ratio > 10 * consistency_sigmas);
}

TEST_CASE("over several seeds the trim and AoA NEES in cruise lie between 0.6 and 1.5") {
  constexpr int seeds = 4;  // 4 × 961 correlated epochs; a full run costs ~1 s under ASan
  double nees_trim = 0, nees_aoa = 0;
  int n = 0;
  for (int s = 1; s <= seeds; ++s) {
    run_options o;
    o.seed = static_cast<std::uint64_t>(s);
    o.t_end = cruise_end;
    for (const epoch& e : cruise(simulate(o))) {
      nees_trim += std::pow(trim_error(e) / e.trim_sigma, 2);
      nees_aoa += std::pow(aoa_error(e) / e.aoa_sigma, 2);
      ++n;
    }
  }
  nees_trim /= n;
  nees_aoa /= n;
  CAPTURE(nees_trim);
  CAPTURE(nees_aoa);
  CHECK(nees_trim > 0.6);
  CHECK(nees_trim < 1.5);
  CHECK(nees_aoa > 0.6);
  CHECK(nees_aoa < 1.5);
}

TEST_CASE("the covariance along the truth does not depend on the seed, and is the EKF's") {
  constexpr double ekf_vs_truth = 0.05;  // the EKF's linearization point differs slightly
  run_options o;
  o.t_end = 300.0;
  o.linearize_on = run_options::linearization::truth;
  o.seed = 1;
  const run_result a = simulate(o);
  o.seed = 2;
  const run_result b = simulate(o);
  o.linearize_on = run_options::linearization::estimate;
  const run_result ekf = simulate(o);
  REQUIRE(a.epochs.size() == b.epochs.size());
  for (std::size_t i = 0; i < a.epochs.size(); ++i) {
    CAPTURE(a.epochs[i].t);
    CHECK(kf::testing::bitwise_equal(a.epochs[i].var_ratio, b.epochs[i].var_ratio));
    CHECK(near(ekf.epochs[i].trim_sigma, a.epochs[i].trim_sigma, 0.0, ekf_vs_truth));
    CHECK(near(ekf.epochs[i].height_sigma, a.epochs[i].height_sigma, 0.0, ekf_vs_truth));
  }
}

TEST_CASE("the same seed gives the same run bit for bit, another seed another run") {
  run_options o;
  o.t_end = 120.0;
  o.speed_log = true;
  const run_result a = simulate(o), b = simulate(o);
  o.seed = 2;
  const run_result c = simulate(o);
  REQUIRE(a.epochs.size() == 120);
  bool same = true, differs = false;
  for (std::size_t i = 0; i < a.epochs.size(); ++i) {
    const epoch &x = a.epochs[i], &y = b.epochs[i];
    same = same && kf::testing::bitwise_equal(x.error, y.error) &&
           kf::testing::bitwise_equal(x.sigma, y.sigma) &&
           kf::testing::bitwise_equal(x.bias_est, y.bias_est) && x.aoa_est == y.aoa_est;
    differs = differs || !kf::testing::bitwise_equal(x.error, c.epochs[i].error);
  }
  CHECK(same);
  CHECK(differs);
}

// ---------------------------------------------------------------------------------------------
// The same system as one nonlinear model in kf's model form (kf_model/ins_model.hpp): its f is the
// nominal algorithm, its AD Jacobian the coupled F, and kf's four filters run it like the
// article's.
namespace {

/// The total state of ins_model at a truth sample, with zero offsets and biases.
ins_model::state total_state(const truth_sample& s) {
  ins_model::state x = ins_model::state::Zero();
  x[ins_model::psi] = s.kin.psi;
  x.segment<3>(ins_model::vN) = s.kin.v;
  x[ins_model::phi] = s.phi;
  x[ins_model::h] = s.kin.h.x;
  x[ins_model::lambda] = s.lambda;
  return x;
}

/// Perfect sensors on FAST, advanced to time t.
struct perfect_run {
  truth_generator truth{scenario::fast()};
  sensors instruments{sensor_table::perfect(), 1};
  explicit perfect_run(double t) {
    while (truth.k() < std::lround(t / dt_imu)) truth.advance();
  }
  imu_sample next() {
    truth.advance();
    return instruments.measure(truth.sample());
  }
};

/// S = diag(error_signs()): the article's error state is S (x̂ − x) of the total state.
error_model::matrix signs() { return ins_model::error_signs().asDiagonal(); }

}  // namespace

TEST_CASE("ins_model's f is the nominal algorithm of spec A§2: it follows it through turn 1") {
  // 290-370 s with perfect sensors, f in 0.1 s blocks against nominal_algorithm at 100 Hz. They
  // differ only in where the first trapezoid of a block takes its derivatives: f takes them
  // from its own state (psi' at psi, not at the predicted psi_p; a^k at v_{k-1}, not v_{k-2}),
  // O(dt² psi'') per block, amplified by the turn's positive feedback (about e^(pi/2)).
  constexpr double trim_tol = 1e-7;      // rad (measured 1e-8)
  constexpr double velocity_tol = 2e-5;  // m/s (measured 4e-6)
  perfect_run run(290.0);
  const truth_sample& s0 = run.truth.sample();
  const initial_conditions ic{s0.kin.psi, s0.kin.v, s0.phi, s0.lambda, s0.kin.h.x};
  const imu_sample m0 = run.instruments.measure(s0);
  nominal_algorithm nav(m0, ic);
  ins_model model;
  model.table = sensor_table::perfect();
  ins_model::state x = total_state(s0);
  imu_block block;
  block.previous = m0;
  double worst_trim = 0, worst_velocity = 0, nominal_vs_truth = 0;
  while (run.truth.k() < std::lround(370.0 / dt_imu)) {
    const imu_sample m = run.next();
    nav.step(m);
    block.push(m);
    if (block.count < steps_per_block) continue;
    x = model.f(x, block, block.count * dt_imu);
    block = block.next();
    worst_trim = std::max(worst_trim, std::abs(x[ins_model::psi] - nav.state().psi));
    worst_velocity = std::max(worst_velocity,
                              (x.segment<3>(ins_model::vN) - nav.state().v).cwiseAbs().maxCoeff());
    nominal_vs_truth =
        std::max(nominal_vs_truth, std::abs(nav.state().psi - run.truth.sample().kin.psi));
  }
  CAPTURE(worst_trim);
  CAPTURE(worst_velocity);
  CHECK(worst_trim < trim_tol);
  CHECK(worst_velocity < velocity_tol);
  CHECK(nominal_vs_truth > 100 * trim_tol);  // the algorithm's own error: the check is not idle
}

TEST_CASE("ins_model's f_batch is f at every sigma point, through turn 1") {
  // The unscented filters evaluate f_batch: the same f on SIMD batches (kf/simd.hpp), xsimd's
  // sin, cos and asin for libm's. Both are faithfully rounded (within an ulp or two), and f's
  // 10 steps of about 60 operations each amplify that by little: the 1e-14 relative bound
  // (measured 6e-17 with AVX-512, 0 with SSE2). The points are the merwe-scaled sigma points of
  // P0 around the state, 290-330 s with perfect sensors in 0.1 s blocks, f's state carried on.
  constexpr double tol = 1e-14;
  constexpr int points = 2 * ins_model::size + 1;
  perfect_run run(290.0);
  const truth_sample& s0 = run.truth.sample();
  const imu_sample m0 = run.instruments.measure(s0);
  ins_model model;
  ins_model::state x = total_state(s0);
  const Eigen::LLT<ins_model::covariance> llt(model.P0(x, m0));
  REQUIRE(llt.info() == Eigen::Success);
  const ins_model::covariance L = llt.matrixL();
  imu_block block;
  block.previous = m0;
  double worst = 0;
  int blocks = 0;
  while (run.truth.k() < std::lround(330.0 / dt_imu)) {
    block.push(run.next());
    if (block.count < steps_per_block) continue;
    kf::matrix<ins_model::size, points> chi;
    chi.col(0) = x;
    for (int i = 0; i < ins_model::size; ++i) {
      chi.col(1 + i) = x + std::sqrt(double(ins_model::size)) * L.col(i);
      chi.col(1 + ins_model::size + i) = x - std::sqrt(double(ins_model::size)) * L.col(i);
    }
    const double dt = block.count * dt_imu;
    const kf::matrix<ins_model::size, points> X = model.f_batch(chi, block, dt);
    for (int i = 0; i < points; ++i) {
      const ins_model::state fi = model.f(ins_model::state(chi.col(i)), block, dt);
      for (int r = 0; r < ins_model::size; ++r)
        worst = std::max(worst, std::abs(X(r, i) - fi[r]) / std::max(1.0, std::abs(fi[r])));
    }
    x = model.f(x, block, dt);
    block = block.next();
    ++blocks;
  }
  CAPTURE(worst);
  CHECK(blocks == 400);
  CHECK(worst <= tol);
}

TEST_CASE("the AD Jacobian of f is the coupled F: the roll coupling appears by itself") {
  // One 100 Hz step of f at points of FAST (straight, turns 1, 2, 3) with perfect sensors. In the
  // article's signs, J = S (∂f/∂x) S is compared with expm(F dt), F the mean of the error model's
  // F at the step's two ends (the trapezoid's F). Their difference is O(dt²) and has two sources
  // the error model leaves out on purpose: the Eötvös/Coriolis terms of eq. (5) (A§5 item 5),
  // 2 Omega |v| dt ≤ 2.6e-5, and the one-step lag of the velocity in the roll formula (the
  // algorithm takes v_{k-1}), which drops the dt²/2 F_vv F_vpsi term, |K'| g dt²/2 ≤ 3.4e-5.
  const double dt = dt_imu;
  ins_model model;
  model.table = sensor_table::perfect();
  error_model coupled, literal;
  coupled.table = literal.table = sensor_table::perfect();
  literal.F_variant = error_model::variant::literal;
  for (const double t : {200.0, 330.0, 600.0, 890.0}) {
    perfect_run run(t);
    const ins_model::state x = total_state(run.truth.sample());
    imu_block block;
    block.previous = run.instruments.measure(run.truth.sample());
    block.push(run.next());
    const auto r = kf::jacobian([&](const auto& xd) { return model.f(xd, block, dt); }, x);
    const error_model::matrix J = signs() * r.J * signs();
    const linearization_point p0 = model.point(x, block.previous);
    const linearization_point p1 = model.point(r.value, block.last());
    const error_model::matrix Fc = 0.5 * (coupled.F(p0) + coupled.F(p1));
    const error_model::matrix Fl = 0.5 * (literal.F(p0) + literal.F(p1));
    const double tol = 2 * Omega_earth * p0.v.norm() * dt + std::abs(p0.K_dot) * g * dt * dt / 2 +
                       1e-6;  // + F's variation over the step
    const error_model::matrix to_coupled = J - kf::detail::expm(error_model::matrix(Fc * dt));
    const error_model::matrix to_literal = J - kf::detail::expm(error_model::matrix(Fl * dt));
    // Where the two Fs differ: the column F[:, dtheta] times kᵀ (rows dpsi and dv, columns dK,
    // dpsi, dv_N, dv_E).
    const error_model::matrix coupling = (Fc - Fl) * dt;
    double outside = 0, inside = 0;
    for (int i = 0; i < error_model::size; ++i)
      for (int j = 0; j < error_model::size; ++j) {
        if (coupling(i, j) == 0.0)
          outside = std::max(outside, std::abs(to_literal(i, j)));
        else
          inside = std::max(inside, std::abs(to_literal(i, j)));
      }
    CAPTURE(t);
    CAPTURE(tol);
    CAPTURE(to_coupled.cwiseAbs().maxCoeff());
    CAPTURE(inside);
    CAPTURE(coupling.cwiseAbs().maxCoeff());
    CHECK(to_coupled.cwiseAbs().maxCoeff() < tol);  // J is the coupled F, to the discretisation
    CHECK(outside < tol);                           // and differs from the literal F only ...
    if (std::abs(p0.K_dot) > 1 * deg) {
      CHECK(inside > 5 * tol);  // ... in the roll-coupling terms, which a turn makes large
      CHECK(near(to_literal.cwiseAbs().maxCoeff(), coupling.cwiseAbs().maxCoeff(), 0.0, 0.1));
    }
  }
}

TEST_CASE("ins_model_analytic's F, Q and joint linearize are the error model's, written out") {
  // F_from writes out S (I + F_c dt) S of error_model::F (coupled) and Q_from writes out
  // G Qc Gᵀ dt of error_model::G: the same numbers in another order, so they agree to rounding
  // (1e-14 relative to the largest entry: a few hundred ulp of sums of ~10 terms). linearize is
  // bit-identical to f, F and Q called one by one (the same code from the same block start).
  constexpr double rounding = 1e-14;
  const double dt = dt_imu;
  ins_model_analytic model;
  error_model e;
  for (const double t : {200.0, 330.0, 600.0}) {
    truth_generator truth{scenario::fast()};
    sensors instruments{sensor_table::article(), 3};
    while (truth.k() < std::lround(t / dt_imu)) truth.advance();
    ins_model::state x = total_state(truth.sample());
    x[ins_model::dK_acc] = 0.3 * deg;  // offsets and biases away from 0: every f_ij is exercised
    x[ins_model::dth_acc] = -0.2 * deg;
    x.tail<4>() << 1e-4, 0.02, -0.03, 0.01;
    imu_block block;
    block.previous = instruments.measure(truth.sample());
    truth.advance();
    block.push(instruments.measure(truth.sample()));
    const linearization_point p = model.point(x, block.previous);
    const error_model::matrix F_expected =
        error_model::matrix::Identity() + signs() * e.F(p) * dt * signs();
    const error_model::noise_matrix G = e.G(p);
    const error_model::matrix Q_expected = G * e.Qc() * G.transpose() * dt;
    const error_model::matrix F = model.F(x, block, dt);
    const error_model::matrix Q = model.Q(x, block, dt);
    CAPTURE(t);
    CHECK(near(F, F_expected, rounding * F_expected.cwiseAbs().maxCoeff(), 0.0));
    CHECK(near(Q, Q_expected, rounding * Q_expected.cwiseAbs().maxCoeff(), 0.0));
    const kf::transition<ins_model::size> joint = model.linearize(x, block, dt);
    CHECK(bitwise_equal(joint.x, model.f(x, block, dt)));
    CHECK(bitwise_equal(joint.F, F));
    CHECK(bitwise_equal(joint.Q, Q));
  }
}

TEST_CASE("the AD gradients of the speed log, the AoA and the roll are the spec's H_log, a and k") {
  // Same formulas over duals as error_model writes them by hand: equal to rounding. The speed log
  // has no roll coupling (body x does not depend on roll: E e_x = 0); the AoA and roll have.
  constexpr double ad_tol = 1e-9;  // the roll's theta_prev held at the fixed point, not at theta
  ins_model model;
  model.table = sensor_table::perfect();
  error_model coupled;
  coupled.table = model.table;
  for (const double t : {330.0, 600.0, 890.0}) {
    perfect_run run(t);
    const ins_model::state x = total_state(run.truth.sample());
    const imu_sample m = run.instruments.measure(run.truth.sample());
    const linearization_point p = model.point(x, m);
    const speed_log_measurement log{m, 0.1};
    const auto H = kf::jacobian([&](const auto& xd) { return log.h(xd); }, x);
    const auto a = kf::gradient([&](const auto& xd) { return ins_angle_of_attack(xd, m); }, x);
    const auto roll = kf::gradient([&](const auto& xd) { return ins_roll(xd, m); }, x);
    error_model::state k = coupled.k(p);
    k[ix::dtheta] += 1.0;
    CAPTURE(t);
    CHECK(near(kf::matrix<1, error_model::size>(H.J * signs()), coupled.H_log(p), ad_tol, 0.0));
    CHECK(near(error_model::state(signs() * a.gradient), coupled.a(p), ad_tol, 0.0));
    CHECK(near(error_model::state(signs() * roll.gradient), k, ad_tol, 0.0));
    CHECK(std::abs(coupled.k(p)[ix::dvN]) > 1e3 * ad_tol);  // the coupling is there to be found
    CHECK(near(H.value[0], run.truth.sample().log, 0.0, 1e-12));  // C e_x is roll-free: exact
  }
}

TEST_CASE("GNSS velocity, position and height in sequence equal the article's 5-component update") {
  // Linear h, independent noises: three updates are one (kf::ekf, equal to rounding).
  constexpr double sequential_tol = 1e-9;  // scaled by P0 (whose entries span 1e-11 … 0.1)
  perfect_run run(200.0);
  ins_model model;
  const ins_model::state x0 = total_state(run.truth.sample());
  const imu_sample m0 = run.instruments.measure(run.truth.sample());
  const ins_model::covariance P0 = model.P0(x0, m0);
  const gnss_sample z{x0[ins_model::vN] + 0.2, x0[ins_model::vE] - 0.1,
                      x0[ins_model::phi] + 20 / R_earth, x0[ins_model::lambda] - 30 / R_earth};
  kf::ekf joint{model, x0, P0}, sequence{model, x0, P0};
  CHECK(joint.update(gnss_fix_measurement{}, gnss_fix_measurement::from(z)));
  CHECK(sequence.update(gnss_velocity_measurement{}, gnss_velocity_measurement::from(z)));
  CHECK(sequence.update(gnss_position_measurement{}, gnss_position_measurement::from(z)));
  CHECK(sequence.update(height_measurement{}, height_measurement::zero()));
  const error_model::state scale = P0.diagonal().cwiseSqrt();
  const error_model::matrix D = scale.cwiseInverse().asDiagonal();
  // The corrections in units of the prior sigma, and P scaled to the prior's unit diagonal.
  CHECK(near(error_model::state(D * (sequence.x() - x0)), error_model::state(D * (joint.x() - x0)),
             sequential_tol, 0.0));
  CHECK(near(error_model::matrix(D * sequence.P() * D), error_model::matrix(D * joint.P() * D),
             sequential_tol, 0.0));
}

TEST_CASE("simulate_kf refuses the article filter's own options") {
  run_options o;
  o.F_variant = error_model::variant::literal;
  CHECK_THROWS_AS(run_filter(filter_id::ekf, o), std::invalid_argument);
  o = run_options{};
  o.linearize_on = run_options::linearization::truth;
  CHECK_THROWS_AS(run_filter(filter_id::ukf, o), std::invalid_argument);
  CHECK(std::string(name(filter_id::sr_ukf)) == "sr-ukf");
}

TEST_CASE("kf::ekf, ukf, sr_ekf and sr_ukf on ins_model agree with the article's filter on FAST") {
  // 0-400 s: take-off, 280 s of cruise with turn 1 (the whole 1200 s costs ~3 s in Release for
  // the four, ~14 s under ASan; measured there: cruise sigmas within 0.5 % of the article's).
  constexpr double kf_agreement_t_end = 400.0;
  constexpr double sigma_agreement = 0.10;   // sigmas within 10 % of the article's, every epoch
  constexpr double bounded_fraction = 0.95;  // |e| < 4 sigma on at least 95 % of cruise epochs
  const std::vector<epoch> article = cruise(fast_coupled());
  run_options o;
  o.t_end = kf_agreement_t_end;
  for (const filter_id kind :
       {filter_id::ekf, filter_id::ukf, filter_id::sr_ekf, filter_id::sr_ukf}) {
    const std::vector<epoch> c = cruise(run_filter(kind, o));
    CAPTURE(name(kind));
    REQUIRE(c.size() <= article.size());
    REQUIRE(c.size() > 100);
    double worst_trim = 0, worst_aoa = 0, worst_height = 0;
    for (std::size_t i = 0; i < c.size(); ++i) {
      REQUIRE(c[i].t == article[i].t);
      worst_trim = std::max(worst_trim, std::abs(c[i].trim_sigma / article[i].trim_sigma - 1));
      worst_aoa = std::max(worst_aoa, std::abs(c[i].aoa_sigma / article[i].aoa_sigma - 1));
      worst_height =
          std::max(worst_height, std::abs(c[i].height_sigma / article[i].height_sigma - 1));
    }
    CAPTURE(worst_trim);
    CAPTURE(worst_aoa);
    CAPTURE(worst_height);
    CHECK(worst_trim < sigma_agreement);
    CHECK(worst_aoa < sigma_agreement);
    CHECK(worst_height < sigma_agreement);
    CHECK(fraction_within(c, trim_error, trim_sigma) >= bounded_fraction);
    CHECK(fraction_within(c, aoa_error, aoa_sigma) >= bounded_fraction);
    CHECK(fraction_within(c, height_error, height_sigma) >= bounded_fraction);
    CHECK(c.back().var_ratio[ix::bwz] < 0.05);  // the gyro bias is observed as in the article
  }
}

TEST_CASE("the hydrofoil error budget sums to the covariance along the truth, the article's own") {
  // FAST to the end of cruise along the truth. The budget's sources sum to its total (the
  // recursions are linear in the sources: rounding only, 1e-12), each output's shares sum to 1,
  // and its total is the article filter's P along the truth: the same F, G, Van Loan and gains,
  // the 5-component update done as three sequential ones with diagonal R (equal in exact
  // arithmetic; 1e-9 relative allows the different rounding over 1080 updates).
  constexpr double sum_tol = 1e-12;
  constexpr double filter_rel_tol = 1e-9;
  run_options o;
  o.linearize_on = run_options::linearization::truth;
  o.t_end = cruise_end;
  const budget_result b = error_budget_along_truth(o);
  CHECK(b.t == doctest::Approx(cruise_end).epsilon(1e-12));
  CHECK(b.sum_vs_total < sum_tol);
  REQUIRE(b.outputs.size() == 3);
  for (const budget_output& out : b.outputs) {
    double shares = 0;
    for (const auto& s : out.sources) {
      CHECK(s.variance >= -sum_tol * out.sigma * out.sigma);
      shares += s.share;
    }
    CAPTURE(out.name);
    CHECK(std::abs(shares - 1.0) < 1e-9);
  }
  const run_result r = simulate(o);
  const epoch& last = r.epochs.back();
  REQUIRE(last.t == doctest::Approx(cruise_end).epsilon(1e-12));
  CHECK(near(b.outputs[0].sigma * deg, last.trim_sigma, 0.0, filter_rel_tol));
  CHECK(near(b.outputs[1].sigma, last.height_sigma, 0.0, filter_rel_tol));
  CHECK(near(b.outputs[2].sigma * deg, last.aoa_sigma, 0.0, filter_rel_tol));
  // What sets the height error: the pseudo-measurement h = 0 (its sigma_hm) is the largest
  // source, as the closed form √2 q^¼ (σ_hm² · 1 s)^⅜ of docs/hydrofoil.md says.
  const auto& height = b.outputs[1].sources;
  const auto largest = std::max_element(
      height.begin(), height.end(), [](const auto& a, const auto& c) { return a.share < c.share; });
  CHECK(largest->source == "height pseudo-measurement");
}

TEST_CASE("the error budget runs on every scenario: SLOW and constant speeds, as FAST above") {
  // --budget failed on SLOW once (a Van Loan block's rounding made a source indefinite). On
  // each scenario, to the end of cruise (or of the run) along the truth: the sources sum to the
  // total to rounding, every output's shares sum to 1, and each sigma is positive and finite.
  // The sum's rounding grows with the run: 1e-12 for FAST's 1080 s, 1.2e-12 measured for the
  // 1200 s constant-speed runs; 1e-11 is that rounding with margin, still far below any source.
  constexpr double sum_tol = 1e-11;
  for (const scenario& sc : {scenario::slow(), scenario::constant_speed(0.1),
                             scenario::constant_speed(18.0), scenario::constant_speed(30.0)}) {
    run_options o;
    o.trajectory = sc;
    o.linearize_on = run_options::linearization::truth;
    CAPTURE(name(sc));
    const budget_result b = error_budget_along_truth(o);
    CHECK(b.sum_vs_total < sum_tol);
    REQUIRE(b.outputs.size() == 3);
    for (const budget_output& out : b.outputs) {
      CAPTURE(out.name);
      CHECK(std::isfinite(out.sigma));
      CHECK(out.sigma > 0);
      double shares = 0;
      for (const auto& s : out.sources) shares += s.share;
      CHECK(std::abs(shares - 1.0) < 1e-9);
    }
  }
}

TEST_CASE("a summary whose statistics are not all finite is refused, naming the statistic") {
  // kf-hydrofoil writes no summary.json with a NaN or an infinity in it (nlohmann would write
  // null): require_finite_statistics, called before anything is written, throws instead (exit 1).
  std::vector<case_outcome> outcomes(2);
  outcomes[0].spec.filter = filter_id::article;
  outcomes[1].spec.filter = filter_id::ekf;
  nlohmann::ordered_json summary;
  summary["results"] = nlohmann::ordered_json::array();
  for (int c = 0; c < 2; ++c)
    summary["results"].push_back(
        {{"filter", c == 0 ? "article" : "ekf"},
         {"runs", 3},
         {"nees_trim_cruise", 1.1},
         {"states_cruise", {{"dK", {{"unit", "deg"}, {"nees_cruise", 0.9}}}}},
         {"turn_360", {{"sigma_trim_deg", 0.2}}}});
  CHECK_NOTHROW(hydrofoil::app::require_finite_statistics(summary, outcomes));
  summary["results"][1]["states_cruise"]["dK"]["nees_cruise"] =
      std::numeric_limits<double>::quiet_NaN();
  CHECK_THROWS_WITH_AS(
      hydrofoil::app::require_finite_statistics(summary, outcomes),
      doctest::Contains("the statistic results[1].states_cruise.dK.nees_cruise of filter ekf"),
      std::runtime_error);
  summary["results"][1]["states_cruise"]["dK"]["nees_cruise"] = 0.9;
  summary["results"][0]["turn_360"]["sigma_trim_deg"] = std::numeric_limits<double>::infinity();
  CHECK_THROWS_WITH_AS(hydrofoil::app::require_finite_statistics(summary, outcomes),
                       doctest::Contains("results[0].turn_360.sigma_trim_deg of filter article"),
                       std::runtime_error);
}
