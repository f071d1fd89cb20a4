// SPDX-License-Identifier: MIT
// Statistical consistency of a filter: does the covariance it reports describe the errors it
// makes? The NEES and the NIS, their averages over Monte Carlo runs against two-sided chi-square
// acceptance bounds, and the whiteness test of the innovation sequence (Bar-Shalom, Li &
// Kirubarajan 2001, §5.4). A filter that passes them can be trusted to know its own accuracy,
// which is what a navigation system's integrity rests on; an untuned Q or R fails them.
//
// The quantiles come from Boost.Math (header-only; Debian's libboost-dev). This is the one kf
// header that needs Boost: kf::kf does not link it and kf/kf.hpp does not include this header, so
// a project that uses it adds `find_package(Boost 1.74 REQUIRED)` and links `Boost::headers`.
#pragma once

#include <boost/math/distributions/chi_squared.hpp>
#include <boost/math/distributions/normal.hpp>
#include <cmath>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <vector>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky.hpp"
#include "kf/detail/model_access.hpp"
#include "kf/types.hpp"

namespace kf {

namespace detail {

/// vᵀ A⁻¹ v as ‖L⁻¹ v‖² with A = L Lᵀ. Throws std::invalid_argument, naming `who`, unless v is
/// finite and A symmetric positive definite.
template <int N, class Scalar>
Scalar normalized_square(const vector<N, Scalar>& v, const matrix<N, N, Scalar>& A, const char* who,
                         const char* vector_name, const char* matrix_name) {
  if (!v.allFinite())
    throw std::invalid_argument(std::string(who) + ": the " + vector_name + " is not finite");
  matrix<N, N, Scalar> L = A;
  if (!A.allFinite() || !plausible_covariance(A) || !cholesky_in_place(L))
    throw std::invalid_argument(std::string(who) + ": " + matrix_name +
                                " is not finite and symmetric positive definite");
  matrix<N, 1, Scalar> w = v;
  forward_substitute(L, w);
  return w.squaredNorm();
}

template <class DV, class DA>
constexpr void check_quadratic_form_shapes() {
  constexpr int n = DV::RowsAtCompileTime;
  static_assert(n > 0 && DV::ColsAtCompileTime == 1,
                "kf::nees / kf::nis: the vector must be a fixed-size column vector");
  static_assert(int{DA::RowsAtCompileTime} == n && int{DA::ColsAtCompileTime} == n,
                "kf::nees / kf::nis: the covariance must be N × N for a vector of N components");
}

inline void check_alpha(double alpha, const char* who) {
  if (!(alpha > 0.0 && alpha < 1.0))
    throw std::invalid_argument(std::string(who) + ": alpha must lie in (0, 1), got " +
                                std::to_string(alpha));
}

/// The p-quantile of χ²(dof), from Boost.Math.
inline double chi_squared_quantile(double dof, double p) {
  return boost::math::quantile(boost::math::chi_squared_distribution<double>(dof), p);
}

}  // namespace detail

/// The normalised estimation error squared ε = eᵀ P⁻¹ e of an estimation error e = x̂ − x (or
/// x̂ ⊟ x on a manifold) and the covariance P the filter claims for it. For a consistent filter on
/// a linear-Gaussian model ε ~ χ²(N). Throws std::invalid_argument unless e is finite and P is
/// symmetric positive definite.
template <class DE, class DP>
typename DE::Scalar nees(const Eigen::MatrixBase<DE>& error, const Eigen::MatrixBase<DP>& P) {
  detail::check_quadratic_form_shapes<DE, DP>();
  constexpr int n = DE::RowsAtCompileTime;
  using scalar = typename DE::Scalar;
  return detail::normalized_square<n, scalar>(error, P, "kf::nees", "estimation error",
                                              "the covariance P");
}

/// The estimation error of a filter against a known truth, in the filter's error space:
/// truth ⊟ x̂ with the process model's ⊟ (truth − x̂ for a vector state; a 3-vector rotation for
/// a unit quaternion, and the wrapped difference for an angle).
template <filter_like Filter>
auto estimation_error(const Filter& filter, const typename Filter::state& truth) {
  return detail::boxminus(filter.model(), truth, filter.x());
}

/// The NEES of a filter's current estimate against a known truth: nees(truth ⊟ x̂, P), with the
/// model's ⊟, so that it is right on a manifold too (P is then K × K, K the tangent's size).
template <filter_like Filter>
auto nees(const Filter& filter, const typename Filter::state& truth) {
  return nees(estimation_error(filter, truth), filter.P());
}

/// The normalised innovation squared ν = yᵀ S⁻¹ y of an innovation y and its covariance S (an
/// update_result carries both, and its `nis` already): ν ~ χ²(M) for a consistent filter.
/// Throws std::invalid_argument unless y is finite and S symmetric positive definite.
template <class DY, class DS>
typename DY::Scalar nis(const Eigen::MatrixBase<DY>& innovation, const Eigen::MatrixBase<DS>& S) {
  detail::check_quadratic_form_shapes<DY, DS>();
  constexpr int m = DY::RowsAtCompileTime;
  using scalar = typename DY::Scalar;
  return detail::normalized_square<m, scalar>(innovation, S, "kf::nis", "innovation",
                                              "the innovation covariance S");
}

/// A two-sided acceptance interval [lower, upper].
struct acceptance_interval {
  double lower = 0.0;  ///< the interval's lower bound
  double upper = 0.0;  ///< the interval's upper bound
  /// True when lower ≤ value ≤ upper (false for a NaN value).
  constexpr bool contains(double value) const noexcept { return value >= lower && value <= upper; }
};

/// The two-sided 1 − alpha acceptance interval of the average of `count` independent χ²(dimension)
/// statistics: their sum is χ²(count·dimension), so the bounds are the α/2 and 1 − α/2 quantiles
/// of χ²(count·dimension) divided by count. `count` is the number of Monte Carlo runs for the
/// run-averaged NEES or NIS at one step, or the number of steps for the time-averaged NIS of one
/// run (whose innovations are independent). Throws std::invalid_argument unless dimension ≥ 1,
/// count ≥ 1 and 0 < alpha < 1.
inline acceptance_interval averaged_chi_square_bounds(int dimension, int count,
                                                      double alpha = 0.05) {
  constexpr const char* who = "kf::averaged_chi_square_bounds";
  if (dimension < 1 || count < 1)
    throw std::invalid_argument(std::string(who) + ": dimension and count must be at least 1");
  detail::check_alpha(alpha, who);
  const double dof = static_cast<double>(dimension) * static_cast<double>(count);
  return {detail::chi_squared_quantile(dof, alpha / 2) / count,
          detail::chi_squared_quantile(dof, 1 - alpha / 2) / count};
}

/// A chi-square statistic (NEES or NIS) averaged over Monte Carlo runs at every step, against the
/// two-sided acceptance interval of that average.
struct averaged_statistic {
  std::vector<double> average;   ///< per step: the mean over the runs
  acceptance_interval bounds;    ///< of each step's average, at probability 1 − alpha
  int dimension = 0;             ///< the statistic's degrees of freedom (N for NEES, M for NIS)
  int runs = 0;                  ///< the number of Monte Carlo runs averaged
  std::size_t steps_inside = 0;  ///< steps whose average lies inside `bounds`
  double overall_mean = 0.0;     ///< over every step and run; `dimension` is expected
  double alpha = 0.0;            ///< the bounds' two-sided probability of a false rejection

  /// The fraction of steps whose average lies inside the bounds: about 1 − alpha for a
  /// consistent filter, well below for an inconsistent one.
  double fraction_inside() const {
    return average.empty()
               ? 0.0
               : static_cast<double>(steps_inside) / static_cast<double>(average.size());
  }
};

/// Averages per_run[r][k], the statistic of run r at step k, over the runs and tests each step's
/// average against averaged_chi_square_bounds(dimension, runs, alpha). Every run must have the
/// same number of steps and every value be finite and non-negative (std::invalid_argument
/// otherwise). The result does not depend on the order of the runs beyond rounding.
inline averaged_statistic average_over_runs(const std::vector<std::vector<double>>& per_run,
                                            int dimension, double alpha = 0.05) {
  constexpr const char* who = "kf::average_over_runs";
  if (per_run.empty()) throw std::invalid_argument(std::string(who) + ": no runs");
  const std::size_t steps = per_run.front().size();
  if (steps == 0) throw std::invalid_argument(std::string(who) + ": the runs have no steps");
  averaged_statistic out;
  out.dimension = dimension;
  out.runs = static_cast<int>(per_run.size());
  out.alpha = alpha;
  out.bounds = averaged_chi_square_bounds(dimension, out.runs, alpha);
  out.average.assign(steps, 0.0);
  for (std::size_t r = 0; r < per_run.size(); ++r) {
    if (per_run[r].size() != steps)
      throw std::invalid_argument(std::string(who) + ": run " + std::to_string(r) + " has " +
                                  std::to_string(per_run[r].size()) + " steps, run 0 has " +
                                  std::to_string(steps));
    for (std::size_t k = 0; k < steps; ++k) {
      const double v = per_run[r][k];
      if (!(std::isfinite(v) && v >= 0.0))
        throw std::invalid_argument(std::string(who) + ": run " + std::to_string(r) + ", step " +
                                    std::to_string(k) + ": not a finite non-negative statistic");
      out.average[k] += v;
    }
  }
  double sum = 0.0;
  for (double& a : out.average) {
    sum += a;
    a /= static_cast<double>(out.runs);
    if (out.bounds.contains(a)) ++out.steps_inside;
  }
  out.overall_mean = sum / (static_cast<double>(steps) * out.runs);
  return out;
}

/// The whiteness test of a sequence: its normalised autocorrelation at lags 1 … L, each against
/// its two-sided bound, and the portmanteau statistic of all lags together.
struct whiteness_result {
  std::vector<double> autocorrelation;  ///< ρ(j) for j = 1 … L (index j − 1)
  std::vector<double> bound;            ///< ±bound[j − 1] is ρ(j)'s acceptance interval
  std::size_t lags_outside = 0;         ///< lags with |ρ(j)| > bound: about alpha·L if white
  double statistic = 0.0;   ///< Σⱼ ρ(j)²/σⱼ², σⱼ² = ρ(j)'s variance: χ²(L) if white
  double threshold = 0.0;   ///< the 1 − alpha quantile of χ²(L)
  std::size_t samples = 0;  ///< N, the length of the sequence
  int dimension = 0;        ///< m, the dimension of each element
  double alpha = 0.0;       ///< the probability of rejecting a white sequence

  /// The joint test at level alpha: statistic ≤ threshold. A white sequence fails it with
  /// probability alpha; an autocorrelated one (a mistuned filter's innovations) fails it.
  bool white() const noexcept { return statistic <= threshold; }
};

namespace detail {

/// The test on N elements of dimension m given their inner products: dot(k, l) = u_kᵀ u_l.
/// ρ(j) = Σₖ u_kᵀ u_{k+j} / √(Σₖ u_kᵀ u_k · Σₖ u_{k+j}ᵀ u_{k+j}), the sums over k = 0 … N − 1 − j.
/// For u_k independent N(0, I_m), ρ(j) is asymptotically N(0, 1/((N − j) m)) and independent
/// across lags, which gives the bounds z_{1−α/2}/√((N − j) m) and the Box–Pierce-type statistic
/// Σⱼ (N − j) m ρ(j)² ~ χ²(L).
template <class Dot>
whiteness_result whiteness_from_products(std::size_t samples, int dimension, int max_lag,
                                         double alpha, const Dot& dot) {
  constexpr const char* who = "kf::whiteness_test";
  check_alpha(alpha, who);
  if (max_lag < 1 || static_cast<std::size_t>(max_lag) >= samples)
    throw std::invalid_argument(std::string(who) +
                                ": max_lag must lie in [1, N − 1], N = " + std::to_string(samples));
  whiteness_result out;
  out.samples = samples;
  out.dimension = dimension;
  out.alpha = alpha;
  const double z = boost::math::quantile(boost::math::normal_distribution<double>(), 1 - alpha / 2);
  out.threshold = chi_squared_quantile(max_lag, 1 - alpha);
  for (int j = 1; j <= max_lag; ++j) {
    const std::size_t lag = static_cast<std::size_t>(j);
    const std::size_t terms = samples - lag;
    double cross = 0, head = 0, tail = 0;
    for (std::size_t k = 0; k < terms; ++k) {
      cross += dot(k, k + lag);
      head += dot(k, k);
      tail += dot(k + lag, k + lag);
    }
    if (!(head > 0 && tail > 0))
      throw std::invalid_argument(std::string(who) + ": the sequence is zero over lag " +
                                  std::to_string(j) + "'s window");
    const double rho = cross / std::sqrt(head * tail);
    const double n_eff = static_cast<double>(terms) * dimension;
    out.autocorrelation.push_back(rho);
    out.bound.push_back(z / std::sqrt(n_eff));
    if (std::abs(rho) > out.bound.back()) ++out.lags_outside;
    out.statistic += n_eff * rho * rho;
  }
  return out;
}

}  // namespace detail

/// The whiteness test of a scalar sequence (Bar-Shalom, Li & Kirubarajan 2001, §5.4.2): ρ(j) at
/// lags 1 … max_lag with the bounds ±z_{1−α/2}/√(N − j). The sequence should have a constant
/// variance under the null hypothesis: pass normalised innovations yₖ/√Sₖ, or use the vector
/// overload, which normalises. The mean is not removed: a biased sequence is not white either.
/// Throws std::invalid_argument for a non-finite value, an all-zero window, max_lag outside
/// [1, N − 1] or alpha outside (0, 1). The normal approximation wants N − max_lag ≳ 50.
inline whiteness_result whiteness_test(const std::vector<double>& sequence, int max_lag,
                                       double alpha = 0.05) {
  for (std::size_t k = 0; k < sequence.size(); ++k)
    if (!std::isfinite(sequence[k]))
      throw std::invalid_argument("kf::whiteness_test: element " + std::to_string(k) +
                                  " is not finite");
  return detail::whiteness_from_products(
      sequence.size(), 1, max_lag, alpha,
      [&](std::size_t k, std::size_t l) { return sequence[k] * sequence[l]; });
}

/// The whiteness test of a vector innovation sequence y_k with the covariances S_k the filter
/// gave them (update_result's innovation and innovation_covariance). Each is whitened first,
/// u_k = L_k⁻¹ y_k with S_k = L_k L_kᵀ, so that for a consistent filter u_k ~ N(0, I_M)
/// independently, even while S_k changes; then ρ(j) = Σ u_kᵀ u_{k+j} / √(Σ u_kᵀu_k Σ
/// u_{k+j}ᵀu_{k+j}) as for scalars, with bounds ±z_{1−α/2}/√((N − j) M). Throws
/// std::invalid_argument as the scalar form does, for sequences of different lengths, and for an
/// S_k that is not symmetric positive definite.
template <int M, class Scalar>
whiteness_result whiteness_test(const std::vector<vector<M, Scalar>>& innovations,
                                const std::vector<matrix<M, M, Scalar>>& covariances, int max_lag,
                                double alpha = 0.05) {
  if (innovations.size() != covariances.size())
    throw std::invalid_argument("kf::whiteness_test: " + std::to_string(innovations.size()) +
                                " innovations but " + std::to_string(covariances.size()) +
                                " covariances");
  std::vector<vector<M, double>> u(innovations.size());
  for (std::size_t k = 0; k < innovations.size(); ++k) {
    if (!innovations[k].allFinite())
      throw std::invalid_argument("kf::whiteness_test: innovation " + std::to_string(k) +
                                  " is not finite");
    matrix<M, M, Scalar> L = covariances[k];
    if (!covariances[k].allFinite() || !detail::plausible_covariance(covariances[k]) ||
        !detail::cholesky_in_place(L))
      throw std::invalid_argument("kf::whiteness_test: covariance " + std::to_string(k) +
                                  " is not finite and symmetric positive definite");
    matrix<M, 1, Scalar> w = innovations[k];
    detail::forward_substitute(L, w);
    u[k] = w.template cast<double>();
  }
  return detail::whiteness_from_products(
      u.size(), M, max_lag, alpha, [&](std::size_t k, std::size_t l) { return u[k].dot(u[l]); });
}

}  // namespace kf
