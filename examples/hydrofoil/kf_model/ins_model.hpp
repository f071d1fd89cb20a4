// SPDX-License-Identifier: MIT
// The hydrofoil AHRS/INS as ONE nonlinear process model in kf's model form: the total state is
// the 13 quantities of the article's state vector as the algorithm carries them, f is the nominal
// algorithm of spec A§2 (a template over the scalar, so kf differentiates it: F comes out coupled
// through the roll formula by itself), Q = G Qc Gᵀ dt of spec A§3.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <utility>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/article/nominal.hpp"
#include "hydrofoil/sim/sensors.hpp"
#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/frames.hpp"
#include "hydrofoil/spec/sensor_table.hpp"
#include "kf/dual.hpp"
#include "kf/simd.hpp"
#include "kf/sparsity.hpp"
#include "kf/types.hpp"

namespace hydrofoil {

/// The value of a number without its derivatives (a double is its own value, and so is a SIMD
/// batch of doubles: kf/simd.hpp runs f over several states at once, one per lane).
template <class T>
auto value_of(const T& x) {
  if constexpr (kf::dual_number<T>)
    return x.value();
  else
    return x;
}

/// The type of value_of(T): double for doubles and duals, the batch itself for a batch.
template <class T>
using value_t = decltype(value_of(std::declval<const T&>()));

/// s clamped to [−1, 1], a NaN left NaN: std::clamp for a double, kf::clamp lane by lane for a
/// batch.
template <class V>
V clamp_unit(const V& s) {
  using kf::clamp, std::clamp;
  return clamp(s, -1.0, 1.0);
}

/// sin and cos of an angle, each computed once (kf::sin_cos, for doubles and dual numbers).
template <class T>
using trig = kf::sin_cos_pair<T>;

template <class T>
trig<T> trig_of(const T& angle) {
  using kf::sin_cos;
  return sin_cos(angle);
}

/// C = C_K C_psi C_theta of spec A§1 in closed form, from the sines and cosines of its angles.
template <class T>
kf::matrix<3, 3, T> body_to_geographic(const trig<T>& K, const trig<T>& psi, const trig<T>& theta) {
  const T &cK = K.cos, &sK = K.sin, &cp = psi.cos, &sp = psi.sin, &ct = theta.cos, &st = theta.sin;
  kf::matrix<3, 3, T> m;
  m << cK * cp, -cK * sp * ct - sK * st, cK * sp * st - sK * ct,  //
      sp, cp * ct, -cp * st,                                      //
      sK * cp, -sK * sp * ct + cK * st, sK * sp * st + cK * ct;
  return m;
}

/// C = C_K C_psi C_theta of spec A§1 in closed form, over any scalar.
template <class T>
kf::matrix<3, 3, T> body_to_geographic(const T& K, const T& psi, const T& theta) {
  return body_to_geographic(trig_of(K), trig_of(psi), trig_of(theta));
}

/// eq. (5), a^k = (a_N, a_h, a_E), over any scalar (spec/earth.hpp's a_k for doubles), from the
/// sine and cosine of the latitude phi.
template <class T>
kf::vector<3, T> harmful_acceleration(const kf::vector<3, T>& v, const trig<T>& phi) {
  const T pd = v[0] / R_earth;                                 // phi'
  const T w = 2.0 * Omega_earth + v[2] / (R_earth * phi.cos);  // 2 Omega + lambda'
  return kf::vector<3, T>{v[2] * w * phi.sin + v[1] * pd, g - v[2] * w * phi.cos - v[0] * pd,
                          v[1] * w * phi.cos - v[0] * w * phi.sin};
}

/// eq. (5) at the latitude phi.
template <class T>
kf::vector<3, T> harmful_acceleration(const kf::vector<3, T>& v, const T& phi) {
  return harmful_acceleration(v, trig_of(phi));
}

/// The input of one predict: the IMU/magnetometer sample at the state's time t_k0 (the block's
/// start, where the first trapezoid needs the derivatives) and the `count` samples at
/// t_k0+1 … t_k0+count that the step integrates (the article propagates P at 10 Hz, so a full block
/// is 10 samples; 1 sample is one 100 Hz step). dt of predict is count · dt_imu.
struct imu_block {
  imu_sample previous;
  std::array<imu_sample, steps_per_block> samples{};
  int count = 0;

  /// The block that continues this one (its last sample becomes the new start), still empty.
  imu_block next() const {
    imu_block b;
    b.previous = count > 0 ? samples[static_cast<std::size_t>(count - 1)] : previous;
    return b;
  }
  /// Appends a sample; false when the block is already full.
  bool push(const imu_sample& m) {
    if (count >= steps_per_block) return false;
    samples[static_cast<std::size_t>(count++)] = m;
    return true;
  }
  const imu_sample& last() const {
    return count > 0 ? samples[static_cast<std::size_t>(count - 1)] : previous;
  }
};

/// The AHRS/INS as a total-state process model (docs/writing-a-model.md). Its state, in the order
/// of the article's error state (spec A§3), is the quantity each error refers to:
///   [dK_acc, psi, dth_acc, v_N, v_h, v_E, phi, h, lambda, b_g, b_x, b_y, b_z]
/// (heading offset, trim, roll offset, velocity in NhE, latitude, height, longitude, gyro and
/// accelerometer biases). Heading K = K_m − dK_acc and roll theta come from the sensors at every
/// sample (A§2 steps 1, 3), so they are not states; the offsets and biases are constants driven
/// only by Q (Wiener biases). The article's errors are x̂ − x for the navigation quantities and
/// b − b̂ for the biases and offsets, so its F is S J S with J = ∂f/∂x and S = diag(error_signs()).
struct ins_model {
  enum index : int { dK_acc, psi, dth_acc, vN, vh, vE, phi, h, lambda, b_g, b_x, b_y, b_z, size };

  using state = kf::vector<size>;
  using covariance = kf::matrix<size, size>;
  using input = imu_block;
  template <class T>
  using state_t = kf::vector<size, T>;

  sensor_table table = sensor_table::article();

  /// +1 where the article's error is estimate − truth of this state, −1 where it is truth −
  /// estimate (heading and roll offsets, since K = K_m − dK_acc and theta = … − dth_acc; biases).
  static state error_signs() {
    state s = state::Ones();
    s[dK_acc] = s[dth_acc] = -1;
    s.tail<4>().setConstant(-1);
    return s;
  }

  /// The roll of spec A§2 step 3 at a sample, from the state's velocity, heading offset and roll
  /// offset: theta = arcsin((W_z,raw − K'_m v_xg cos theta_prev)/(−g cos psi_p)) − dth_acc with
  /// v_xg = v_N cos K + v_E sin K. theta_prev, the previous roll on the right side of the fixed
  /// point, enters as a number: the spec's coupling k holds it (A§3; differentiating through it
  /// would scale k by 1/(1 − c), c = tan theta K' v_xg/(g cos psi) ≤ 0.02 on FAST).
  template <class T>
  static T roll(const imu_sample& m, const trig<T>& K, const kf::vector<3, T>& v,
                const T& cos_psi_p, const T& dth, const value_t<T>& theta_prev) {
    using std::asin, std::cos;
    const T v_xg = v[0] * K.cos + v[2] * K.sin;
    return asin((m.W[2] - m.K_dot_m * v_xg * cos(theta_prev)) / (-g * cos_psi_p)) - dth;
  }
  template <class T>
  static T roll(const imu_sample& m, const T& K, const kf::vector<3, T>& v, const T& psi_p,
                const T& dth, const value_t<T>& theta_prev) {
    using std::cos;
    return roll(m, trig_of(K), v, T(cos(psi_p)), dth, theta_prev);
  }

  /// The roll at a sample with no previous roll at hand: the fixed point of the roll formula by 3
  /// iterations from 0 (as the algorithm starts, A§5 item 8), on values; then the last iteration
  /// once more over T, so that theta carries its derivatives.
  template <class T>
  static T roll_at(const imu_sample& m, const trig<T>& K, const kf::vector<3, T>& v,
                   const T& cos_psi_p, const T& dth) {
    using V = value_t<T>;
    using std::asin, std::cos;
    const V v_xg = value_of(v[0]) * value_of(K.cos) + value_of(v[2]) * value_of(K.sin);
    const V denominator = -g * value_of(cos_psi_p);
    V theta(0.0);
    for (int i = 0; i < 3; ++i) {
      const V s = (m.W[2] - m.K_dot_m * v_xg * cos(theta)) / denominator;
      theta = asin(clamp_unit(s)) - value_of(dth);
    }
    return roll(m, K, v, cos_psi_p, dth, theta);
  }
  template <class T>
  static T roll_at(const imu_sample& m, const T& K, const kf::vector<3, T>& v, const T& psi_p,
                   const T& dth) {
    using std::cos;
    return roll_at(m, trig_of(K), v, T(cos(psi_p)), dth);
  }

  /// eq. (2) with the gyro compensated for bias and Earth + transport rate (A§2 step 4):
  /// omega_rel = omega_z − b_g − z_b·(Omega_ie + omega_en), psi' = omega_rel/cos theta −
  /// K'_m tan theta cos psi_p, z_b the third column of C(K, psi_p, theta). From the sines and
  /// cosines of K, psi_p, theta and the latitude phi.
  template <class T>
  static T trim_rate(const imu_sample& m, const trig<T>& K, const trig<T>& psi_p,
                     const trig<T>& theta, const kf::vector<3, T>& v, const trig<T>& phi,
                     const T& b_g) {
    const T &cK = K.cos, &sK = K.sin, &cp = psi_p.cos, &sp = psi_p.sin, &ct = theta.cos,
            &st = theta.sin;
    const T zN = cK * sp * st - sK * ct, zh = -cp * st, zE = sK * sp * st + cK * ct;  // z_b
    const T l = v[2] / (R_earth * phi.cos);                                           // lambda'
    const T wN = Omega_earth * phi.cos + l * phi.cos, wh = Omega_earth * phi.sin + l * phi.sin,
            wE = -v[0] / R_earth;  // Omega_ie + omega_en
    const T omega_rel = m.omega_z - b_g - (zN * wN + zh * wh + zE * wE);
    return omega_rel / ct - m.K_dot_m * (st / ct) * cp;
  }
  template <class T>
  static T trim_rate(const imu_sample& m, const T& K, const T& psi_p, const T& theta,
                     const kf::vector<3, T>& v, const T& phi, const T& b_g) {
    return trim_rate(m, trig_of(K), trig_of(psi_p), trig_of(theta), v, trig_of(phi), b_g);
  }

  /// eqs. (3)-(4): v' = C (W − b_a) − a^k(v, phi).
  template <class T>
  static kf::vector<3, T> velocity_rate(const imu_sample& m, const kf::matrix<3, 3, T>& Cm,
                                        const kf::vector<3, T>& b_a, const kf::vector<3, T>& v,
                                        const trig<T>& phi) {
    const kf::vector<3, T> f_b{m.W[0] - b_a[0], m.W[1] - b_a[1], m.W[2] - b_a[2]};
    return Cm * f_b - harmful_acceleration(v, phi);
  }

  /// The state's quantities at the block's start t_k0 that f, F and Q all use: the sines and
  /// cosines of heading, trim, latitude and roll, the roll (fixed point), the trim rate by eq. (2),
  /// C(K, psi, theta), the compensated specific force W − b_a and v' by eq. (4), the first
  /// trapezoid's derivatives.
  template <class T>
  struct block_start {
    trig<T> K, psi, phi, theta;
    T theta_value;
    T psi_dot;
    kf::matrix<3, 3, T> C;
    kf::vector<3, T> W;
    kf::vector<3, T> v_dot;
  };

  template <class T>
  static block_start<T> start_of(const state_t<T>& x, const imu_sample& m0) {
    block_start<T> s;
    const kf::vector<3, T> v = x.template segment<3>(vN);
    s.K = trig_of(T(m0.K_m - x[dK_acc]));
    s.psi = trig_of(T(x[psi]));
    s.phi = trig_of(T(x[phi]));
    s.theta_value = roll_at(m0, s.K, v, s.psi.cos, T(x[dth_acc]));
    s.theta = trig_of(s.theta_value);
    s.psi_dot = trim_rate(m0, s.K, s.psi, s.theta, v, s.phi, T(x[b_g]));
    s.C = body_to_geographic(s.K, s.psi, s.theta);
    s.W = kf::vector<3, T>{m0.W[0] - x[b_x], m0.W[1] - x[b_y], m0.W[2] - x[b_z]};
    s.v_dot = s.C * s.W - harmful_acceleration(v, s.phi);
    return s;
  }

  /// The nominal algorithm of spec A§2 over the block's samples, 100 Hz sub-steps of dt/count,
  /// with the trapezoidal integrations of trim, velocity and position. The trapezoid's first
  /// derivatives (at t_k0) are those of the state itself: psi' by eq. (2) at psi, v' by eq. (4).
  /// Each angle's sine and cosine is taken once per sample: they are most of f's cost.
  template <class T>
  state_t<T> f(const state_t<T>& x, const imu_block& u, double dt) const {
    if (u.count <= 0) return x;  // no sample, no step
    return f_from(x, u, dt, start_of(x, u.previous));
  }

  /// f at every column of points at once: the same f, instantiated on a SIMD batch of doubles
  /// (kf/simd.hpp), so that the sigma points of kf::ukf and kf::sr_ukf share each sin, cos and
  /// asin instruction. Column i equals f(points.col(i), u, dt) to a few ulps (xsimd's functions
  /// against libm's): tests/hydrofoil_test.cpp.
  template <int P>
  kf::matrix<size, P> f_batch(const kf::matrix<size, P>& points, const imu_block& u,
                              double dt) const {
    return kf::in_lanes(points, [&](const auto& x) { return f(x, u, dt); });
  }

  /// f from the block start s = start_of(x, u.previous).
  template <class T>
  static state_t<T> f_from(const state_t<T>& x, const imu_block& u, double dt,
                           const block_start<T>& s) {
    using vec3T = kf::vector<3, T>;
    if (u.count <= 0) return x;
    const int n = std::min(u.count, steps_per_block);
    const double hs = dt / n;  // the IMU period
    const T dK = x[dK_acc], dth = x[dth_acc], bg = x[b_g];
    const vec3T ba = x.template segment<3>(b_x);
    T psi_k = x[psi], phi_k = x[phi], lambda_k = x[lambda], h_k = x[h];
    vec3T v = x.template segment<3>(vN);
    trig<T> tphi = s.phi;
    T theta = s.theta_value;
    T psi_dot = s.psi_dot;
    vec3T v_dot = s.v_dot;

    for (int i = 0; i < n; ++i) {
      const imu_sample& m = u.samples[static_cast<std::size_t>(i)];
      const trig<T> tK = trig_of(T(m.K_m - dK));                 // 1. heading
      const trig<T> tpsi_p = trig_of(T(psi_k + hs * psi_dot));   // 2. predicted trim
      theta = roll(m, tK, v, tpsi_p.cos, dth, value_of(theta));  // 3. roll
      const trig<T> ttheta = trig_of(theta);
      const T psi_dot_new = trim_rate(m, tK, tpsi_p, ttheta, v, tphi, bg);  // 4. eq. (2)
      psi_k = psi_k + 0.5 * hs * (psi_dot + psi_dot_new);
      psi_dot = psi_dot_new;
      // 5. eqs. (3)-(4) and the position, trapezoidal.
      const vec3T v_dot_new =
          velocity_rate(m, body_to_geographic(tK, trig_of(psi_k), ttheta), ba, v, tphi);
      const vec3T v_new = v + (0.5 * hs) * (v_dot + v_dot_new);
      const T phi_new = phi_k + (0.5 * hs / R_earth) * (v[0] + v_new[0]);
      const trig<T> tphi_new = trig_of(phi_new);
      lambda_k = lambda_k + (0.5 * hs / R_earth) * (v[2] / tphi.cos + v_new[2] / tphi_new.cos);
      h_k = h_k + 0.5 * hs * (v[1] + v_new[1]);
      v = v_new;
      v_dot = v_dot_new;
      phi_k = phi_new;
      tphi = tphi_new;
    }
    state_t<T> out = x;
    out[psi] = psi_k;
    out.template segment<3>(vN) = v;
    out[phi] = phi_k;
    out[h] = h_k;
    out[lambda] = lambda_k;
    return out;
  }

  /// Where the error model is evaluated for this state at a sample (A§3): heading and roll from
  /// the sensors, the state's trim, velocity and latitude, the bias-compensated specific force.
  linearization_point point(const state& x, const imu_sample& m) const {
    linearization_point p;
    p.K = m.K_m - x[dK_acc];
    p.psi = x[psi];
    p.v = x.segment<3>(vN);
    p.phi = x[phi];
    const trig<double> tK = trig_of(p.K), tpsi = trig_of(p.psi);
    p.theta = roll_at(m, tK, p.v, tpsi.cos, x[dth_acc]);
    p.K_dot = m.K_dot_m;
    p.psi_dot = trim_rate(m, tK, tpsi, trig_of(p.theta), p.v, trig_of(p.phi), x[b_g]);
    p.W = m.W - x.segment<3>(b_x);
    return p;
  }

  /// The state the INS starts from (B§5): the levelled trim, velocity and position of ic, zero
  /// offsets and biases.
  static state initial_state(const initial_conditions& ic) {
    state x = state::Zero();
    x[psi] = ic.psi;
    x.segment<3>(vN) = ic.v;
    x[phi] = ic.phi;
    x[h] = ic.h;
    x[lambda] = ic.lambda;
    return x;
  }

  /// The error model of spec A§3 with this model's sensor table (for G, Qc and P0).
  error_model errors() const {
    error_model e;
    e.table = table;
    return e;
  }

  /// Q = S G Qc Gᵀ S dt (spec A§3; G(2,1) = 1/cos theta), G at the block's start. Each noise
  /// drives states of one sign only (gyro → trim, accelerometers → velocity, Wiener → biases) and
  /// Qc is diagonal, so the signs cancel: S G Qc Gᵀ S = G Qc Gᵀ. Written out from G's blocks (it
  /// runs in every predict): N_g²/cos²theta for the trim, C diag(N_x², N_y², N_z²) Cᵀ for the
  /// velocity, the Wiener intensities for the biases; error_model::G is the same G as a matrix.
  kf::matrix<size, size> Q(const state& x, const imu_block& u, double dt) const {
    return Q_from(start_of(x, u.previous), dt);
  }

  /// Q's nonzeros (Q_from below): the diagonal and the velocity block; kf::ekf and kf::ukf test
  /// Q's symmetry on the velocity block's three pairs alone, and refuse a Q with another nonzero.
  static constexpr auto Q_sparsity = kf::sparsity<size, size>::identity().with_block(vN, vN, 3, 3);

  /// Q from the block start s.
  kf::matrix<size, size> Q_from(const block_start<double>& s, double dt) const {
    const vec3 N2{table.acc_x.N * table.acc_x.N, table.acc_y.N * table.acc_y.N,
                  table.acc_z.N * table.acc_z.N};
    kf::matrix<size, size> Qd = kf::matrix<size, size>::Zero();
    const double G_psi = 1.0 / s.theta.cos;
    Qd(psi, psi) = G_psi * (table.gyro.N * table.gyro.N) * G_psi * dt;
    Qd.block<3, 3>(vN, vN) = s.C * N2.asDiagonal() * s.C.transpose() * dt;
    Qd(b_g, b_g) = table.gyro.sqrt_Q * table.gyro.sqrt_Q * dt;
    Qd(b_x, b_x) = table.acc_x.sqrt_Q * table.acc_x.sqrt_Q * dt;
    Qd(b_y, b_y) = table.acc_y.sqrt_Q * table.acc_y.sqrt_Q * dt;
    Qd(b_z, b_z) = table.acc_z.sqrt_Q * table.acc_z.sqrt_Q * dt;
    return Qd;
  }

  /// P0 of spec A§3 in this state's signs: S P0_article S.
  kf::matrix<size, size> P0(const state& x0, const imu_sample& m0,
                            error_model::p0_mode mode = error_model::p0_mode::derived) const {
    const linearization_point p = point(x0, m0);
    const state s = error_signs();
    return s.asDiagonal() * errors().P0(p.psi, p.theta, p.phi, mode) * s.asDiagonal();
  }
};

/// ins_model with an analytic Jacobian: the error model's coupled F of spec A§3 at the block's
/// start, discretised to first order, in this state's signs: F_d = S (I + F_c dt) S. This is the
/// Jacobian an INS engineer writes by hand (the article's own filter uses F_c, with Van Loan at
/// 10 Hz); it drops what the error model drops (the Coriolis and transport-rate terms), so it
/// agrees with ins_model's AD Jacobian to O(dt²) and those terms. kf uses a model's own F instead
/// of automatic differentiation, so this is the cheaper EKF/SR-EKF of the same system: the
/// benchmarks' `kf_ekf` against the AD `kf_ekf_ad`, at 100 Hz (one sample per block).
struct ins_model_analytic : ins_model {
  /// F_d's nonzeros (F_from below): the identity; the heading row from heading, trim, the gyro
  /// bias and, through the roll coupling kᵀ, K, v_N and v_E; the velocity rows from K, heading,
  /// trim, the accelerometer biases and the coupling's columns; latitude, height and longitude
  /// from their velocities. 43 of 169 entries: kf::ekf forms F P Fᵀ from these alone, and
  /// refuses a step whose F has another nonzero (so the hydrofoil's tests would catch a term
  /// added to F_from and not here).
  static constexpr auto F_sparsity = [] {
    using ix = error_model::index;
    return kf::sparsity<size, size>::identity()
        .with({{ix::dpsi, ix::dK},
               {ix::dpsi, ix::dtheta},
               {ix::dpsi, ix::dvN},
               {ix::dpsi, ix::dvE},
               {ix::dpsi, ix::bwz},
               {ix::dphi, ix::dvN},
               {ix::dh, ix::dvh},
               {ix::dlambda, ix::dvE}})
        .with_block(ix::dvN, ix::dK, 3, 4)    // K, heading, trim, v_N
        .with_block(ix::dvN, ix::dvE, 3, 1)   // v_E (the coupling)
        .with_block(ix::dvN, ix::bWx, 3, 3);  // the accelerometer biases
  }();

  /// F_d = I + S F_c S dt with F_c = F_article + F[:, theta] kᵀ (error_model::F, coupled), the
  /// non-zero f_ij written out from one set of sines and cosines: it runs in every predict, and
  /// error_model::F's matrix products and repeated trigonometry cost more than the filter step.
  kf::matrix<size, size> F(const state& x, const imu_block& u, double dt) const {
    return F_from(x, u.previous, start_of(x, u.previous), dt);
  }

  /// f, F and Q of one step together (kf's joint linearization, docs/writing-a-model.md): all
  /// three start from the same block start, computed once.
  kf::transition<size> linearize(const state& x, const imu_block& u, double dt) const {
    if (u.count <= 0) return {x, F(x, u, dt), Q(x, u, dt)};
    const block_start<double> s = start_of(x, u.previous);
    return {f_from(x, u, dt, s), F_from(x, u.previous, s, dt), Q_from(s, dt)};
  }

  /// F from the block start s.
  static kf::matrix<size, size> F_from(const state& x, const imu_sample& m,
                                       const block_start<double>& s, double dt) {
    using ix = error_model::index;
    const vec3 v = x.segment<3>(vN);
    const vec3& W = s.W;
    const double cK = s.K.cos, sK = s.K.sin, cp = s.psi.cos, sp = s.psi.sin, ct = s.theta.cos,
                 st = s.theta.sin, tt = st / ct, K_dot = m.K_dot_m, psi_dot = s.psi_dot;
    const trig<double>& tphi = s.phi;
    const double psi_ = x[psi];

    // The body → geographic matrix and its derivatives applied to W (spec/frames.hpp's B, D, E):
    // C W = C_K C_psi C_theta W, B W = C_K' (C_psi C_theta W), D W = C_K C_psi' (C_theta W),
    // E W = C_K C_psi (C_theta' W).
    const mat3 CK{{cK, 0, -sK}, {0, 1, 0}, {sK, 0, cK}};
    const mat3 CK_prime{{-sK, 0, -cK}, {0, 0, 0}, {cK, 0, -sK}};
    const mat3 Cp{{cp, -sp, 0}, {sp, cp, 0}, {0, 0, 1}};
    const mat3 Cp_prime{{-sp, -cp, 0}, {cp, -sp, 0}, {0, 0, 0}};
    const vec3 u_theta{W[0], ct * W[1] - st * W[2], st * W[1] + ct * W[2]};        // C_theta W
    const vec3 u_theta_prime{0.0, -st * W[1] - ct * W[2], ct * W[1] - st * W[2]};  // C_theta' W
    const vec3 a = Cp * u_theta;
    const vec3 BW = CK_prime * a, DW = CK * (Cp_prime * u_theta), EW = CK * (Cp * u_theta_prime);
    const mat3& Cm = s.C;

    kf::matrix<size, size> Fc = kf::matrix<size, size>::Zero();  // the article's signs
    Fc(ix::dpsi, ix::dpsi) = sp * tt * K_dot;                    // f2,2
    Fc(ix::dpsi, ix::dtheta) = -(cp * K_dot - tt * psi_dot);     // f2,3
    Fc(ix::dpsi, ix::bwz) = 1.0 / ct;                            // f2,10
    Fc.block<3, 1>(ix::dvN, ix::dK) = BW;                        // f4..6,1
    Fc.block<3, 1>(ix::dvN, ix::dpsi) = DW;                      // f4..6,2
    Fc.block<3, 1>(ix::dvN, ix::dtheta) = EW;                    // f4..6,3
    Fc.block<3, 3>(ix::dvN, ix::bWx) = Cm;                       // f4..6,11..13
    Fc(ix::dphi, ix::dvN) = 1.0 / R_earth;                       // f7,4
    Fc(ix::dh, ix::dvh) = 1.0;                                   // f8,5
    Fc(ix::dlambda, ix::dvE) = 1.0 / (R_earth * tphi.cos);       // f9,6
    // The roll coupling F[:, theta] kᵀ (error_model::k): k is non-zero at K, psi, v_N, v_E.
    const double gc = g * cp;
    const double v_lat = -v[0] * sK + v[2] * cK;  // v · z_g(K)
    const std::array<std::pair<int, double>, 4> k{{{ix::dK, K_dot * v_lat / gc},
                                                   {ix::dpsi, std::tan(psi_) * tt},
                                                   {ix::dvN, K_dot * cK / gc},
                                                   {ix::dvE, K_dot * sK / gc}}};
    const double F_psi_theta = Fc(ix::dpsi, ix::dtheta);
    for (const auto& [j, kj] : k) {
      Fc(ix::dpsi, j) += F_psi_theta * kj;
      Fc.block<3, 1>(ix::dvN, j) += EW * kj;
    }
    return kf::matrix<size, size>::Identity() + (signs_outer().array() * Fc.array() * dt).matrix();
  }

  /// s sᵀ for the error signs s: (S M S)_ij = s_i s_j M_ij.
  static const kf::matrix<size, size>& signs_outer() {
    static const kf::matrix<size, size> ss = error_signs() * error_signs().transpose();
    return ss;
  }
};

}  // namespace hydrofoil
