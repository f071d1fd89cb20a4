// SPDX-License-Identifier: MIT
// The truth of spec Part B as closed-form functions of time: FAST (take-off, three turns,
// landing), SLOW (0.5 m/s hull-borne) and CONST(U); then the derived truth of B§4 (C, a^k, the
// specific force, the ideal IMU outputs, AoA, log) with phi, lambda integrated on the 100 Hz grid
// by truth_walk, for these trajectories and for the soak's cruise (cruise.hpp).
#pragma once

#include <cmath>

#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/earth.hpp"
#include "hydrofoil/spec/frames.hpp"
#include "hydrofoil/spec/shapes.hpp"

namespace hydrofoil {

/// A value and its first two time derivatives.
struct jet {
  double x = 0, x_dot = 0, x_ddot = 0;
};

/// One wave component of B§2: X = (1 − Fo) A1 sin(2 pi t/T1 + f1) + Fo A2 sin(2 pi t/T2 + f2).
struct wave {
  double A1, T1, f1;  // hull-borne
  double A2, T2, f2;  // foil-borne

  /// X, X', X'' by the product rule; Fo is the foil-borne fraction with its derivatives.
  jet at(double t, const jet& Fo) const {
    const double w1 = 2 * pi / T1, w2 = 2 * pi / T2;
    const double s1 = A1 * std::sin(w1 * t + f1), c1 = A1 * w1 * std::cos(w1 * t + f1);
    const double s2 = A2 * std::sin(w2 * t + f2), c2 = A2 * w2 * std::cos(w2 * t + f2);
    const double s1dd = -w1 * w1 * s1, s2dd = -w2 * w2 * s2;
    jet X;
    X.x = (1 - Fo.x) * s1 + Fo.x * s2;
    X.x_dot = Fo.x_dot * (s2 - s1) + (1 - Fo.x) * c1 + Fo.x * c2;
    X.x_ddot = Fo.x_ddot * (s2 - s1) + 2 * Fo.x_dot * (c2 - c1) + (1 - Fo.x) * s1dd + Fo.x * s2dd;
    return X;
  }
};

inline const wave pitch_wave{1.5 * deg, 5.0, 0.3, 0.5 * deg, 2.5, 1.2};
inline const wave roll_wave{3.0 * deg, 7.0, 0.7, 1.0 * deg, 3.0, 2.1};
inline const wave heave_wave{0.25, 6.0, 1.6, 0.08, 3.5, 0.4};

/// The closed-form kinematics at one instant (everything but the integrated position).
struct kinematics {
  double t = 0;
  double u = 0, u_dot = 0;  ///< horizontal speed over ground along the heading
  jet Fo;                   ///< foil-borne fraction
  double K = 0, K_dot = 0;  ///< heading and its rate
  double psi = 0, psi_dot = 0;
  double theta = 0;
  jet h;       ///< CM height (heave) with h', h''
  vec3 v;      ///< (u cos K, h', u sin K) in NhE
  vec3 v_dot;  ///< (u' cos K − u K' sin K, h'', u' sin K + u K' cos K)
};

/// Spec B§2-3: which trajectory, and the constant speed of CONST(U).
struct scenario {
  enum class variant { fast, slow, constant_speed };
  variant kind = variant::fast;
  double U = 0.5;  ///< speed of SLOW (0.5 m/s) and CONST(U)

  static scenario fast() { return {variant::fast, 0.5}; }
  static scenario slow() { return {variant::slow, 0.5}; }
  static scenario constant_speed(double speed) { return {variant::constant_speed, speed}; }

  /// u(t) and u'(t) of B§2 (FAST) or the constant U (SLOW, CONST).
  double u(double t) const {
    if (kind != variant::fast) return U;
    return 0.5 + 17.5 * (shape::RC((t - 60) / 60) - shape::RC((t - 1080) / 60));
  }
  double u_dot(double t) const {
    if (kind != variant::fast) return 0.0;
    return 17.5 * (shape::RC_prime((t - 60) / 60) - shape::RC_prime((t - 1080) / 60)) / 60;
  }

  /// Fo(t) = S((t − 90)/20) (1 − S((t − 1090)/20)), with Fo', Fo''; 0 for SLOW and CONST.
  jet Fo(double t) const {
    if (kind != variant::fast) return {};
    const double a = (t - 90) / 20, b = (t - 1090) / 20;
    const double Sa = shape::S(a), Sa1 = shape::S_prime(a) / 20, Sa2 = shape::S_second(a) / 400;
    const double Sb = 1 - shape::S(b), Sb1 = -shape::S_prime(b) / 20,
                 Sb2 = -shape::S_second(b) / 400;
    return {Sa * Sb, Sa1 * Sb + Sa * Sb1, Sa2 * Sb + 2 * Sa1 * Sb1 + Sa * Sb2};
  }

  /// K(t) = 60° + 90° P((t−300)/60) − 180° P((t−540)/120) + 360° P((t−800)/180).
  static double K(double t) {
    return 60 * deg + 90 * deg * shape::P((t - 300) / 60) - 180 * deg * shape::P((t - 540) / 120) +
           360 * deg * shape::P((t - 800) / 180);
  }
  static double K_dot(double t) {
    return 90 * deg / 60 * shape::P_prime((t - 300) / 60) -
           180 * deg / 120 * shape::P_prime((t - 540) / 120) +
           360 * deg / 180 * shape::P_prime((t - 800) / 180);
  }

  /// Everything of B§2 at time t.
  kinematics at(double t) const {
    kinematics k;
    k.t = t;
    k.u = u(t);
    k.u_dot = u_dot(t);
    k.Fo = Fo(t);
    k.K = K(t);
    k.K_dot = K_dot(t);
    const jet pitch = pitch_wave.at(t, k.Fo);
    const jet roll = roll_wave.at(t, k.Fo);
    k.h = heave_wave.at(t, k.Fo);
    // psi = 0.5° + 2.5° exp(−((u − 7)/3)²) + pitch: the mean trim peaks at the 7 m/s hump.
    const double hump = 2.5 * deg * std::exp(-((k.u - 7) / 3) * ((k.u - 7) / 3));
    k.psi = 0.5 * deg + hump + pitch.x;
    k.psi_dot = hump * (-2 * (k.u - 7) / 9) * k.u_dot + pitch.x_dot;
    // theta = Fo atan(u K'/g) + roll: the coordinated bank when foil-borne.
    k.theta = k.Fo.x * std::atan(k.u * k.K_dot / g) + roll.x;
    const double cK = std::cos(k.K), sK = std::sin(k.K);
    k.v = vec3{k.u * cK, k.h.x_dot, k.u * sK};
    k.v_dot =
        vec3{k.u_dot * cK - k.u * k.K_dot * sK, k.h.x_ddot, k.u_dot * sK + k.u * k.K_dot * cK};
    return k;
  }
};

/// The derived truth of B§4 at one IMU sample: what the sensors see.
struct truth_sample {
  kinematics kin;
  double phi = 0, lambda = 0;  ///< integrated by the trapezoidal rule on the 100 Hz grid
  mat3 C;                      ///< C_K C_psi C_theta
  vec3 a_k;                    ///< eq. (5) with the true v, phi
  vec3 f;                      ///< specific force in NhE, f = v' + a^k
  vec3 W;                      ///< true accelerometer triad, W = Cᵀ f
  double omega_z = 0;          ///< true absolute z gyro rate (eq. 1 + Earth and transport rate)
  vec3 v_b;                    ///< velocity in body axes, Cᵀ v
  double alpha = 0;            ///< angle of attack, arcsin(v_b,y/|v|)
  double log = 0;              ///< speed-log truth, v_b,x
};

/// B§4 from the kinematics and the integrated position.
inline truth_sample derive_truth(const kinematics& kin, double phi, double lambda) {
  truth_sample s;
  s.kin = kin;
  s.phi = phi;
  s.lambda = lambda;
  s.C = C(kin.K, kin.psi, kin.theta);
  s.a_k = a_k(kin.v, phi);
  s.f = kin.v_dot + s.a_k;
  s.W = s.C.transpose() * s.f;
  const vec3 z_b = s.C.col(2);
  s.omega_z = kin.psi_dot * std::cos(kin.theta) +
              kin.K_dot * std::sin(kin.theta) * std::cos(kin.psi) +
              z_b.dot(Omega_ie(phi) + omega_en(kin.v, phi));
  s.v_b = s.C.transpose() * kin.v;
  s.alpha = std::asin(s.v_b[1] / kin.v.norm());
  s.log = s.v_b[0];
  return s;
}

/// Walks the 100 Hz grid t_k = k dt_imu, k = 0, 1, … of a trajectory (anything whose
/// `kinematics at(double t) const` gives B§2's kinematics: scenario, or cruise.hpp's
/// cruise_track), integrating phi and lambda by the trapezoidal rule (B§2) and deriving the truth
/// at every sample (B§4). One walk for every trajectory, so that the soak's cruise has FAST's
/// truth.
template <class Trajectory>
class truth_walk {
 public:
  explicit truth_walk(Trajectory path = {}) : trajectory_(path) {
    current_ = derive_truth(trajectory_.at(0.0), phi0, lambda0);
  }

  long long k() const { return k_; }
  double t() const { return static_cast<double>(k_) * dt_imu; }
  const truth_sample& sample() const { return current_; }
  const Trajectory& trajectory() const { return trajectory_; }

  /// Moves to t_{k+1}.
  void advance() {
    const truth_sample& prev = current_;
    const kinematics next = trajectory_.at(static_cast<double>(k_ + 1) * dt_imu);
    const double phi = prev.phi + 0.5 * dt_imu * (phi_dot(prev.kin.v) + phi_dot(next.v));
    // lambda' = v_E/(R cos phi) at each end, each with its own latitude.
    const double lambda =
        prev.lambda + 0.5 * dt_imu * (lambda_dot(prev.kin.v, prev.phi) + lambda_dot(next.v, phi));
    current_ = derive_truth(next, phi, lambda);
    ++k_;
  }

 private:
  Trajectory trajectory_;
  long long k_ = 0;
  truth_sample current_;
};

/// The truth of FAST, SLOW or CONST(U).
using truth_generator = truth_walk<scenario>;

}  // namespace hydrofoil
