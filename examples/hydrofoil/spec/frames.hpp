// SPDX-License-Identifier: MIT
// Frames and the body → geographic matrix of spec A§1: NhE = (North, up, East), body x forward,
// y up, z starboard; C = C_K C_psi C_theta (heading clockwise, trim bow-up, roll starboard-down)
// and its analytic derivatives B = dC/dK, D = dC/dpsi, E = dC/dtheta used by the error model.
#pragma once

#include <cmath>

#include "kf/types.hpp"

namespace hydrofoil {

using vec3 = kf::vector<3>;
using mat3 = kf::matrix<3, 3>;

inline const vec3 e_x{1.0, 0.0, 0.0};  ///< body x (bow); also e_N in NhE
inline const vec3 e_y{0.0, 1.0, 0.0};  ///< body y (up); also e_h in NhE
inline const vec3 e_z{0.0, 0.0, 1.0};  ///< body z (starboard); also e_E in NhE
inline const vec3 e_h = e_y;           ///< local vertical, up

/// Heading rotation about the vertical (spec A§1).
inline mat3 C_K(double K) {
  const double c = std::cos(K), s = std::sin(K);
  return mat3{{c, 0, -s}, {0, 1, 0}, {s, 0, c}};
}
/// Trim rotation about z_g.
inline mat3 C_psi(double psi) {
  const double c = std::cos(psi), s = std::sin(psi);
  return mat3{{c, -s, 0}, {s, c, 0}, {0, 0, 1}};
}
/// Roll rotation about body x.
inline mat3 C_theta(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  return mat3{{1, 0, 0}, {0, c, -s}, {0, s, c}};
}
/// d C_K / dK.
inline mat3 C_K_prime(double K) {
  const double c = std::cos(K), s = std::sin(K);
  return mat3{{-s, 0, -c}, {0, 0, 0}, {c, 0, -s}};
}
/// d C_psi / dpsi.
inline mat3 C_psi_prime(double psi) {
  const double c = std::cos(psi), s = std::sin(psi);
  return mat3{{-s, -c, 0}, {c, -s, 0}, {0, 0, 0}};
}
/// d C_theta / dtheta.
inline mat3 C_theta_prime(double theta) {
  const double c = std::cos(theta), s = std::sin(theta);
  return mat3{{0, 0, 0}, {0, -s, -c}, {0, c, -s}};
}

/// Body → geographic, C = C_K C_psi C_theta; its columns are the body axes in NhE.
inline mat3 C(double K, double psi, double theta) { return C_K(K) * C_psi(psi) * C_theta(theta); }
/// B = dC/dK = C_K' C_psi C_theta.
inline mat3 B(double K, double psi, double theta) {
  return C_K_prime(K) * C_psi(psi) * C_theta(theta);
}
/// D = dC/dpsi = C_K C_psi' C_theta.
inline mat3 D(double K, double psi, double theta) {
  return C_K(K) * C_psi_prime(psi) * C_theta(theta);
}
/// E = dC/dtheta = C_K C_psi C_theta'.
inline mat3 E(double K, double psi, double theta) {
  return C_K(K) * C_psi(psi) * C_theta_prime(theta);
}

/// Semi-bound axis x_g = (cos K, 0, sin K): the heading direction in the horizontal plane.
inline vec3 x_g(double K) { return vec3{std::cos(K), 0.0, std::sin(K)}; }
/// Semi-bound axis z_g = (−sin K, 0, cos K): horizontal, to starboard.
inline vec3 z_g(double K) { return vec3{-std::sin(K), 0.0, std::cos(K)}; }

}  // namespace hydrofoil
