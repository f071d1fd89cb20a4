// SPDX-License-Identifier: MIT
// Sigma-point schemes for the unscented filters, as small policy structs: each one validates its
// parameters and gives, for a state dimension N known at compile time, the number of points and
// fixed-size weights. The points themselves are x ⊞ ±γ Lᵢ for a square-root factor P = L Lᵀ, so
// every scheme here is exact for the mean and covariance of its input.
#pragma once

#include <cmath>
#include <concepts>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>

#include "kf/types.hpp"

namespace kf {

/// The weights of a symmetric sigma-point set in dimension N: Count = 2N + 1 points (a centre
/// point χ₀ = x, then x ⊞ γ Lᵢ and x ⊞ −γ Lᵢ) or Count = 2N (no centre). Wm weights the mean,
/// Wc the covariance; Wm sums to 1, and 2 γ² Wcᵢ = 1 for every non-centre point, which is what
/// makes Σ Wcᵢ (χᵢ − x)(χᵢ − x)ᵀ = L Lᵀ exactly.
template <int N, int Count, class Scalar = double>
struct sigma_weights {
  static_assert(Count == 2 * N || Count == 2 * N + 1,
                "kf::sigma_weights: a symmetric set has 2N or 2N + 1 points");
  static constexpr int dimension = N;                     ///< N, the dimension of the set
  static constexpr int count = Count;                     ///< the number of points
  static constexpr bool has_center = Count == 2 * N + 1;  ///< true when χ₀ = x is a point
  vector<Count, Scalar> Wm;  ///< the mean weights, centre first when there is one
  vector<Count, Scalar> Wc;  ///< the covariance weights, in the same order
  Scalar gamma;              ///< the spread: the points are x ⊞ ±γ Lᵢ
};

namespace detail {
[[noreturn]] inline void invalid_scheme(const char* scheme, const std::string& what) {
  throw std::invalid_argument(std::string(scheme) + ": " + what);
}

/// The 2N + 1 weights of a centred set: Wm₀, Wc₀ at the centre, w at each of the other 2N points.
/// Parameters inside their ranges can still give weights that are not representable in Scalar
/// (α = 1e-200 makes α²(N + κ) underflow to 0 and the weights infinite; α = 1e-30 overflows a
/// float): the scheme is then rejected here, with the filter's constructor, not at its first step.
template <int N, class Scalar>
sigma_weights<N, 2 * N + 1, Scalar> centred_weights(const char* scheme, double Wm0, double Wc0,
                                                    double w, double gamma) {
  sigma_weights<N, 2 * N + 1, Scalar> s;
  s.Wm.setConstant(static_cast<Scalar>(w));
  s.Wc.setConstant(static_cast<Scalar>(w));
  s.Wm[0] = static_cast<Scalar>(Wm0);
  s.Wc[0] = static_cast<Scalar>(Wc0);
  s.gamma = static_cast<Scalar>(gamma);
  if (!s.Wm.allFinite() || !s.Wc.allFinite() || !(std::isfinite(s.gamma) && s.gamma > Scalar(0))) {
    char what[160];
    std::snprintf(what, sizeof what,
                  "the parameters give weights that are not finite in this precision "
                  "(Wm0 = %.6g, Wc0 = %.6g, gamma = %.6g)",
                  Wm0, Wc0, gamma);
    invalid_scheme(scheme, what);
  }
  return s;
}
}  // namespace detail

/// The scaled unscented transform (Julier 2002; van der Merwe & Wan 2001): 2N + 1
/// points, λ = α²(N + κ) − N, γ = √(N + λ), Wm₀ = λ/(N + λ), Wc₀ = Wm₀ + 1 − α² + β,
/// Wᵢ = 1/(2(N + λ)).
///
/// Defaults α = 1, β = 2, κ = 0: then λ = 0, Wm₀ = 0, Wc₀ = 2 and every other weight is 1/(2N),
/// all non-negative. The textbook α = 10⁻³ gives Wm₀ ≈ 1 − 10⁶ and Wc₀ ≈ −10⁶: the mean and
/// covariance become differences of terms a million times larger than the result (six digits
/// lost), a negative Wc₀ can make the predicted covariance indefinite, and the square-root UKF
/// must downdate by that point at every step. β = 2 is the optimum for a Gaussian prior (it adds
/// the fourth-moment correction to the centre's covariance weight only).
struct merwe_scaled {
  double alpha = 1.0;  ///< spread, 0 < α ≤ 1
  double beta = 2.0;   ///< prior-distribution term, β ≥ 0 (2 for Gaussian)
  double kappa = 0.0;  ///< secondary scaling, N + κ > 0

  /// The number of points in dimension N: 2N + 1.
  template <int N>
  static constexpr int count = 2 * N + 1;

  /// Throws std::invalid_argument naming the parameter out of range for dimension n.
  void validate(int n) const {
    if (!(alpha > 0.0 && alpha <= 1.0))
      detail::invalid_scheme("kf::merwe_scaled",
                             "alpha must be in (0, 1], got " + std::to_string(alpha));
    if (!(beta >= 0.0 && std::isfinite(beta)))
      detail::invalid_scheme("kf::merwe_scaled",
                             "beta must be finite and >= 0, got " + std::to_string(beta));
    if (!(n + kappa > 0.0 && std::isfinite(kappa)))
      detail::invalid_scheme("kf::merwe_scaled",
                             "kappa must satisfy N + kappa > 0 (N = " + std::to_string(n) +
                                 "), got kappa = " + std::to_string(kappa));
  }

  /// The weights for dimension N (validated first).
  template <int N, class Scalar = double>
  sigma_weights<N, count<N>, Scalar> weights() const {
    validate(N);
    const double n_plus_lambda = alpha * alpha * (N + kappa);
    const double lambda = n_plus_lambda - N;
    const double Wm0 = lambda / n_plus_lambda;
    return detail::centred_weights<N, Scalar>("kf::merwe_scaled", Wm0,
                                              Wm0 + 1.0 - alpha * alpha + beta, 0.5 / n_plus_lambda,
                                              std::sqrt(n_plus_lambda));
  }
};

/// The original unscented transform (Julier & Uhlmann 1997): 2N + 1 points,
/// γ = √(N + κ), W₀ = κ/(N + κ), Wᵢ = 1/(2(N + κ)), the same weights for mean and covariance.
/// κ = 3 − N matches the fourth moment of a Gaussian but makes W₀ negative for N > 3; the default
/// κ = 0 keeps every weight non-negative (the centre then carries no weight).
struct julier {
  double kappa = 0.0;  ///< N + κ > 0

  /// The number of points in dimension N: 2N + 1.
  template <int N>
  static constexpr int count = 2 * N + 1;

  /// Throws std::invalid_argument naming the parameter out of range for dimension n.
  void validate(int n) const {
    if (!(n + kappa > 0.0 && std::isfinite(kappa)))
      detail::invalid_scheme("kf::julier",
                             "kappa must satisfy N + kappa > 0 (N = " + std::to_string(n) +
                                 "), got kappa = " + std::to_string(kappa));
  }

  /// The weights for dimension N (validated first).
  template <int N, class Scalar = double>
  sigma_weights<N, count<N>, Scalar> weights() const {
    validate(N);
    const double n_plus_kappa = N + kappa;
    const double W0 = kappa / n_plus_kappa;
    return detail::centred_weights<N, Scalar>("kf::julier", W0, W0, 0.5 / n_plus_kappa,
                                              std::sqrt(n_plus_kappa));
  }
};

/// The third-degree spherical-radial cubature rule (Arasaratnam & Haykin 2009): 2N
/// points x ⊞ ±√N Lᵢ, each of weight 1/(2N). No parameters and no negative weight.
struct spherical_cubature {
  /// The number of points in dimension N: 2N.
  template <int N>
  static constexpr int count = 2 * N;

  /// Accepts every dimension: the rule has no parameters.
  void validate(int) const {}

  /// The weights for dimension N.
  template <int N, class Scalar = double>
  sigma_weights<N, count<N>, Scalar> weights() const {
    sigma_weights<N, count<N>, Scalar> s;
    s.Wm.setConstant(static_cast<Scalar>(0.5 / N));
    s.Wc = s.Wm;
    s.gamma = static_cast<Scalar>(std::sqrt(static_cast<double>(N)));
    return s;
  }
};

/// A sigma-point scheme for dimension N: `count<N>`, `validate(n)` and `weights<N, Scalar>()`.
template <class Scheme, int N>
concept sigma_point_scheme_for = requires(const Scheme& s) {
  { Scheme::template count<N> } -> std::convertible_to<int>;
  s.validate(N);
  { s.template weights<N, double>() } -> std::same_as<sigma_weights<N, Scheme::template count<N>>>;
};

/// A sigma-point scheme (checked in dimension 1; the filters check their own N).
template <class Scheme>
concept sigma_point_scheme = sigma_point_scheme_for<Scheme, 1>;

/// The sigma points of a scheme around x for P = L Lᵀ, as the columns of an S × Count matrix:
/// [x,] x ⊞ γ L₀ … x ⊞ γ L_{N−1}, x ⊞ −γ L₀ … x ⊞ −γ L_{N−1} (van der Merwe & Wan 2001,
/// the sigma-point step of the SR-UKF). `plus(x, dx)` is the state's ⊞; the centre point is x
/// itself. N is the dimension of the error space (of L); x is stored in S numbers, S = N for a
/// vector state and more on a manifold (a unit quaternion: S = 4, N = 3).
template <int N, int Count, class Scalar, int S, class Plus>
matrix<S, Count, Scalar> sigma_points(const sigma_weights<N, Count, Scalar>& w,
                                      const vector<S, Scalar>& x, const matrix<N, N, Scalar>& L,
                                      Plus&& plus) {
  constexpr int offset = sigma_weights<N, Count, Scalar>::has_center ? 1 : 0;
  matrix<S, Count, Scalar> chi;
  if constexpr (offset == 1) chi.col(0) = x;
  for (int i = 0; i < N; ++i) {
    const vector<N, Scalar> d = w.gamma * L.col(i);
    chi.col(offset + i) = plus(x, d);
    chi.col(offset + N + i) = plus(x, vector<N, Scalar>(-d));
  }
  return chi;
}

/// The sigma points in a vector space (⊞ is +).
template <int N, int Count, class Scalar>
matrix<N, Count, Scalar> sigma_points(const sigma_weights<N, Count, Scalar>& w,
                                      const vector<N, Scalar>& x, const matrix<N, N, Scalar>& L) {
  return sigma_points(w, x, L, [](const vector<N, Scalar>& a, const vector<N, Scalar>& d) {
    return vector<N, Scalar>(a + d);
  });
}

namespace detail {

/// The weighted mean of the columns of Y on a manifold, relative to the first column:
/// ȳ = Y₀ ⊞ Σᵢ Wmᵢ (Yᵢ ⊟ Y₀). In a vector space it is Σ Wmᵢ Yᵢ, with the common offset removed
/// before summing (fewer digits lost when the points are far from the origin); with wrapping
/// angles it averages across the ±π seam. Y₀ ⊟ Y₀ = 0 is skipped.
template <int R, int Count, class Scalar, class Plus, class Minus>
vector<R, Scalar> weighted_mean(const vector<Count, Scalar>& Wm, const matrix<R, Count, Scalar>& Y,
                                Plus&& plus, Minus&& minus) {
  const vector<R, Scalar> ref = Y.col(0);
  vector<R, Scalar> acc = vector<R, Scalar>::Zero();
  for (int i = 1; i < Count; ++i)
    acc += Wm[i] * vector<R, Scalar>(minus(vector<R, Scalar>(Y.col(i)), ref));
  return plus(ref, acc);
}

/// The most ⊟/⊞ rounds manifold_mean takes. Each round is one Gauss–Newton step of the
/// weighted Karcher mean; its error shrinks by about the points' spread squared per round, so a
/// spread of 1 rad needs four to six rounds to reach rounding, and ten is a bound that is reached
/// only when the points straddle a cut (antipodal attitudes) where no mean is defined.
inline constexpr int manifold_mean_max_rounds = 10;
/// manifold_mean stops when a round's correction is below this in every tangent component (in
/// the tangent's units: 10⁻¹³ rad is 6·10⁻¹² degrees), or when it no longer shrinks (rounding
/// reached, for components whose units make 10⁻¹³ unreachable, such as metres far from the
/// origin).
inline constexpr double manifold_mean_tolerance = 1e-13;

/// The weighted mean of the columns of Y on a manifold: starting at Y₀, repeat
/// ȳ ← ȳ ⊞ Σᵢ Wmᵢ (Yᵢ ⊟ ȳ) until the correction vanishes (manifold_mean_tolerance) or stops
/// shrinking, at most manifold_mean_max_rounds times. Its first round is weighted_mean's single
/// step; in a vector space it is exact after that round.
template <int S, int Count, class Scalar, class Plus, class Minus>
vector<S, Scalar> manifold_mean(const vector<Count, Scalar>& Wm, const matrix<S, Count, Scalar>& Y,
                                Plus&& plus, Minus&& minus) {
  using tangent = std::remove_cvref_t<decltype(minus(vector<S, Scalar>(Y.col(0)),
                                                     vector<S, Scalar>(Y.col(0))))>;
  vector<S, Scalar> mean = Y.col(0);
  Scalar previous = std::numeric_limits<Scalar>::infinity();
  for (int round = 0; round < manifold_mean_max_rounds; ++round) {
    tangent step = tangent::Zero();
    for (int i = (round == 0 ? 1 : 0); i < Count; ++i)  // Y₀ ⊟ Y₀ = 0 in the first round
      step += Wm[i] * tangent(minus(vector<S, Scalar>(Y.col(i)), mean));
    mean = plus(mean, step);
    const Scalar size = step.cwiseAbs().maxCoeff();
    if (!(size > Scalar(manifold_mean_tolerance)) || !(size < previous)) break;
    previous = size;
  }
  return mean;
}

/// The deviations Yᵢ ⊟ ȳ as the columns of a matrix (R rows: the tangent's size on a manifold).
template <int S, int Count, class Scalar, class Minus>
auto deviations(const matrix<S, Count, Scalar>& Y, const vector<S, Scalar>& mean, Minus&& minus) {
  using tangent =
      std::remove_cvref_t<decltype(minus(vector<S, Scalar>(Y.col(0)), vector<S, Scalar>(mean)))>;
  matrix<tangent::RowsAtCompileTime, Count, Scalar> D;
  for (int i = 0; i < Count; ++i) D.col(i) = minus(vector<S, Scalar>(Y.col(i)), mean);
  return D;
}

}  // namespace detail

}  // namespace kf
