// SPDX-License-Identifier: MIT
// Rotations in three dimensions (the group SO(3)) for kf's manifold states. A multiplicative, or
// error-state, Kalman filter carries an attitude as a unit quaternion (4 numbers, 3 degrees of
// freedom) and its error as a 3-vector δ: the state moves by q ⊞ δ = q ⊗ exp(δ) and differences
// are a ⊟ b = log(b* ⊗ a). This header gives those maps, the rotation-matrix forms, and the
// Jacobians of exp and log, written once as templates over the scalar T so that they also run on
// kf::dual numbers (an EKF then differentiates a model through them exactly).
//
// Conventions (they are the ones that surprise, so here they are exactly):
//   - a quaternion is a kf::vector<4, T> ordered (w, x, y, z): w the scalar part;
//   - the product is Hamilton's (i² = j² = k² = ijk = −1), p ⊗ q = (pw qw − pv·qv,
//     pw qv + qw pv + pv × qv);
//   - rotations are active: v' = q ⊗ (0, v) ⊗ q* = R(q) v, and q maps body to world
//     (v_world = R(q) v_body); R(p ⊗ q) = R(p) R(q);
//   - a rotation vector φ = θ u (axis u, angle θ, right-handed) has exp(φ) = (cos θ/2, sin θ/2 u);
//     log returns the φ with |φ| ≤ π, using q ≡ −q;
//   - perturbations are on the right, in the body frame: q ⊞ δ = q ⊗ exp(δ), and
//     exp(φ + δ) ≈ exp(φ) ⊗ exp(J_r(φ) δ) ≈ exp(J_l(φ) δ) ⊗ exp(φ), J_l(φ) = J_r(−φ).
// The formulas for the Jacobians are those of Solà, Deray and Atchuthan, "A micro Lie theory for
// state estimation in robotics" (2018), and of Barfoot, "State estimation for robotics" (2017).
//
// Numerics. Each function of θ = |φ| that divides by a power of θ is evaluated from θ² (so that
// √ is never taken of 0: for a dual number d√(φ·φ)/dφ at φ = 0 is 0·∞ = NaN), by a Taylor
// series below a threshold on θ² and by its closed form above it. Each threshold is chosen so
// that both sides are accurate to ≈ 1e-15 relative (a few ulps, measured against 34-digit
// references): see series_below and cancelling_series_below. The series also make the automatic
// derivatives at φ = 0 exact (∂ exp(φ)/∂φ at 0 is (0; ½ I) to the last bit).
// Arguments are plain kf::vector / kf::matrix (T is deduced from them), so an Eigen expression is
// evaluated first: `exp((phi + delta).eval())`. No heap, no exceptions: everything is fixed-size.
#pragma once

#include <cmath>

#include "kf/dual.hpp"
#include "kf/types.hpp"

/// Rotations in three dimensions (SO(3)) for manifold states: quaternions (w, x, y, z) and rotation
/// vectors, ⊞ and ⊟, their matrix forms and Jacobians, as templates that also run on kf::dual.
namespace kf::so3 {

namespace detail {

/// θ² below which the functions of θ that have no cancellation (sin θ/θ, (1 − cos θ)/θ² written
/// as 2 (sin(θ/2)/θ)², sin(θ/2)/θ, cos(θ/2), atan(x)/x) switch to their Taylor series. Their
/// closed forms are accurate at every θ > 0 (measured ≤ 6e-16 relative, absolute for sin θ/θ and
/// cos(θ/2) near π where they vanish), so the series only has to take over where the closed form
/// would divide 0 by 0 (and where a dual's √ would be 0·∞). The series stop at the θ⁴ term: the
/// first omitted one is at most θ⁶/5040 ≤ 2e-22 relative below θ² = 1e-6 (θ < 1e-3 rad), far
/// under half an ulp, so the two sides meet seamlessly (measured ≤ 1.1e-16 on the series side).
inline constexpr double series_below = 1e-6;

/// θ² below which (θ − sin θ)/θ³ and (1 − (θ/2) cot(θ/2))/θ² switch to their Taylor series.
/// Their closed forms cancel, with relative errors ≈ 3ε/θ² and ≈ 12ε/θ² (measured 1.1e-15 and
/// 5.3e-15 for θ² in [0.5, 1]); from θ² = 4 (θ = 2 rad) on, the measured worst errors are 4.5e-16
/// and 7.6e-16, so the closed forms are used there. Below, the series are summed until the
/// omitted tail is < u/16 at θ² = 4, u = 2⁻⁵³ (11 and 18 terms; measured ≤ 1.4e-16).
inline constexpr double cancelling_series_below = 4;

/// c₀ + c₁ x + … + c_{N−1} x^{N−1} by Horner's rule.
template <class T, int N>
T horner(const T& x, const double (&c)[N]) {
  T r = T(c[N - 1]);
  for (int i = N - 2; i >= 0; --i) r = r * x + T(c[i]);
  return r;
}

template <class T>
vector<3, T> cross(const vector<3, T>& a, const vector<3, T>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

template <class T>
T squared_norm(const vector<3, T>& v) {
  return v[0] * v[0] + v[1] * v[1] + v[2] * v[2];
}

/// cos(θ/2) and sin(θ/2)/θ: the scalar part and the factor of φ in exp(φ).
template <class T>
struct half_angle_coefficients {
  T cos_half;
  T sin_half_over_theta;
};

template <class T>
half_angle_coefficients<T> half_angle(const T& theta2) {
  if (theta2 < series_below) {
    constexpr double cos_half[] = {1.0, -1.0 / 8, 1.0 / 384};             // (−1)ᵏ/(4ᵏ (2k)!)
    constexpr double sin_half_over[] = {1.0 / 2, -1.0 / 48, 1.0 / 3840};  // (−1)ᵏ/(2·4ᵏ (2k+1)!)
    return {horner(theta2, cos_half), horner(theta2, sin_half_over)};
  }
  using std::sqrt;
  const T theta = sqrt(theta2);
  const auto [s, c] = sin_cos(T(0.5) * theta);
  return {c, s / theta};
}

/// sin θ/θ and (1 − cos θ)/θ²: the coefficients of Φ and Φ² in Rodrigues' formula and (the
/// second) in the Jacobians. (1 − cos θ)/θ² is computed as 2 (sin(θ/2)/θ)², free of the
/// cancellation in 1 − cos θ.
template <class T>
struct rodrigues_coefficients {
  T a;  ///< sin θ / θ
  T b;  ///< (1 − cos θ) / θ²
};

template <class T>
rodrigues_coefficients<T> rodrigues(const T& theta2) {
  if (theta2 < series_below) {
    constexpr double a[] = {1.0, -1.0 / 6, 1.0 / 120};       // (−1)ᵏ/(2k+1)!
    constexpr double b[] = {1.0 / 2, -1.0 / 24, 1.0 / 720};  // (−1)ᵏ/(2k+2)!
    return {horner(theta2, a), horner(theta2, b)};
  }
  using std::sin, std::sqrt;
  const T theta = sqrt(theta2);
  const T r = sin(T(0.5) * theta) / theta;  // sin(θ/2)/θ
  return {sin(theta) / theta, T(2) * r * r};
}

/// (θ − sin θ)/θ³, the coefficient of Φ² in J_r and J_l.
template <class T>
T theta_minus_sin_over_cube(const T& theta2) {
  if (theta2 < cancelling_series_below) {
    constexpr double c[] = {// (−1)ᵏ/(2k+3)!, k = 0…10
                            1.0 / 6,
                            -1.0 / 120,
                            1.0 / 5040,
                            -1.0 / 362880,
                            1.0 / 39916800,
                            -1.0 / 6227020800,
                            1.0 / 1307674368000,
                            -1.0 / 355687428096000,
                            8.22063524662433e-18,
                            -1.9572941063391263e-20,
                            3.868170170630684e-23};
    return horner(theta2, c);
  }
  using std::sin, std::sqrt;
  const T theta = sqrt(theta2);
  return (theta - sin(theta)) / (theta * theta * theta);
}

/// 1/θ² − (1 + cos θ)/(2θ sin θ) = (1 − (θ/2) cot(θ/2))/θ², the coefficient of Φ² in J_r⁻¹ and
/// J_l⁻¹. Its series is Σ |B₂ₖ|/(2k)! θ^(2k−2) (Bernoulli numbers), convergent for θ < 2π.
template <class T>
T inverse_jacobian_coefficient(const T& theta2) {
  if (theta2 < cancelling_series_below) {
    constexpr double d[] = {// |B₂ₖ|/(2k)!, k = 1…18, rounded to nearest
                            1.0 / 12,
                            1.0 / 720,
                            1.0 / 30240,
                            1.0 / 1209600,
                            1.0 / 47900160,
                            5.284190138687493e-10,
                            1.3382536530684679e-11,
                            3.3896802963225827e-13,
                            8.586062056277845e-15,
                            2.174868698558062e-16,
                            5.5090028283602295e-18,
                            1.3954464685812522e-19,
                            3.534707039629467e-21,
                            8.953517427037546e-23,
                            2.267952452337683e-24,
                            5.744790668872202e-26,
                            1.455172475614865e-27,
                            3.6859949406653103e-29};
    return horner(theta2, d);
  }
  using std::sqrt;
  const T theta = sqrt(theta2);
  const T half = T(0.5) * theta;
  const auto [s, c] = sin_cos(half);
  return (T(1) - half * c / s) / (theta * theta);
}

/// atan2(n, w)/n for n = √n2 and w ≥ 0: the angle of the point (w, n) divided by n. log uses it
/// with the half-angle cosine and sine of a quaternion (φ = 2 atan2(|v|, w)/|v| · v), log_matrix
/// with cos θ and sin θ. Below x² = n²/w² = 1e-6 (θ < 2e-3 rad for a quaternion, θ < 1e-3 for a
/// matrix) it is (1/w) atan(x)/x from its series, whose first omitted term x⁶/7 is ≤ 1.5e-19.
template <class T>
T atan2_over(const T& n2, const T& w) {
  if (n2 < series_below * (w * w)) {
    constexpr double atan_over[] = {1.0, -1.0 / 3, 1.0 / 5};  // atan(x)/x = Σ (−1)ᵏ x²ᵏ/(2k+1)
    return horner(n2 / (w * w), atan_over) / w;
  }
  using std::atan2, std::sqrt;
  const T n = sqrt(n2);
  return atan2(n, w) / n;
}

}  // namespace detail

// ---------------------------------------------------------------------------------------------
// The Lie algebra: 3-vectors and skew-symmetric matrices.

/// The skew-symmetric matrix [v]× with [v]× a = v × a.
template <class T>
matrix<3, 3, T> hat(const vector<3, T>& v) {
  const T zero(0);
  return matrix<3, 3, T>{{zero, -v[2], v[1]}, {v[2], zero, -v[0]}, {-v[1], v[0], zero}};
}

/// The vector of the skew-symmetric part ½(Ω − Ωᵀ) of Ω: the inverse of hat, vee([v]×) = v.
template <class T>
vector<3, T> vee(const matrix<3, 3, T>& Omega) {
  return {T(0.5) * (Omega(2, 1) - Omega(1, 2)), T(0.5) * (Omega(0, 2) - Omega(2, 0)),
          T(0.5) * (Omega(1, 0) - Omega(0, 1))};
}

// ---------------------------------------------------------------------------------------------
// Quaternions.

/// The identity rotation (1, 0, 0, 0).
template <class T = double>
vector<4, T> identity() {
  return {T(1), T(0), T(0), T(0)};
}

/// The Hamilton product p ⊗ q: rotate by q, then by p (R(p ⊗ q) = R(p) R(q)).
template <class T>
vector<4, T> multiply(const vector<4, T>& p, const vector<4, T>& q) {
  return {p[0] * q[0] - p[1] * q[1] - p[2] * q[2] - p[3] * q[3],
          p[0] * q[1] + p[1] * q[0] + p[2] * q[3] - p[3] * q[2],
          p[0] * q[2] - p[1] * q[3] + p[2] * q[0] + p[3] * q[1],
          p[0] * q[3] + p[1] * q[2] - p[2] * q[1] + p[3] * q[0]};
}

/// q* = (w, −x, −y, −z): the inverse of a unit quaternion.
template <class T>
vector<4, T> conjugate(const vector<4, T>& q) {
  return {q[0], -q[1], -q[2], -q[3]};
}

/// q/|q|. q must not be zero.
template <class T>
vector<4, T> normalized(const vector<4, T>& q) {
  using std::sqrt;
  return q / sqrt(q.squaredNorm());
}

/// R(q) v = vec(q ⊗ (0, v) ⊗ q*), for a unit q, as v + w t + u × t with u = vec(q), t = 2 u × v.
template <class T>
vector<3, T> rotate(const vector<4, T>& q, const vector<3, T>& v) {
  const vector<3, T> u{q[1], q[2], q[3]};
  const vector<3, T> t = T(2) * detail::cross(u, v);
  return v + q[0] * t + detail::cross(u, t);
}

/// The rotation matrix R(q) of a unit quaternion: v' = R v is the rotation q ⊗ v ⊗ q*.
template <class T>
matrix<3, 3, T> to_rotation_matrix(const vector<4, T>& q) {
  const T &w = q[0], &x = q[1], &y = q[2], &z = q[3];
  const T xx = x * x, yy = y * y, zz = z * z;
  const T xy = x * y, xz = x * z, yz = y * z, wx = w * x, wy = w * y, wz = w * z;
  return matrix<3, 3, T>{{T(1) - T(2) * (yy + zz), T(2) * (xy - wz), T(2) * (xz + wy)},
                         {T(2) * (xy + wz), T(1) - T(2) * (xx + zz), T(2) * (yz - wx)},
                         {T(2) * (xz - wy), T(2) * (yz + wx), T(1) - T(2) * (xx + yy)}};
}

/// The unit quaternion of a rotation matrix, with w ≥ 0, by Shepperd's method (1978): of 4w², 4x²,
/// 4y², 4z² (= 1 + tr R, 1 + 2Rᵢᵢ − tr R) the largest, which is ≥ 1, gives its component by a
/// square root and the other three by division, so no square root is taken of a small, cancelled
/// number. The result is normalised. (S. W. Shepperd, J. Guidance and Control 1(3), 1978.)
template <class T>
vector<4, T> from_rotation_matrix(const matrix<3, 3, T>& R) {
  using std::sqrt;
  const T trace = R(0, 0) + R(1, 1) + R(2, 2);
  vector<4, T> q;
  if (trace >= R(0, 0) && trace >= R(1, 1) && trace >= R(2, 2)) {
    const T r = sqrt(T(1) + trace);  // 2|w|
    const T s = T(0.5) / r;
    q = {T(0.5) * r, (R(2, 1) - R(1, 2)) * s, (R(0, 2) - R(2, 0)) * s, (R(1, 0) - R(0, 1)) * s};
  } else if (R(0, 0) >= R(1, 1) && R(0, 0) >= R(2, 2)) {
    const T r = sqrt(T(1) + R(0, 0) - R(1, 1) - R(2, 2));  // 2|x|
    const T s = T(0.5) / r;
    q = {(R(2, 1) - R(1, 2)) * s, T(0.5) * r, (R(0, 1) + R(1, 0)) * s, (R(0, 2) + R(2, 0)) * s};
  } else if (R(1, 1) >= R(2, 2)) {
    const T r = sqrt(T(1) - R(0, 0) + R(1, 1) - R(2, 2));  // 2|y|
    const T s = T(0.5) / r;
    q = {(R(0, 2) - R(2, 0)) * s, (R(0, 1) + R(1, 0)) * s, T(0.5) * r, (R(1, 2) + R(2, 1)) * s};
  } else {
    const T r = sqrt(T(1) - R(0, 0) - R(1, 1) + R(2, 2));  // 2|z|
    const T s = T(0.5) / r;
    q = {(R(1, 0) - R(0, 1)) * s, (R(0, 2) + R(2, 0)) * s, (R(1, 2) + R(2, 1)) * s, T(0.5) * r};
  }
  if (q[0] < T(0)) q = -q;
  return normalized(q);
}

// ---------------------------------------------------------------------------------------------
// The exponential and the logarithm.

/// exp(φ) = (cos θ/2, sin(θ/2)/θ · φ), θ = |φ|: the unit quaternion of the rotation by θ about
/// φ/θ. For |φ| > π the result has w < 0 (it is still the rotation exp(φ)).
template <class T>
vector<4, T> exp(const vector<3, T>& phi) {
  const auto k = detail::half_angle(detail::squared_norm(phi));
  return {k.cos_half, k.sin_half_over_theta * phi[0], k.sin_half_over_theta * phi[1],
          k.sin_half_over_theta * phi[2]};
}

/// log(q): the rotation vector φ with |φ| ≤ π and exp(φ) ≡ q. As q and −q are one rotation, q is
/// first taken with w ≥ 0; then θ/2 = atan2(|v|, w) (accurate at every angle, where acos(w) loses
/// half the digits near 0 and π) and φ = 2 atan2(|v|, w)/|v| · v. Any non-zero q is accepted: the
/// result is the log of q/|q|.
template <class T>
vector<3, T> log(const vector<4, T>& q) {
  vector<3, T> v{q[1], q[2], q[3]};
  T w = q[0];
  if (w < T(0)) {
    w = -w;
    v = -v;
  }
  return T(2) * detail::atan2_over(detail::squared_norm(v), w) * v;
}

/// exp([φ]×) by Rodrigues' formula, I + (sin θ/θ) Φ + ((1 − cos θ)/θ²) Φ², Φ = [φ]×. Equal to
/// to_rotation_matrix(exp(φ)).
template <class T>
matrix<3, 3, T> exp_matrix(const vector<3, T>& phi) {
  const auto k = detail::rodrigues(detail::squared_norm(phi));
  const matrix<3, 3, T> Phi = hat(phi);
  return matrix<3, 3, T>::Identity() + k.a * Phi + k.b * (Phi * Phi);
}

/// The rotation vector φ, |φ| ≤ π, of a rotation matrix. With cos θ = (tr R − 1)/2 and
/// ω = vee(R) = sin θ · u: for θ ≤ π/2, φ = atan2(|ω|, cos θ)/|ω| · ω. Near π, ω vanishes and its
/// direction is lost to rounding, so for θ > π/2 the axis comes from the symmetric part,
/// (R + Rᵀ)/2 − cos θ I = (1 − cos θ) u uᵀ, through its largest diagonal entry (≥ (1 − cos θ)/3),
/// with the sign that makes u·ω ≥ 0. At θ = π exactly either sign is the rotation.
template <class T>
vector<3, T> log_matrix(const matrix<3, 3, T>& R) {
  using std::atan2, std::sqrt;
  const T c = T(0.5) * (R(0, 0) + R(1, 1) + R(2, 2) - T(1));
  const vector<3, T> omega = vee(R);
  const T s2 = detail::squared_norm(omega);
  if (c >= T(0)) return detail::atan2_over(s2, c) * omega;
  const T one_minus_c = T(1) - c;
  int i = 0;
  if (R(1, 1) > R(i, i)) i = 1;
  if (R(2, 2) > R(i, i)) i = 2;
  vector<3, T> u;
  const T ui = sqrt((R(i, i) - c) / one_minus_c);
  const T scale = T(1) / (one_minus_c * ui);
  for (int j = 0; j < 3; ++j) u[j] = j == i ? ui : T(0.5) * (R(i, j) + R(j, i)) * scale;
  if (u[0] * omega[0] + u[1] * omega[1] + u[2] * omega[2] < T(0)) u = -u;
  return atan2(sqrt(s2), c) * u;
}

// ---------------------------------------------------------------------------------------------
// Jacobians of the exponential.

/// The right Jacobian: exp(φ + δ) ≈ exp(φ) ⊗ exp(J_r(φ) δ) for small δ.
/// J_r(φ) = I − ((1 − cos θ)/θ²) Φ + ((θ − sin θ)/θ³) Φ², Φ = [φ]×.
template <class T>
matrix<3, 3, T> right_jacobian(const vector<3, T>& phi) {
  const T theta2 = detail::squared_norm(phi);
  const T b = detail::rodrigues(theta2).b;
  const T c = detail::theta_minus_sin_over_cube(theta2);
  const matrix<3, 3, T> Phi = hat(phi);
  return matrix<3, 3, T>::Identity() - b * Phi + c * (Phi * Phi);
}

/// The inverse of the right Jacobian: log(exp(φ) ⊗ exp(δ)) ≈ φ + J_r⁻¹(φ) δ.
/// J_r⁻¹(φ) = I + ½ Φ + (1/θ² − (1 + cos θ)/(2θ sin θ)) Φ², defined for θ < 2π.
template <class T>
matrix<3, 3, T> right_jacobian_inverse(const vector<3, T>& phi) {
  const T d = detail::inverse_jacobian_coefficient(detail::squared_norm(phi));
  const matrix<3, 3, T> Phi = hat(phi);
  return matrix<3, 3, T>::Identity() + T(0.5) * Phi + d * (Phi * Phi);
}

/// The left Jacobian: exp(φ + δ) ≈ exp(J_l(φ) δ) ⊗ exp(φ). J_l(φ) = J_r(−φ) = R(φ) J_r(φ).
template <class T>
matrix<3, 3, T> left_jacobian(const vector<3, T>& phi) {
  return right_jacobian<T>(-phi);
}

/// The inverse of the left Jacobian: log(exp(δ) ⊗ exp(φ)) ≈ φ + J_l⁻¹(φ) δ. J_l⁻¹(φ) = J_r⁻¹(−φ).
template <class T>
matrix<3, 3, T> left_jacobian_inverse(const vector<3, T>& phi) {
  return right_jacobian_inverse<T>(-phi);
}

// ---------------------------------------------------------------------------------------------
// The manifold operations of a filter.

/// q ⊞ δ = q ⊗ exp(δ), normalised: a right (body-frame) perturbation of the attitude. The
/// normalisation keeps |q| = 1 to rounding however many steps are taken.
template <class T>
vector<4, T> boxplus(const vector<4, T>& q, const vector<3, T>& delta) {
  return normalized(multiply(q, exp(delta)));
}

/// a ⊟ b = log(b* ⊗ a): the body-frame rotation vector from b to a, |a ⊟ b| ≤ π, so that
/// (q ⊞ δ) ⊟ q = δ for |δ| < π and b ⊞ (a ⊟ b) ≡ a.
template <class T>
vector<3, T> boxminus(const vector<4, T>& a, const vector<4, T>& b) {
  return log(multiply(conjugate(b), a));
}

}  // namespace kf::so3
