// SPDX-License-Identifier: MIT
// Earth rate, transport rate and the "harmful" accelerations a^k of eq. (5), in NhE (spec A§1
// check 3, B§4). eq. (5) is written term by term as the article prints it; the tests check it
// equals (2 Omega_ie + omega_en) × v + g e_h.
#pragma once

#include <cmath>

#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/frames.hpp"

namespace hydrofoil {

/// Earth rate in NhE at latitude phi: Omega (cos phi, sin phi, 0).
inline vec3 Omega_ie(double phi) { return Omega_earth * vec3{std::cos(phi), std::sin(phi), 0.0}; }

/// phi' = v_N / R (spherical Earth, R + h not used).
inline double phi_dot(const vec3& v) { return v[0] / R_earth; }
/// lambda' = v_E / (R cos phi).
inline double lambda_dot(const vec3& v, double phi) { return v[2] / (R_earth * std::cos(phi)); }

/// Transport rate of NhE: omega_en = (lambda' cos phi, lambda' sin phi, −phi').
inline vec3 omega_en(const vec3& v, double phi) {
  const double l = lambda_dot(v, phi);
  return vec3{l * std::cos(phi), l * std::sin(phi), -phi_dot(v)};
}

/// eq. (5): a^k = (a_N, a_h, a_E), the Coriolis, transport and gravity terms removed from the
/// specific force in eq. (4), v' = n − a^k.
inline vec3 a_k(const vec3& v, double phi) {
  const double vN = v[0], vh = v[1], vE = v[2];
  const double w = 2.0 * Omega_earth + lambda_dot(v, phi);  // (2 Omega + lambda')
  const double pd = phi_dot(v);
  const double aN = vE * w * std::sin(phi) + vh * pd;
  const double ah = g - vE * w * std::cos(phi) - vN * pd;
  const double aE = vh * w * std::cos(phi) - vN * w * std::sin(phi);
  return vec3{aN, ah, aE};
}

}  // namespace hydrofoil
