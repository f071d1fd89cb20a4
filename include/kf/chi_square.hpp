// SPDX-License-Identifier: MIT
// The chi-square distribution's CDF and quantile, written from the incomplete gamma function, for
// the NIS gate (is this innovation an outlier?) and the Monte Carlo NEES consistency bounds. Own
// code rather than a dependency: kf needs only these two functions, to about 1e-13.
#pragma once

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace kf {

namespace detail {

/// Stirling's correction S(z) = ln Γ(z) − ((z − ½) ln z − z + ½ ln 2π) for z ≥ 10: the series
/// Σ B₂ₖ / (2k(2k − 1) z^(2k−1)), k = 1 … 7, whose first omitted term is below 3e-17 there.
inline double stirling_correction(double z) {
  constexpr double b[7] = {1.0 / 12,   -1.0 / 360,        1.0 / 1260, -1.0 / 1680,
                           1.0 / 1188, -691.0 / 360360.0, 1.0 / 156};
  const double r = 1.0 / z;
  const double r2 = r * r;
  double series = 0;
  for (int k = 6; k >= 0; --k) series = b[k] + r2 * series;  // Horner, from the last term
  return r * series;
}

inline constexpr double half_log_two_pi = 0.91893853320467274178;  // ½ ln 2π

/// ln Γ(a) for a > 0. Own code rather than std::lgamma, which writes the global `signgam` and so
/// is not thread-safe: Stirling's series for z ≥ 10, smaller arguments shifted up by
/// Γ(z + 1) = z Γ(z).
inline double log_gamma(double a) {
  double z = a;
  double shift = 1.0;  // Π (a + j) over the shift
  while (z < 10.0) {
    shift *= z;
    z += 1.0;
  }
  return (z - 0.5) * std::log(z) - z + half_log_two_pi + stirling_correction(z) - std::log(shift);
}

/// ln(xᵃ e⁻ˣ / Γ(a)), the log of the incomplete gamma functions' prefactor. Its terms are of size
/// a ln a and cancel to O(ln a) near x ≈ a, so for a ≥ 10 it is rearranged with Stirling's
/// formula and t = (x − a)/a into a (ln(1 + t) − t) + ½ ln a − ½ ln 2π − S(a), whose rounding
/// error near the bulk of the distribution is O(√a ε) where the direct sum's is O(a ln a ε).
inline double log_gamma_prefactor(double a, double x) {
  if (a < 10) return a * std::log(x) - x - log_gamma(a);
  const double t = (x - a) / a;
  // Near x ≈ a, log1p keeps ln(1 + t) − t accurate; far from it (t → −1 in particular, where
  // 1 + t would lose digits) a ln(x/a) − (x − a) has no such cancellation.
  const double main_term =
      std::abs(t) < 0.5 ? a * (std::log1p(t) - t) : a * std::log(x / a) - (x - a);
  return main_term + 0.5 * std::log(a) - half_log_two_pi - stirling_correction(a);
}

/// The regularised incomplete gamma functions P(a, x) = γ(a, x)/Γ(a) and Q(a, x) = 1 − P(a, x)
/// for a > 0, x ≥ 0, each computed directly where it is the smaller one so that neither loses
/// digits to 1 − (the other). Also returns x^a e^(−x)/Γ(a), the density's kernel.
struct incomplete_gamma {
  double p;
  double q;
  double kernel;
};

inline incomplete_gamma regularized_gamma(double a, double x) {
  if (x <= 0) return {0.0, 1.0, 0.0};
  if (x == std::numeric_limits<double>::infinity()) return {1.0, 0.0, 0.0};
  constexpr double eps = std::numeric_limits<double>::epsilon();
  constexpr int max_iterations = 100000;  // both expansions need O(√a) terms; this is ample
  const double kernel = std::exp(log_gamma_prefactor(a, x));

  if (x < a + 1) {
    // Series (Abramowitz & Stegun 6.5.29): γ(a, x) = e⁻ˣ xᵃ Σₙ xⁿ / (a (a+1) ⋯ (a+n)).
    // Terms fall monotonically once n > x − a, and x < a + 1 makes that from the start.
    double term = 1.0 / a;
    double sum = term;
    for (int n = 1; n < max_iterations; ++n) {
      term *= x / (a + n);
      sum += term;
      if (term < sum * eps) break;
    }
    const double p = std::min(1.0, kernel * sum);
    return {p, 1.0 - p, kernel};
  }
  // Continued fraction (A&S 6.5.31): Γ(a, x) = e⁻ˣ xᵃ / (x + 1 − a − 1·(1 − a)/(x + 3 − a − 2·(2 −
  // a)/ (x + 5 − a − ⋯))), evaluated forwards by the modified Lentz method, which needs no choice
  // of depth and guards its zero denominators with a tiny number.
  constexpr double tiny = std::numeric_limits<double>::min() / eps;
  double b = x + 1 - a;
  double c = 1 / tiny;
  double d = 1 / b;
  double h = d;
  for (int n = 1; n < max_iterations; ++n) {
    const double an = -n * (n - a);
    b += 2;
    d = an * d + b;
    if (std::abs(d) < tiny) d = tiny;
    c = b + an / c;
    if (std::abs(c) < tiny) c = tiny;
    d = 1 / d;
    const double delta = d * c;
    h *= delta;
    if (std::abs(delta - 1) < eps) break;
  }
  const double q = std::min(1.0, kernel * h);
  return {1.0 - q, q, kernel};
}

/// A rough standard normal quantile Φ⁻¹(p), |error| < 4.5e-4 (Abramowitz & Stegun 26.2.23): only
/// a starting point for the chi-square quantile's Newton iteration.
inline double rough_normal_quantile(double p) {
  const double tail = std::min(p, 1 - p);
  const double t = std::sqrt(-2 * std::log(tail));
  const double z = t - (2.515517 + t * (0.802853 + t * 0.010328)) /
                           (1 + t * (1.432788 + t * (0.189269 + t * 0.001308)));
  return p < 0.5 ? -z : z;
}

inline void check_dof(double dof, const char* what) {
  if (!(dof > 0) || dof == std::numeric_limits<double>::infinity())
    throw std::invalid_argument(what);
}

}  // namespace detail

/// P(X ≤ x) for X ~ χ²(dof): the regularised lower incomplete gamma P(dof/2, x/2), to about 1e-13
/// relative (also deep in the lower tail).
/// dof need not be an integer. Throws std::invalid_argument unless 0 < dof < ∞; a NaN x gives NaN.
inline double chi_square_cdf(double x, double dof) {
  detail::check_dof(dof, "kf::chi_square_cdf: dof must be positive and finite");
  if (std::isnan(x)) return std::numeric_limits<double>::quiet_NaN();
  return detail::regularized_gamma(0.5 * dof, 0.5 * x).p;
}

/// The x with P(X ≤ x) = p for X ~ χ²(dof), to about 1e-13 relative (checked against mpmath for
/// p from 1e-12 to 1 − 1e-12 and dof from 0.5 to 1e6). The NIS gate for a measurement of
/// dimension m at 99 %, for instance, is chi_square_quantile(0.99, m).
/// Throws std::invalid_argument unless 0 < p < 1 and 0 < dof < ∞.
///
/// Starts from the Wilson–Hilferty approximation (χ²/dof)^(1/3) ≈ N(1 − 2/(9 dof), 2/(9 dof)), then
/// Newton on the logarithm of the smaller tail (the upper tail Q = 1 − p for p > 0.5, so that
/// 0.999… does not lose digits), safeguarded by bisection on a bracket that every evaluation
/// narrows.
inline double chi_square_quantile(double p, double dof) {
  if (!(p > 0 && p < 1))
    throw std::invalid_argument("kf::chi_square_quantile: p must lie in (0, 1)");
  detail::check_dof(dof, "kf::chi_square_quantile: dof must be positive and finite");
  const double a = 0.5 * dof;
  const bool upper = p > 0.5;
  const double target = upper ? 1 - p : p;  // exact: 1 − p is representable for p ∈ (0.5, 1)
  const double log_target = std::log(target);

  // Wilson–Hilferty start; where it is not positive (few dof, small p), the leading term of the
  // series, P(a, y) ≈ yᵃ/Γ(a + 1), solved for y.
  const double v = 2 / (9 * dof);
  const double cube = 1 - v + detail::rough_normal_quantile(p) * std::sqrt(v);
  double x = dof * cube * cube * cube;
  if (!(x > 0)) x = 2 * std::exp((std::log(p) + detail::log_gamma(a + 1)) / a);

  double lo = 0;
  double hi = std::numeric_limits<double>::infinity();
  constexpr double x_rel = 1e-15;  // stop when a step moves x by less than this, relatively
  for (int iteration = 0; iteration < 200; ++iteration) {
    const detail::incomplete_gamma g = detail::regularized_gamma(a, 0.5 * x);
    const double tail = upper ? g.q : g.p;
    // The tail's sign relative to the target tells which side of the root x is on.
    const bool below_root = upper ? tail > target : tail < target;
    if (below_root)
      lo = x;
    else
      hi = x;
    if (tail == target) return x;

    // d(ln tail)/dx = ±pdf(x)/tail, pdf(x) = kernel(a, x/2)/x.
    const double pdf = g.kernel / x;
    double next = std::numeric_limits<double>::quiet_NaN();
    if (tail > 0 && pdf > 0) {
      const double slope = (upper ? -pdf : pdf) / tail;
      next = x - (std::log(tail) - log_target) / slope;
    }
    if (!(next > lo && next < hi))  // Newton left the bracket (or failed): bisect instead
      next = hi == std::numeric_limits<double>::infinity() ? 2 * x : 0.5 * (lo + hi);
    if (std::abs(next - x) <= x_rel * x) return next;
    x = next;
  }
  return x;
}

}  // namespace kf
