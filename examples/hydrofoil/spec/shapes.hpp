// SPDX-License-Identifier: MIT
// The helper shapes of spec B§1 with their derivatives: raised-cosine step RC, quintic
// smoothstep S and turn shape P. Each is 0 before x = 0, 1 after x = 1, smooth in between.
#pragma once

#include <cmath>

#include "hydrofoil/spec/constants.hpp"

namespace hydrofoil::shape {

/// Raised-cosine step RC(x) = (1 − cos(pi x))/2 on (0, 1).
inline double RC(double x) { return x <= 0 ? 0.0 : x >= 1 ? 1.0 : 0.5 * (1.0 - std::cos(pi * x)); }
/// RC'(x) = (pi/2) sin(pi x) on (0, 1), else 0.
inline double RC_prime(double x) { return x <= 0 || x >= 1 ? 0.0 : 0.5 * pi * std::sin(pi * x); }

/// Quintic smoothstep S(x) = 10x³ − 15x⁴ + 6x⁵ on (0, 1).
inline double S(double x) {
  return x <= 0 ? 0.0 : x >= 1 ? 1.0 : x * x * x * (10.0 - 15.0 * x + 6.0 * x * x);
}
/// S'(x) = 30 x² (1 − x)².
inline double S_prime(double x) {
  return x <= 0 || x >= 1 ? 0.0 : 30.0 * x * x * (1 - x) * (1 - x);
}
/// S''(x) = 60 x (1 − x)(1 − 2x).
inline double S_second(double x) {
  return x <= 0 || x >= 1 ? 0.0 : 60.0 * x * (1 - x) * (1 - 2 * x);
}

/// Turn shape P(x) = x − sin(2 pi x)/(2 pi) on (0, 1).
inline double P(double x) {
  return x <= 0 ? 0.0 : x >= 1 ? 1.0 : x - std::sin(2 * pi * x) / (2 * pi);
}
/// P'(x) = 1 − cos(2 pi x) on (0, 1), else 0.
inline double P_prime(double x) { return x <= 0 || x >= 1 ? 0.0 : 1.0 - std::cos(2 * pi * x); }

}  // namespace hydrofoil::shape
