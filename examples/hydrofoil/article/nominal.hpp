// SPDX-License-Identifier: MIT
// The nominal algorithm of spec A§2 (eqs. 1-5), one 100 Hz step: heading from the magnetometer,
// roll from the z accelerometer, trim from the single z gyro by eq. (2), velocity by eqs. (3)-(4),
// position; with the closed-loop corrections (gyro and accelerometer biases, heading and roll
// offsets) and the feedback of the error-state filter's estimate.
#pragma once

#include <algorithm>
#include <cmath>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/sim/sensors.hpp"
#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/earth.hpp"
#include "hydrofoil/spec/frames.hpp"

namespace hydrofoil {

/// The corrections the algorithm keeps and applies (A§2).
struct corrections {
  double b_g = 0;           ///< gyro bias [rad/s]
  vec3 b_a = vec3::Zero();  ///< accelerometer biases [m/s²]
  double dK_acc = 0;        ///< heading offset [rad]
  double dth_acc = 0;       ///< roll offset [rad]
};

/// The INS solution at t_k, with the derivatives its trapezoidal integrations need.
struct nominal_state {
  double K = 0, psi = 0, theta = 0;  ///< heading, trim, roll [rad]
  double psi_dot = 0;                ///< trim rate, eq. (2)
  double K_dot_m = 0;                ///< heading-rate input of this sample
  double W_z_raw = 0;                ///< raw z specific force of this sample (roll formula)
  vec3 v = vec3::Zero(), v_dot = vec3::Zero();  ///< velocity in NhE and eq. (4)
  double phi = 0, lambda = 0, h = 0;
  mat3 C = mat3::Identity();  ///< C(K, psi, theta)
  vec3 f_b = vec3::Zero();    ///< bias-compensated specific force W − b_a (body)
  double alpha = 0;           ///< angle of attack arcsin(v_y/|v|)

  /// The point the error model is linearized at (EKF), with this sample's specific force.
  linearization_point point() const { return {K, psi, theta, K_dot_m, psi_dot, v, phi, f_b}; }
};

/// Angle of attack alpha = arcsin(v_y/|v|), v_y = (Cᵀ v)_y (A§2 step 6, A§5 item 10).
inline double angle_of_attack(const mat3& Cm, const vec3& v) {
  return std::asin(std::clamp(Cm.col(1).dot(v) / v.norm(), -1.0, 1.0));
}

/// A§2 step 3, the roll formula, with the previous roll on the right side:
/// theta = arcsin((W_z,raw − K'_m v_xg cos theta_prev)/(−g cos psi_p)) − dth_acc.
inline double roll_formula(double W_z_raw, double K_dot_m, double v_xg, double theta_prev,
                           double psi_p, double dth_acc) {
  const double s = (W_z_raw - K_dot_m * v_xg * std::cos(theta_prev)) / (-g * std::cos(psi_p));
  return std::asin(std::clamp(s, -1.0, 1.0)) - dth_acc;
}

/// The nominal algorithm: initialise at t0, then one step per IMU sample.
class nominal_algorithm {
 public:
  /// t0: heading from K_m, roll by 3 fixed-point iterations of the roll formula (A§5 item 8),
  /// trim from the levelling, trim rate by eq. (2) and v' by eq. (4) for the first trapezoid.
  nominal_algorithm(const imu_sample& m, const initial_conditions& ic, const corrections& c = {})
      : c_(c) {
    x_.K = m.K_m - c_.dK_acc;
    x_.psi = ic.psi;
    x_.v = ic.v;
    x_.phi = ic.phi;
    x_.lambda = ic.lambda;
    x_.h = ic.h;
    const double v_xg = x_.v.dot(x_g(x_.K));
    double theta = 0.0;
    for (int i = 0; i < 3; ++i)
      theta = roll_formula(m.W[2], m.K_dot_m, v_xg, theta, x_.psi, c_.dth_acc);
    x_.theta = theta;
    x_.psi_dot = trim_rate(m, x_.psi);
    x_.v_dot = C(x_.K, x_.psi, x_.theta) * (m.W - c_.b_a) - a_k(x_.v, x_.phi);
    finish_sample(m);
  }

  const nominal_state& state() const { return x_; }
  const corrections& correction() const { return c_; }

  /// A§2 steps 1-6 for the sample m at t_k.
  void step(const imu_sample& m) {
    // 1. Heading.
    x_.K = m.K_m - c_.dK_acc;
    // 2. Predicted trim.
    const double psi_p = x_.psi + dt_imu * x_.psi_dot;
    // 3. Roll, with the INS velocity of t_{k-1} along the heading.
    const double v_xg = x_.v[0] * std::cos(x_.K) + x_.v[2] * std::sin(x_.K);
    x_.theta = roll_formula(m.W[2], m.K_dot_m, v_xg, x_.theta, psi_p, c_.dth_acc);
    // 4. Trim rate, eq. (2), and the trapezoidal trim.
    const double psi_dot = trim_rate(m, psi_p);
    x_.psi += 0.5 * dt_imu * (x_.psi_dot + psi_dot);
    x_.psi_dot = psi_dot;
    // 5. Velocity, eqs. (3)-(4), and position, all trapezoidal.
    const vec3 v_prev = x_.v, v_dot_prev = x_.v_dot;
    const double phi_prev = x_.phi;
    const mat3 Cm = C(x_.K, x_.psi, x_.theta);
    const vec3 v_dot = Cm * (m.W - c_.b_a) - a_k(v_prev, phi_prev);
    x_.v = v_prev + 0.5 * dt_imu * (v_dot_prev + v_dot);
    x_.v_dot = v_dot;
    x_.phi = phi_prev + 0.5 * dt_imu * (phi_dot(v_prev) + phi_dot(x_.v));
    x_.lambda += 0.5 * dt_imu * (lambda_dot(v_prev, phi_prev) + lambda_dot(x_.v, x_.phi));
    x_.h += 0.5 * dt_imu * (v_prev[1] + x_.v[1]);
    finish_sample(m);
  }

  /// Closed-loop feedback of the filter's estimate x (then reset to zero by the filter):
  /// heading and roll offsets, trim, velocity, position and the biases; dtheta_total = x3 + k·x
  /// corrects this sample's roll (the later rolls follow from the corrected inputs).
  void feedback(const error_model::state& x, double dtheta_total) {
    using ix = error_model::index;
    c_.dK_acc += x[ix::dK];
    c_.dth_acc += x[ix::dtheta];
    c_.b_g += x[ix::bwz];
    c_.b_a += x.segment<3>(ix::bWx);
    x_.K -= x[ix::dK];
    x_.psi -= x[ix::dpsi];
    x_.theta -= dtheta_total;
    x_.v -= x.segment<3>(ix::dvN);
    x_.phi -= x[ix::dphi];
    x_.h -= x[ix::dh];
    x_.lambda -= x[ix::dlambda];
    x_.C = C(x_.K, x_.psi, x_.theta);
    x_.f_b -= x.segment<3>(ix::bWx);
    x_.alpha = angle_of_attack(x_.C, x_.v);
  }

 private:
  /// eq. (2) with the gyro compensated for bias and for Earth + transport rate:
  /// omega_rel = omega_z − b_g − z_b·(Omega_ie + omega_en), psi' = omega_rel/cos theta −
  /// K'_m tan theta cos psi_p; z_b is taken from C(K, psi_p, theta).
  double trim_rate(const imu_sample& m, double psi_p) const {
    const vec3 z_b = C(x_.K, psi_p, x_.theta).col(2);
    const double omega_rel =
        m.omega_z - c_.b_g - z_b.dot(Omega_ie(x_.phi) + omega_en(x_.v, x_.phi));
    return omega_rel / std::cos(x_.theta) - m.K_dot_m * std::tan(x_.theta) * std::cos(psi_p);
  }

  void finish_sample(const imu_sample& m) {
    x_.K_dot_m = m.K_dot_m;
    x_.W_z_raw = m.W[2];
    x_.C = C(x_.K, x_.psi, x_.theta);
    x_.f_b = m.W - c_.b_a;
    x_.alpha = angle_of_attack(x_.C, x_.v);
  }

  corrections c_;
  nominal_state x_;
};

}  // namespace hydrofoil
