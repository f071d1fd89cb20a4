// SPDX-License-Identifier: MIT
// Tests of kf/so3.hpp, the rotations of kf's manifold states: the conventions (Hamilton, active,
// body to world), exp and log as inverses at every angle from 0 to π (quaternions with w < 0
// too), the rotation-matrix forms against the quaternion forms, compositions, the accuracy of
// every series/closed-form coefficient on both sides of its threshold, the four Jacobians of exp
// against central differences and automatic differentiation, exact automatic derivatives at the
// identity, and ⊞/⊟ as an error-state filter uses them.
#include "kf/so3.hpp"

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <limits>
#include <numbers>
#include <string>
#include <vector>

#include "kf/autodiff.hpp"
#include "kf/dual.hpp"
#include "kf/numeric_jacobian.hpp"
#include "kf/random.hpp"
#include "support/eigen_doctest.hpp"

namespace {

namespace so3 = kf::so3;
using kf::testing::near;
using kf::testing::relative_distance;

constexpr double pi = std::numbers::pi;
constexpr double eps = std::numeric_limits<double>::epsilon();  // 2.2e-16

// ---------------------------------------------------------------------------------------------
// Tolerances.

/// A unit-scale vector (a unit quaternion, a rotated unit vector) a few dozen roundings from its
/// reference. Measured worst 5.8e-16 (Shepperd's round trip); 2e-15 leaves a factor of three.
constexpr double rounding_abs = 2e-15;
/// A 3 × 3 matrix in the Frobenius norm (nine entries, each a sum of products with errors of a
/// few ε): R(p ⊗ q) against R(p) R(q), RᵀR − I, J J⁻¹ − I. Measured worst 3.1e-15 (RᵀR − I).
constexpr double matrix_abs = 1e-14;
/// Relative to the size of a rotation vector (log∘exp, log_matrix∘exp_matrix): the quaternion
/// and the matrix forms keep relative accuracy at small angles, where θ comes from a series.
/// Measured worst 7.6e-16.
constexpr double rounding_rel = 2e-15;
/// A rotation vector of size up to π that has passed through q* ⊗ q (⊟∘⊞): that product is the
/// identity only to ≈ ε absolute, so a tiny δ comes back to ≈ ε, not to ε|δ|. Measured 1.0e-15.
constexpr double tangent_abs = pi * rounding_rel;
/// The claim of kf/so3.hpp: every coefficient, on either side of its series threshold, is
/// accurate to ≈ 1e-15 relative (a few ulps). Measured worst 5.9e-16 here (the closed form of
/// (1 − (θ/2) cot(θ/2))/θ² just above θ² = 4; 7.6e-16 against 34-digit references).
constexpr double coefficient_rel = 1e-15;
/// Central differences of a smooth map with kf::numeric_jacobian's step h ≈ ∛ε: truncation
/// O(h²) and rounding O(ε/h), both ≈ ε^(2/3) ≈ 4e-11 times the map's scale (≤ π here) and
/// curvature. Measured worst 1.05e-10 (θ ≈ 3.09).
constexpr double central_difference_abs = 1e-9;
/// Automatic derivatives (3 × 3 or 4 × 3, Frobenius) against closed forms: AD is exact up to
/// rounding, so this is the rounding of two orders of operation. Measured worst 9.1e-16.
constexpr double ad_abs = 4e-15;
/// |log q| ≤ π, up to the rounding of θ = 2 atan2(|v|, w) and of the norm that measures φ.
constexpr double pi_rounded = pi * (1 + 4 * eps);
/// Single precision: ε_float ≈ 1.2e-7 and a few tens of roundings. Measured worst 2.5e-7.
constexpr double float_rel = 2e-6;
/// The norm of a quaternion after each of 10⁶ ⊞ steps: the spec's bound.
constexpr double norm_drift_abs = 1e-12;
/// The same, as tight as the normalisation makes it: |q/|q|| is 1 to a couple of roundings at
/// every step (measured 2.2e-16). Without the normalisation the drift over those 10⁶ steps was
/// measured at 3.8e-14, inside the spec's bound, so it is this bound that shows it is there.
constexpr double norm_rounding_abs = 4 * eps;

// ---------------------------------------------------------------------------------------------
// Samples.

/// The angles where a branch switches or a formula degrades: 0, deep in the small-angle series,
/// both sides of the series thresholds θ² = 1e-6 (θ = 1e-3) and θ² = 4 (θ = 2), π/2, and up to
/// π (exclusive here; θ = π, where log is defined only up to sign, is tested on its own).
const std::vector<double> edge_angles = {0.0,
                                         1e-12,
                                         1e-8,
                                         1e-4,
                                         1e-3 * (1 - 1e-12),
                                         1e-3 * (1 + 1e-12),
                                         0.1,
                                         1.0,
                                         pi / 2,
                                         2.0 * (1 - 1e-12),
                                         2.0 * (1 + 1e-12),
                                         3.0,
                                         pi - 1e-3,
                                         pi - 1e-6};

/// Axes: the three coordinate axes (which make the matrix forms' zero entries exact zeros) and
/// two skew ones.
std::vector<kf::vector<3>> axes() {
  return {kf::vector<3>::UnitX(), kf::vector<3>::UnitY(), kf::vector<3>::UnitZ(),
          kf::vector<3>(1, 1, 1).normalized(), kf::vector<3>(-0.3, 0.8, -0.52).normalized()};
}

kf::vector<3> random_axis(kf::random_generator& rng) {
  const kf::vector<3> u{rng.normal(), rng.normal(), rng.normal()};
  return u / u.norm();
}

/// A uniformly distributed rotation: a normalised 4-vector of standard normals. Half of them have
/// w < 0.
kf::vector<4> random_quaternion(kf::random_generator& rng) {
  const kf::vector<4> q{rng.normal(), rng.normal(), rng.normal(), rng.normal()};
  return q / q.norm();
}

/// Rotation vectors: every edge angle about every axis, then `random` ones with uniform angles in
/// [0, max_angle) about random axes.
std::vector<kf::vector<3>> rotation_vectors(int random, double max_angle = pi) {
  std::vector<kf::vector<3>> phis;
  for (const double theta : edge_angles)
    for (const auto& u : axes()) phis.push_back(theta * u);
  kf::random_generator rng(20261217);
  for (int i = 0; i < random; ++i) phis.push_back(max_angle * rng.uniform() * random_axis(rng));
  return phis;
}

/// The largest error of a sweep and the angle where it occurred: one CHECK per sweep reports the
/// worst case (run with -s to see the measured values). A NaN error sticks.
struct worst_error {
  double value = 0;
  double angle = 0;
  void record(double error, double theta) {
    if (std::isnan(value)) return;
    if (!(error <= value)) {
      value = error;
      angle = theta;
    }
  }
};

/// The distance of two quaternions as rotations: q and −q are one rotation.
double rotation_distance(const kf::vector<4>& a, const kf::vector<4>& b) {
  return std::min((a - b).norm(), (a + b).norm());
}

/// The left-multiplication matrix L(q): q ⊗ p = L(q) p.
kf::matrix<4, 4> left_matrix(const kf::vector<4>& q) {
  return kf::matrix<4, 4>{{q[0], -q[1], -q[2], -q[3]},
                          {q[1], q[0], -q[3], q[2]},
                          {q[2], q[3], q[0], -q[1]},
                          {q[3], -q[2], q[1], q[0]}};
}

/// A 3 × 3 matrix as the 9-vector of its columns, for kf::jacobian.
template <class T>
kf::vector<9, T> flatten(const kf::matrix<3, 3, T>& m) {
  return Eigen::Map<const kf::vector<9, T>>(m.data());
}

template <class V>
using scalar_t = kf::scalar_of<V>;

}  // namespace

// =============================================================================================
// Conventions

TEST_CASE("hat(v) is the cross-product matrix, skew-symmetric, and vee inverts it exactly") {
  kf::random_generator rng(1);
  for (int i = 0; i < 100; ++i) {
    const kf::vector<3> v{rng.normal(), rng.normal(), rng.normal()};
    const kf::vector<3> a{rng.normal(), rng.normal(), rng.normal()};
    CHECK(near(so3::hat(v) * a, v.cross(a), 0, 2 * eps));
    CHECK((so3::hat(v) + so3::hat(v).transpose()).isZero(0));
    CHECK(so3::vee(so3::hat(v)) == v);
  }
}

TEST_CASE("quaternions are (w, x, y, z) with Hamilton's product: ij = k, jk = i, ki = j, i² = −1") {
  const kf::vector<4> one{1, 0, 0, 0}, i{0, 1, 0, 0}, j{0, 0, 1, 0}, k{0, 0, 0, 1};
  CHECK(so3::multiply(i, j) == k);
  CHECK(so3::multiply(j, k) == i);
  CHECK(so3::multiply(k, i) == j);
  CHECK(so3::multiply(j, i) == -k);
  CHECK(so3::multiply(i, i) == -one);
  CHECK(so3::multiply(so3::multiply(i, j), k) == -one);
  CHECK(so3::identity() == one);
  CHECK(so3::conjugate(kf::vector<4>(1, 2, 3, 4)) == kf::vector<4>(1, -2, -3, -4));
}

TEST_CASE("rotations are active and right-handed, and q maps body to world") {
  // A vehicle yawed by +90° about the world's z (up): its body x axis (forward) points along the
  // world's y, and R(q) has the body axes as its columns.
  const kf::vector<4> q = so3::exp(kf::vector<3>(0, 0, pi / 2));
  CHECK(near(q, kf::vector<4>(std::sqrt(0.5), 0, 0, std::sqrt(0.5)), 0, 2 * eps));
  CHECK(near(so3::rotate(q, kf::vector<3>::UnitX().eval()), kf::vector<3>::UnitY(), 0, 2 * eps));
  const kf::matrix<3, 3> R_expected{{0, -1, 0}, {1, 0, 0}, {0, 0, 1}};
  CHECK(near(so3::to_rotation_matrix(q), R_expected, 0, 4 * eps));
  CHECK(near(so3::exp_matrix(kf::vector<3>(0, 0, pi / 2)), R_expected, 0, 4 * eps));

  // exp(θu) = (cos θ/2, sin θ/2 u).
  const kf::vector<3> u = kf::vector<3>(-0.3, 0.8, -0.52).normalized();
  const kf::vector<4> q1 = so3::exp((1.2 * u).eval());
  CHECK(near(q1[0], std::cos(0.6), 0, 2 * eps));
  CHECK(near(q1.tail<3>(), std::sin(0.6) * u, 0, 2 * eps));

  // p ⊗ q rotates by q first, then by p: R(p ⊗ q) = R(p) R(q).
  const kf::vector<4> p = so3::exp(kf::vector<3>(pi / 2, 0, 0));
  const kf::vector<3> v(0.3, -1.1, 2.0);
  CHECK(near(so3::rotate(so3::multiply(p, q), v), so3::rotate(p, so3::rotate(q, v)), 0, 8 * eps));
  CHECK(near(so3::rotate(so3::multiply(p, q), kf::vector<3>::UnitX().eval()),
             kf::vector<3>::UnitZ(), 0, 4 * eps));
}

// =============================================================================================
// exp and log

TEST_CASE("log inverts exp for |φ| < π, at the edge angles and on random rotation vectors") {
  CHECK(so3::log(so3::exp(kf::vector<3>::Zero().eval())) == kf::vector<3>::Zero());
  worst_error worst;
  for (const auto& phi : rotation_vectors(20000)) {
    worst.record(relative_distance(so3::log(so3::exp(phi)), phi), phi.norm());
  }
  INFO("worst at θ = " << worst.angle);
  CHECK(worst.value <= rounding_rel);
}

TEST_CASE("exp inverts log on unit quaternions, w < 0 included, up to the sign q ≡ −q") {
  worst_error worst;
  worst_error worst_sign;  // exp(log q) is q itself when w ≥ 0 and −q when w < 0
  int negative_w = 0, beyond_pi = 0;
  kf::random_generator rng(2);
  std::vector<kf::vector<4>> qs;
  for (int i = 0; i < 20000; ++i) qs.push_back(random_quaternion(rng));
  for (const double theta : edge_angles)
    for (const auto& u : axes()) {
      const kf::vector<4> q{std::cos(theta / 2), std::sin(theta / 2) * u[0],
                            std::sin(theta / 2) * u[1], std::sin(theta / 2) * u[2]};
      qs.push_back(q);
      qs.push_back(-q);
    }
  for (const auto& q : qs) {
    const kf::vector<3> phi = so3::log(q);
    const kf::vector<4> back = so3::exp(phi);
    const double theta = phi.norm();
    beyond_pi += !(theta <= pi_rounded);
    worst.record(rotation_distance(back, q), theta);
    worst_sign.record((back - (q[0] < 0 ? -q : q)).norm(), theta);
    negative_w += q[0] < 0;
  }
  CHECK(negative_w > 10000);  // the w < 0 branch was exercised
  CHECK(beyond_pi == 0);
  INFO("worst at θ = " << worst.angle << ", with the sign at θ = " << worst_sign.angle);
  CHECK(worst.value <= rounding_abs);
  CHECK(worst_sign.value <= rounding_abs);
}

TEST_CASE("at θ = π, log gives ±π u, |φ| ≤ π, and exp of it is the same rotation") {
  for (const auto& u : axes()) {
    CAPTURE(u);
    // exp(π u) has w = cos(π/2) ≈ 6e-17 > 0; the others are the half-turn written with w exactly
    // ±0 or slightly negative, which log must fold back to |φ| ≤ π.
    const kf::vector<4> half_turns[] = {
        so3::exp((pi * u).eval()), kf::vector<4>(0.0, u[0], u[1], u[2]),
        kf::vector<4>(-0.0, u[0], u[1], u[2]), kf::vector<4>(-1e-17, u[0], u[1], u[2]),
        kf::vector<4>(1e-17, -u[0], -u[1], -u[2])};
    for (const auto& q : half_turns) {
      const kf::vector<3> phi = so3::log(q);
      CHECK(phi.norm() <= pi_rounded);
      CHECK(std::min((phi - pi * u).norm(), (phi + pi * u).norm()) <= pi * rounding_rel);
      CHECK(rotation_distance(so3::exp(phi), q) <= rounding_abs);
    }
  }
}

TEST_CASE("log does not depend on the sign of q, and ignores its norm") {
  kf::random_generator rng(3);
  worst_error worst;
  for (int i = 0; i < 2000; ++i) {
    const kf::vector<4> q = random_quaternion(rng);
    const kf::vector<3> phi = so3::log(q);
    worst.record(relative_distance(so3::log((-q).eval()), phi), phi.norm());
    worst.record(relative_distance(so3::log((3.7 * q).eval()), phi), phi.norm());
  }
  CHECK(worst.value <= rounding_rel);
}

// =============================================================================================
// Matrix forms

TEST_CASE("exp_matrix(φ) is R(exp(φ)), a rotation: RᵀR = I and det R = 1") {
  worst_error same, orthogonal;
  for (const auto& phi : rotation_vectors(5000, 4.0)) {  // past π too: both are 2π-periodic
    const kf::matrix<3, 3> R = so3::exp_matrix(phi);
    same.record((R - so3::to_rotation_matrix(so3::exp(phi))).norm(), phi.norm());
    orthogonal.record((R.transpose() * R - kf::matrix<3, 3>::Identity()).norm(), phi.norm());
    orthogonal.record(std::abs(R.determinant() - 1), phi.norm());
  }
  INFO("worst at θ = " << same.angle << " and " << orthogonal.angle);
  CHECK(same.value <= matrix_abs);
  CHECK(orthogonal.value <= matrix_abs);
}

TEST_CASE("from_rotation_matrix inverts to_rotation_matrix up to sign, in each Shepperd branch") {
  kf::random_generator rng(4);
  std::vector<kf::vector<4>> qs;
  for (int i = 0; i < 20000; ++i) qs.push_back(random_quaternion(rng));
  // Each component in turn the largest (the four branches), including exact half-turns (w = 0)
  // and quaternions whose two largest components tie.
  for (int largest = 0; largest < 4; ++largest)
    for (const double small : {0.0, 1e-9, 0.1, 0.49}) {
      kf::vector<4> q = kf::vector<4>::Constant(small);
      q[largest] = 1;
      qs.push_back(q.normalized());
      q[(largest + 1) % 4] = -1;
      qs.push_back(q.normalized());
    }
  worst_error worst;
  int negative_w = 0;
  for (const auto& q : qs) {
    const kf::vector<4> back = so3::from_rotation_matrix(so3::to_rotation_matrix(q));
    negative_w += back[0] < 0;
    worst.record(rotation_distance(back, q), 2 * std::atan2(q.tail<3>().norm(), std::abs(q[0])));
  }
  CHECK(negative_w == 0);  // the result is the one with w ≥ 0
  INFO("worst at θ = " << worst.angle);
  CHECK(worst.value <= rounding_abs);
}

TEST_CASE("log_matrix inverts exp_matrix at every angle below π, the axis recovered near π") {
  // Near π the antisymmetric part of R is sin θ ≈ 1e-6 and carries its axis only to ε/1e-6
  // ≈ 2e-10; log_matrix takes the axis from R + Rᵀ, so the result stays at rounding level.
  worst_error worst;
  for (const auto& phi : rotation_vectors(20000)) {
    worst.record(relative_distance(so3::log_matrix(so3::exp_matrix(phi)), phi), phi.norm());
  }
  INFO("worst at θ = " << worst.angle);
  CHECK(worst.value <= rounding_rel);
}

TEST_CASE("log_matrix of a half-turn is ±π u, and log_matrix(R) = log(from_rotation_matrix(R))") {
  for (const auto& u : axes()) {
    CAPTURE(u);
    const kf::matrix<3, 3> half_turns[] = {
        so3::exp_matrix((pi * u).eval()),
        (2 * u * u.transpose() - kf::matrix<3, 3>::Identity()).eval()};  // exactly symmetric
    for (const auto& R : half_turns) {
      const kf::vector<3> phi = so3::log_matrix(R);
      CHECK(phi.norm() <= pi_rounded);
      CHECK(std::min((phi - pi * u).norm(), (phi + pi * u).norm()) <= pi * rounding_rel);
      CHECK(near(so3::exp_matrix(phi), R, matrix_abs, 0));
    }
  }
  kf::random_generator rng(5);
  worst_error worst;
  for (int i = 0; i < 5000; ++i) {
    const kf::matrix<3, 3> R = so3::to_rotation_matrix(random_quaternion(rng));
    const kf::vector<3> phi = so3::log_matrix(R);
    worst.record(relative_distance(phi, so3::log(so3::from_rotation_matrix(R))), phi.norm());
  }
  CHECK(worst.value <= rounding_rel);
}

// =============================================================================================
// Compositions

TEST_CASE("R(p ⊗ q) = R(p) R(q), rotate(q, v) = R(q) v = vec(q ⊗ (0, v) ⊗ q*), q ⊗ q* = 1") {
  kf::random_generator rng(6);
  worst_error product, rotation, inverse, one_parameter;
  for (int i = 0; i < 5000; ++i) {
    const kf::vector<4> p = random_quaternion(rng), q = random_quaternion(rng);
    const kf::vector<3> v{rng.normal(), rng.normal(), rng.normal()};
    const kf::matrix<3, 3> Rp = so3::to_rotation_matrix(p), Rq = so3::to_rotation_matrix(q);
    product.record((so3::to_rotation_matrix(so3::multiply(p, q)) - Rp * Rq).norm(), 0);
    rotation.record(relative_distance(so3::rotate(q, v), Rq * v), 0);
    const kf::vector<4> v_quaternion{0, v[0], v[1], v[2]};
    const kf::vector<4> sandwich = so3::multiply(so3::multiply(q, v_quaternion), so3::conjugate(q));
    rotation.record(relative_distance(so3::rotate(q, v), sandwich.tail<3>()), 0);
    rotation.record(std::abs(sandwich[0]) / v.norm(), 0);
    rotation.record(relative_distance(so3::rotate(so3::conjugate(q), v), Rq.transpose() * v), 0);
    inverse.record((so3::multiply(q, so3::conjugate(q)) - so3::identity()).norm(), 0);
    // exp(sφ) ⊗ exp(tφ) = exp((s + t)φ): rotations about one axis commute and add.
    const kf::vector<3> phi = rng.uniform() * random_axis(rng);
    const double s = 2 * rng.uniform() - 0.5, t = 2 * rng.uniform() - 0.5;
    one_parameter.record((so3::multiply(so3::exp((s * phi).eval()), so3::exp((t * phi).eval())) -
                          so3::exp(((s + t) * phi).eval()))
                             .norm(),
                         phi.norm());
  }
  CHECK(product.value <= matrix_abs);
  CHECK(rotation.value <= rounding_rel);
  CHECK(inverse.value <= rounding_abs);
  CHECK(one_parameter.value <= rounding_abs);
}

// =============================================================================================
// The coefficients: series below the threshold, closed forms above

TEST_CASE(
    "every coefficient of exp, log and the Jacobians is accurate to 1e-15 around its switch") {
  // References in long double (64-bit significand, ε ≈ 1.1e-19), each by a formula that does not
  // cancel where it is used: a 30-term series below θ² = 1 for (θ − sin θ)/θ³, and
  // (b/2 − c)/a (a cancellation of at most 4×) below θ² = 1 for (1 − (θ/2)cot(θ/2))/θ².
  if constexpr (std::numeric_limits<long double>::digits < 64) {
    MESSAGE("skipped: long double is not wider than double on this platform");
    return;
  }
  using L = long double;
  const auto a_ref = [](L t) { return t == 0 ? 1.0L : std::sin(std::sqrt(t)) / std::sqrt(t); };
  const auto b_ref = [](L t) {
    if (t == 0) return 0.5L;
    const L r = std::sin(std::sqrt(t) / 2) / std::sqrt(t);
    return 2 * r * r;
  };
  const auto c_ref = [](L t) {
    if (t >= 1) return (std::sqrt(t) - std::sin(std::sqrt(t))) / (t * std::sqrt(t));
    L sum = 0, term = 1.0L / 6;
    for (int k = 0; k < 30; ++k) {
      sum += term;
      term *= -t / ((2 * k + 4) * (2 * k + 5));
    }
    return sum;
  };
  const auto d_ref = [&](L t) {
    if (t >= 1) return 1 / t - 1 / (2 * std::sqrt(t) * std::tan(std::sqrt(t) / 2));
    return (b_ref(t) / 2 - c_ref(t)) / a_ref(t);
  };
  const auto cos_half_ref = [](L t) { return std::cos(std::sqrt(t) / 2); };
  const auto sin_half_over_ref = [](L t) {
    return t == 0 ? 0.5L : std::sin(std::sqrt(t) / 2) / std::sqrt(t);
  };

  std::vector<double> theta2s;
  for (const double threshold : {so3::detail::series_below, so3::detail::cancelling_series_below})
    for (const double f : {1 - 1e-12, 1 - 1e-15, 1.0, 1 + 1e-15, 1 + 1e-12})
      theta2s.push_back(threshold * f);
  kf::random_generator rng(7);
  for (int i = 0; i < 200000; ++i)  // log-uniform over θ² ∈ [1e-14, π²]
    theta2s.push_back(std::exp(std::log(1e-14) + rng.uniform() * std::log(pi * pi / 1e-14)));
  theta2s.push_back(0);
  theta2s.push_back(pi * pi);

  // Relative errors, except for sin θ/θ and cos(θ/2), which vanish at θ = π: those are absolute
  // (they are at most 1).
  const auto relative = [](double x, L ref) {
    return ref == 0 ? std::abs(static_cast<double>(x))
                    : static_cast<double>(std::abs(x - ref) / std::abs(ref));
  };
  const auto absolute = [](double x, L ref) { return static_cast<double>(std::abs(x - ref)); };
  worst_error a, b, c, d, cos_half, sin_half_over, atan2_over;
  for (const double t : theta2s) {
    const double theta = std::sqrt(t);
    const auto r = so3::detail::rodrigues(t);
    a.record(absolute(r.a, a_ref(t)), theta);
    b.record(relative(r.b, b_ref(t)), theta);
    c.record(relative(so3::detail::theta_minus_sin_over_cube(t), c_ref(t)), theta);
    d.record(relative(so3::detail::inverse_jacobian_coefficient(t), d_ref(t)), theta);
    const auto h = so3::detail::half_angle(t);
    cos_half.record(absolute(h.cos_half, cos_half_ref(t)), theta);
    sin_half_over.record(relative(h.sin_half_over_theta, sin_half_over_ref(t)), theta);
    // log's atan2(n, w)/n for the half-angle sine and cosine of a unit quaternion.
    const double w = std::cos(theta / 2), n = std::sin(theta / 2), n2 = n * n;
    const L n_ref = std::sqrt(static_cast<L>(n2));
    const L log_ref =
        n2 == 0 ? 1 / static_cast<L>(w) : std::atan2(n_ref, static_cast<L>(w)) / n_ref;
    atan2_over.record(relative(so3::detail::atan2_over(n2, w), log_ref), theta);
  }
  const auto check = [](const std::string& name, const worst_error& e) {
    INFO(name << ": worst " << e.value << " at θ = " << e.angle);
    CHECK(e.value <= coefficient_rel);
  };
  check("sin θ/θ (absolute)", a);
  check("(1 − cos θ)/θ²", b);
  check("(θ − sin θ)/θ³", c);
  check("(1 − (θ/2)cot(θ/2))/θ²", d);
  check("cos(θ/2) (absolute)", cos_half);
  check("sin(θ/2)/θ", sin_half_over);
  check("atan2(n, w)/n", atan2_over);
}

// =============================================================================================
// Jacobians

TEST_CASE("the four Jacobians are the derivatives of the maps they linearise, and J J⁻¹ = I") {
  // J_r(φ)  = ∂/∂δ log(exp(φ)* ⊗ exp(φ + δ)),   J_l(φ)  = ∂/∂δ log(exp(φ + δ) ⊗ exp(φ)*),
  // J_r⁻¹(φ) = ∂/∂δ log(exp(φ) ⊗ exp(δ)),        J_l⁻¹(φ) = ∂/∂δ log(exp(δ) ⊗ exp(φ)), at δ = 0,
  // each by central differences and by automatic differentiation.
  std::vector<kf::vector<3>> phis;
  for (const double theta : edge_angles)
    for (const auto& u : axes()) phis.push_back(theta * u);
  kf::random_generator rng(8);
  for (int i = 0; i < 200; ++i) phis.push_back(3.1 * rng.uniform() * random_axis(rng));

  worst_error numeric, automatic, inverse, left_right;
  const kf::vector<3> zero = kf::vector<3>::Zero();
  for (const auto& phi : phis) {
    const auto lift = [&](const auto& delta) {
      return phi.cast<scalar_t<decltype(delta)>>().eval();
    };
    const auto right = [&](const auto& delta) {
      const auto p = lift(delta);
      return so3::log(so3::multiply(so3::conjugate(so3::exp(p)), so3::exp((p + delta).eval())));
    };
    const auto left = [&](const auto& delta) {
      const auto p = lift(delta);
      return so3::log(so3::multiply(so3::exp((p + delta).eval()), so3::conjugate(so3::exp(p))));
    };
    const auto right_inverse = [&](const auto& delta) {
      return so3::log(so3::multiply(so3::exp(lift(delta)), so3::exp(delta)));
    };
    const auto left_inverse = [&](const auto& delta) {
      return so3::log(so3::multiply(so3::exp(delta), so3::exp(lift(delta))));
    };
    const kf::matrix<3, 3> Jr = so3::right_jacobian(phi), Jl = so3::left_jacobian(phi);
    const kf::matrix<3, 3> Jr_inv = so3::right_jacobian_inverse(phi);
    const kf::matrix<3, 3> Jl_inv = so3::left_jacobian_inverse(phi);
    const double theta = phi.norm();
    numeric.record((kf::numeric_jacobian(right, zero) - Jr).norm(), theta);
    numeric.record((kf::numeric_jacobian(left, zero) - Jl).norm(), theta);
    if (theta < pi - 1e-4) {  // closer to π, log(exp(φ) ⊗ exp(±h eᵢ)) wraps to the far side
      numeric.record((kf::numeric_jacobian(right_inverse, zero) - Jr_inv).norm(), theta);
      numeric.record((kf::numeric_jacobian(left_inverse, zero) - Jl_inv).norm(), theta);
    }
    automatic.record((kf::jacobian(right, zero).J - Jr).norm(), theta);
    automatic.record((kf::jacobian(left, zero).J - Jl).norm(), theta);
    automatic.record((kf::jacobian(right_inverse, zero).J - Jr_inv).norm(), theta);
    automatic.record((kf::jacobian(left_inverse, zero).J - Jl_inv).norm(), theta);
    const kf::matrix<3, 3> I = kf::matrix<3, 3>::Identity();
    inverse.record((Jr * Jr_inv - I).norm(), theta);
    inverse.record((Jl * Jl_inv - I).norm(), theta);
    // J_l(φ) = R(φ) J_r(φ) = J_r(−φ) = J_r(φ)ᵀ.
    left_right.record((Jl - so3::exp_matrix(phi) * Jr).norm(), theta);
    left_right.record((Jl - Jr.transpose()).norm(), theta);
  }
  INFO("worst at θ = " << numeric.angle << ", " << automatic.angle << ", " << inverse.angle << ", "
                       << left_right.angle);
  CHECK(numeric.value <= central_difference_abs);
  CHECK(automatic.value <= ad_abs);
  CHECK(inverse.value <= matrix_abs);
  CHECK(left_right.value <= matrix_abs);
}

TEST_CASE("the automatic derivative of exp is ½ L(exp φ) (0; J_r(φ)) at every angle") {
  // exp(φ + δ) ≈ exp(φ) ⊗ exp(J_r δ) ≈ exp(φ) ⊗ (1, ½ J_r δ): AD through the series and the closed
  // form of exp against J_r, on both sides of each threshold.
  worst_error worst;
  for (const auto& phi : rotation_vectors(2000)) {
    const auto J = kf::jacobian([](const auto& p) { return so3::exp(p); }, phi).J;
    kf::matrix<4, 3> expected = kf::matrix<4, 3>::Zero();
    expected.bottomRows<3>() = 0.5 * so3::right_jacobian(phi);
    expected = (left_matrix(so3::exp(phi)) * expected).eval();
    worst.record((J - expected).norm(), phi.norm());
  }
  INFO("worst at θ = " << worst.angle);
  CHECK(worst.value <= ad_abs);
}

// =============================================================================================
// Automatic differentiation at the identity

TEST_CASE("automatic derivatives through exp, log and exp_matrix at the identity are exact") {
  const kf::vector<3> zero = kf::vector<3>::Zero();
  // ∂exp/∂φ at 0 = (0; ½ I) to the last bit: the series branch, never √0.
  const auto e = kf::jacobian([](const auto& phi) { return so3::exp(phi); }, zero);
  CHECK(e.value == so3::identity());
  CHECK(e.J.row(0).isZero(0));
  CHECK(e.J.bottomRows<3>() == 0.5 * kf::matrix<3, 3>::Identity());

  // ∂log/∂q at 1 = (0 | 2 I).
  const auto l = kf::jacobian([](const auto& q) { return so3::log(q); }, so3::identity());
  CHECK(l.value == zero);
  CHECK(l.J.col(0).isZero(0));
  CHECK(l.J.rightCols<3>() == 2 * kf::matrix<3, 3>::Identity());

  // ∂exp_matrix/∂φᵢ at 0 = [eᵢ]×.
  const auto m = kf::jacobian([](const auto& phi) { return flatten(so3::exp_matrix(phi)); }, zero);
  for (int i = 0; i < 3; ++i) {
    const kf::matrix<3, 3> column = Eigen::Map<const kf::matrix<3, 3>>(m.J.col(i).data());
    CHECK(column == so3::hat(kf::vector<3>::Unit(i).eval()));
  }

  // ∂J_r/∂φᵢ at 0 = −½ [eᵢ]× (and the Jacobians are finite there).
  const auto jr =
      kf::jacobian([](const auto& phi) { return flatten(so3::right_jacobian(phi)); }, zero);
  for (int i = 0; i < 3; ++i) {
    const kf::matrix<3, 3> column = Eigen::Map<const kf::matrix<3, 3>>(jr.J.col(i).data());
    CHECK(column == -0.5 * so3::hat(kf::vector<3>::Unit(i).eval()));
  }
  for (const auto& J :
       {kf::jacobian([](const auto& p) { return flatten(so3::left_jacobian(p)); }, zero).J,
        kf::jacobian([](const auto& p) { return flatten(so3::right_jacobian_inverse(p)); }, zero).J,
        kf::jacobian([](const auto& p) { return flatten(so3::left_jacobian_inverse(p)); }, zero).J})
    CHECK(J.allFinite());
}

TEST_CASE("automatic derivatives through ⊞ and ⊟ at δ = 0 are finite and exact") {
  kf::random_generator rng(9);
  worst_error plus, round_trip;
  const kf::vector<3> zero = kf::vector<3>::Zero();
  for (int i = 0; i < 1000; ++i) {
    const kf::vector<4> q = random_quaternion(rng);  // w < 0 half the time
    const auto lift = [&](const auto& delta) { return q.cast<scalar_t<decltype(delta)>>().eval(); };
    // ∂(q ⊞ δ)/∂δ at 0 = ½ L(q) (0; I): the normalisation does not move a tangent step.
    const auto p = kf::jacobian([&](const auto& d) { return so3::boxplus(lift(d), d); }, zero);
    CHECK(p.J.allFinite());
    plus.record((p.J - 0.5 * left_matrix(q).rightCols<3>()).norm(), 0);
    // ∂((q ⊞ δ) ⊟ q)/∂δ = I, at δ = 0 and at a random δ.
    const auto minus = [&](const auto& d) {
      return so3::boxminus(so3::boxplus(lift(d), d), lift(d));
    };
    const auto at_zero = kf::jacobian(minus, zero);
    CHECK(at_zero.J.allFinite());
    round_trip.record((at_zero.J - kf::matrix<3, 3>::Identity()).norm(), 0);
    const kf::vector<3> delta = 3 * rng.uniform() * random_axis(rng);
    round_trip.record((kf::jacobian(minus, delta).J - kf::matrix<3, 3>::Identity()).norm(),
                      delta.norm());
  }
  CHECK(plus.value <= ad_abs);
  CHECK(round_trip.value <= ad_abs);
}

TEST_CASE("every function runs on kf::dual numbers, and the matrix forms differentiate alike") {
  worst_error worst;
  const kf::vector<4> q = so3::exp(kf::vector<3>(0.4, -1.3, 2.2));
  // ∂ rotate(q, v)/∂v = R(q).
  const auto r = kf::jacobian(
      [&](const auto& v) { return so3::rotate(q.cast<scalar_t<decltype(v)>>().eval(), v); },
      kf::vector<3>(1, 2, 3));
  worst.record((r.J - so3::to_rotation_matrix(q)).norm(), 0);
  // ∂ log_matrix(exp_matrix(φ))/∂φ = I and ∂ from_rotation_matrix(exp_matrix(φ))/∂φ = ∂exp/∂φ,
  // through every branch of both: small, θ ≤ π/2, θ > π/2 (the axis from R + Rᵀ), and angles
  // about each axis (each of Shepperd's four branches).
  for (const double theta : {0.0, 1e-9, 0.5, 2.0, 3.0, pi - 1e-3})
    for (const auto& u : axes()) {
      const kf::vector<3> phi = theta * u;
      const auto l =
          kf::jacobian([](const auto& p) { return so3::log_matrix(so3::exp_matrix(p)); }, phi);
      worst.record((l.J - kf::matrix<3, 3>::Identity()).norm(), theta);
      const auto f = kf::jacobian(
          [](const auto& p) { return so3::from_rotation_matrix(so3::exp_matrix(p)); }, phi);
      const auto e = kf::jacobian([](const auto& p) { return so3::exp(p); }, phi);
      worst.record((f.J - e.J).norm(), theta);
      const auto v = kf::jacobian([](const auto& p) { return so3::vee(so3::hat(p)); }, phi);
      CHECK(v.J == kf::matrix<3, 3>::Identity());
    }
  INFO("worst at θ = " << worst.angle);
  CHECK(worst.value <= ad_abs);

  // The Jacobians themselves differentiate: ∂(J(φ) a)/∂φ by AD against central differences.
  const kf::vector<3> phi(0.3, -0.5, 0.8), a(1.0, -2.0, 0.5);
  const auto check = [&](const auto& fn) {
    CHECK(near(kf::jacobian(fn, phi).J, kf::numeric_jacobian(fn, phi), central_difference_abs, 0));
  };
  const auto lift = [&](const auto& p) { return a.cast<scalar_t<decltype(p)>>().eval(); };
  check([&](const auto& p) { return (so3::right_jacobian(p) * lift(p)).eval(); });
  check([&](const auto& p) { return (so3::left_jacobian(p) * lift(p)).eval(); });
  check([&](const auto& p) { return (so3::right_jacobian_inverse(p) * lift(p)).eval(); });
  check([&](const auto& p) { return (so3::left_jacobian_inverse(p) * lift(p)).eval(); });
}

TEST_CASE("the functions run in single precision") {
  worst_error worst;
  for (const auto& phi : rotation_vectors(1000)) {
    const kf::vector<3, float> f = phi.cast<float>();
    worst.record(relative_distance(so3::log(so3::exp(f)).cast<double>(), phi), phi.norm());
    worst.record(relative_distance(so3::log_matrix(so3::exp_matrix(f)).cast<double>(), phi),
                 phi.norm());
  }
  INFO("worst at θ = " << worst.angle);
  CHECK(worst.value <= float_rel);
}

// =============================================================================================
// ⊞ and ⊟

TEST_CASE("⊟ inverts ⊞: (q ⊞ δ) ⊟ q = δ for |δ| < π, and b ⊞ (a ⊟ b) ≡ a") {
  kf::random_generator rng(10);
  worst_error minus_plus, plus_minus;
  int beyond_pi = 0;
  for (const auto& delta : rotation_vectors(20000)) {
    const kf::vector<4> q = random_quaternion(rng), a = random_quaternion(rng);
    // Absolute (tangent_abs): log∘exp alone keeps the relative accuracy, q* ⊗ q does not.
    minus_plus.record((so3::boxminus(so3::boxplus(q, delta), q) - delta).norm(), delta.norm());
    const kf::vector<3> d = so3::boxminus(a, q);
    beyond_pi += !(d.norm() <= pi_rounded);
    plus_minus.record(rotation_distance(so3::boxplus(q, d), a), d.norm());
  }
  CHECK(beyond_pi == 0);
  INFO("worst at θ = " << minus_plus.angle << " and " << plus_minus.angle);
  CHECK(minus_plus.value <= tangent_abs);
  CHECK(plus_minus.value <= rounding_abs);
  const kf::vector<4> q = random_quaternion(rng);
  CHECK(near(so3::boxplus(q, kf::vector<3>::Zero().eval()), q, rounding_abs, 0));
  CHECK(near(so3::boxminus(q, q), kf::vector<3>::Zero(), tangent_abs, 0));
}

TEST_CASE("⊞ keeps |q| = 1 to 1e-12 over 10⁶ small steps") {
  kf::random_generator rng(11);
  kf::vector<4> q = random_quaternion(rng);
  double worst = 0;
  for (int step = 0; step < 1'000'000; ++step) {
    const kf::vector<3> delta{0.01 * rng.normal(), 0.01 * rng.normal(), 0.01 * rng.normal()};
    q = so3::boxplus(q, delta);
    worst = std::max(worst, std::abs(q.norm() - 1));
  }
  CHECK(worst <= norm_drift_abs);
  CHECK(worst <= norm_rounding_abs);
}
