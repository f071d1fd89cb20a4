// SPDX-License-Identifier: MIT
// kf::guarded_filter: any of the four filters under an optional covariance-health policy, for the
// long runs of a navigation system. Variance floors keep the filter from becoming so sure of a
// state that it stops listening (a bias without process noise, after hours of updates); ceilings
// bound what a long coast can grow to; a divergence monitor watches the NIS over a sliding window
// of updates and, if asked to, inflates P when the innovations stay larger than the filter's own
// covariance says they can be; a recovery re-initialises P when the filter has refused one step
// after another because of its own covariance (a P0 of 1e-300 next to 1e300, say, that no update
// can use). Symmetrisation is not a policy: the covariance forms symmetrise
// every P they form, and the square-root forms are symmetric by construction. docs/robustness.md
// explains when to use which.
#pragma once

#include <Eigen/Cholesky>
#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <cstdio>
#include <limits>
#include <stdexcept>
#include <string>
#include <utility>

#include "kf/chi_square.hpp"
#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/result.hpp"
#include "kf/types.hpp"

namespace kf {

/// The policy. The defaults change nothing: no floor, no ceiling, no monitor.
template <int N, class Scalar = double>
struct covariance_health {
  /// The longest window the divergence monitor keeps (its ring buffer is a fixed-size array).
  static constexpr int max_nis_window = 256;

  /// Lower bounds of the variances Pᵢᵢ, 0 for none.
  vector<N, Scalar> variance_floor = vector<N, Scalar>::Zero();
  /// Upper bounds of the variances Pᵢᵢ, +∞ for none.
  vector<N, Scalar> variance_ceiling =
      vector<N, Scalar>::Constant(std::numeric_limits<Scalar>::infinity());
  /// Updates in the divergence monitor's sliding window: 0 turns it off, at most max_nis_window.
  int nis_window = 0;
  /// The monitor flags divergence when the NIS summed over a full window exceeds the p-quantile
  /// of χ² with the window's summed measurement dimension: for a consistent filter the sum is
  /// χ²-distributed with that many degrees of freedom (a little less with the clipping below), so
  /// p = 0.999 raises a false alarm at most about once in a thousand updates.
  double divergence_probability = 0.999;
  /// On divergence, P ← λ P with this λ (1: report only), and the window starts again.
  double divergence_inflation = 1.0;
  /// Recovery: after this many predicts in a row, or this many updates in a row, that the filter
  /// refused for a reason of its own (any status but accepted, gated, non_finite_input and
  /// invalid_time_step: its covariance or the model's output could not be used), P is
  /// re-initialised to recovery_covariance with x kept, and both counts start again. 0 turns it
  /// off. Predicts and updates are counted apart, since a stuck filter may have either refused
  /// while the other is accepted; an accepted predict resets the predict count, an accepted
  /// update the update count, and a gated update and the caller's bad input (a NaN z, a bad dt)
  /// neither count nor reset them. A sensor whose every update is refused for its own fault (an R
  /// that is not positive definite) also counts: it shows as recoveries that do not help.
  int recovery_after_refusals = 0;
  /// The P of a recovery, symmetric positive definite: what the caller would start the filter
  /// with knowing only x (often its P0, if P0 was sound).
  matrix<N, N, Scalar> recovery_covariance = matrix<N, N, Scalar>::Identity();
};

/// What the policy did so far, and the monitor's current window.
struct health_report {
  long long floor_corrections = 0;    ///< steps after which some variance was raised to its floor
  long long ceiling_corrections = 0;  ///< steps after which some variance was cut to its ceiling
  long long divergence_events = 0;    ///< full windows whose NIS sum exceeded the bound
  long long inflations = 0;           ///< times P was inflated after a divergence event
  long long refused_corrections = 0;  ///< corrections the filter refused (P not representable)
  long long recoveries = 0;           ///< times P was re-initialised after refused steps
  int refused_predicts_in_a_row = 0;  ///< predicts refused in a row (counted for recovery)
  int refused_updates_in_a_row = 0;   ///< updates refused in a row (counted for recovery)
  bool diverging = false;             ///< the last full window was over the bound
  int window_updates = 0;             ///< updates now in the window (0 after an event)
  int window_dof = 0;                 ///< their measurement dimensions, summed
  double window_nis = 0.0;            ///< their (clipped) NIS, summed
  double window_bound = 0.0;          ///< the bound of the last full window
};

namespace detail {
/// Throws std::invalid_argument("kf::covariance_health: " + the formatted message). snprintf, not
/// string concatenation: GCC 12 at -O3 warns falsely (-Wrestrict) on std::string's operator+.
template <class... Args>
[[noreturn]] void invalid_health(const char* format, Args... args) {
  char what[192];
  std::snprintf(what, sizeof what, format, args...);
  throw std::invalid_argument(std::string("kf::covariance_health: ") + what);
}

template <int N, class Scalar>
void validate(const covariance_health<N, Scalar>& h) {
  for (int i = 0; i < N; ++i) {
    const double floor = static_cast<double>(h.variance_floor[i]);
    const double ceiling = static_cast<double>(h.variance_ceiling[i]);
    if (!(std::isfinite(floor) && floor >= 0.0))
      invalid_health("variance_floor[%d] must be finite and >= 0, got %g", i, floor);
    if (!(ceiling > 0.0))
      invalid_health("variance_ceiling[%d] must be > 0 (+inf for none), got %g", i, ceiling);
    if (!(floor <= ceiling))
      invalid_health("variance_floor[%d] = %g exceeds variance_ceiling[%d] = %g", i, floor, i,
                     ceiling);
  }
  if (!(h.nis_window >= 0 && h.nis_window <= h.max_nis_window))
    invalid_health("nis_window must be in [0, %d], got %d", h.max_nis_window, h.nis_window);
  if (!(h.divergence_probability > 0.0 && h.divergence_probability < 1.0))
    invalid_health("divergence_probability must be in (0, 1), got %g", h.divergence_probability);
  if (!(std::isfinite(h.divergence_inflation) && h.divergence_inflation >= 1.0))
    invalid_health("divergence_inflation must be finite and >= 1, got %g", h.divergence_inflation);
  if (!(h.recovery_after_refusals >= 0))
    invalid_health("recovery_after_refusals must be >= 0 (0: no recovery), got %d",
                   h.recovery_after_refusals);
  if (h.recovery_after_refusals > 0) {
    const auto& P = h.recovery_covariance;
    // Symmetric to rounding, as every filter's P0 must be (plausible_covariance), then definite.
    if (!P.allFinite() || !plausible_covariance(P) ||
        Eigen::LLT<matrix<N, N, Scalar>>(P).info() != Eigen::Success)
      invalid_health("recovery_covariance must be symmetric positive definite%s",
                     P.allFinite() ? "" : " (it holds a NaN or an Inf)");
  }
}

/// Whether a refused step says something of the filter itself, and so counts towards a recovery:
/// not the gate's verdict, and not the caller's bad input.
constexpr bool counts_for_recovery(status s) {
  return s != status::accepted && s != status::gated && s != status::non_finite_input &&
         s != status::invalid_time_step;
}
}  // namespace detail

/// A filter (kf::ekf, kf::ukf, kf::sr_ekf or kf::sr_ukf) under a covariance_health policy. It has
/// the filter's predict and update, with the same results, and applies the policy after them:
///
/// - after every accepted step, a variance outside [floor, ceiling] (by more than 4ε relative,
///   the rounding of a previous clamp) is set to its bound by the congruence P ← D P D, with
///   dᵢ = √boundᵢ / √Pᵢᵢ for a clamped variance and 1 for the others. It keeps every correlation
///   coefficient and keeps P symmetric positive definite; a square-root filter's factor becomes
///   D S, still lower-triangular with a positive diagonal, at O(N²) cost.
/// - the NIS of every update that got as far as its NIS (accepted or gated: a diverging filter
///   gates everything) enters the window, each one counted up to χ²_{0.99}(m): one outlier, the
///   gate's business, must not look like divergence, while a diverging filter's NIS sits at the
///   clip. When the window is full and its sum exceeds χ²_p(Σ m), divergence is flagged, P is
///   inflated by divergence_inflation, the bounds are applied and the window starts again. A run
///   of gated updates can so end in an inflation: the update itself changed nothing, the policy
///   then acted on what the window showed.
///
/// - after recovery_after_refusals predicts, or updates, in a row refused for a reason of the
///   filter's own (see covariance_health), P is re-initialised to recovery_covariance, x kept. A
///   filter whose P0 mixed 1e-300 and 1e300 variances, which every update refused for ever, so
///   listens again.
///
/// A step the filter rejects (other than a gated update completing a divergent window, or the
/// refusal that triggers a recovery) changes nothing, as with the bare filter. No heap: the window
/// is an array.
template <class Filter>
class guarded_filter {
 public:
  using filter_type = Filter;                        ///< the filter it wraps
  using state = typename Filter::state;              ///< the filter's state type
  using scalar = typename Filter::scalar;            ///< the filter's scalar type
  static constexpr int N = Filter::N;                ///< the dimension of the filter's error space
  using covariance = typename Filter::covariance;    ///< N × N, the type of P
  using policy_type = covariance_health<N, scalar>;  ///< the policy it applies
  /// True when the filter is a square-root one (kf::sr_ekf, kf::sr_ukf): sqrt_P() exists.
  static constexpr bool square_root = filter_traits<Filter>::square_root;

  /// Wraps a filter. Throws std::invalid_argument, naming the field, for a policy out of range.
  guarded_filter(Filter filter, const policy_type& policy)
      : filter_(std::move(filter)), policy_(validated(policy)) {
    for (int m = 1; m < static_cast<int>(nis_clip_.size()); ++m)
      nis_clip_[static_cast<std::size_t>(m)] = chi_square_quantile(nis_clip_probability, m);
  }

  /// The filter's predict (same arguments, same result), then the variance bounds.
  template <class... Args>
  predict_result predict(const Args&... args) {
    const predict_result r = filter_.predict(args...);
    if (r) enforce_bounds();
    count_for_recovery(r.status, report_.refused_predicts_in_a_row);
    return r;
  }

  /// The filter's update (same arguments, same result), then the monitor and the bounds.
  template <class Measurement, class Z>
  auto update(const Measurement& model, const Z& z) {
    auto r = filter_.update(model, z);
    const bool diverged =
        (r.status == status::accepted || r.status == status::gated) &&
        monitor(static_cast<double>(r.nis), static_cast<int>(r.innovation.size()));
    if (diverged && inflate())
      enforce_bounds();  // the inflation may cross a ceiling
    else if (r)
      enforce_bounds();
    count_for_recovery(r.status, report_.refused_updates_in_a_row);
    return r;
  }

  /// The filter's state estimate.
  const state& x() const { return filter_.x(); }
  /// The filter's covariance P.
  decltype(auto) P() const { return filter_.P(); }
  /// The square-root filter's lower-triangular factor S, P = S Sᵀ.
  const covariance& sqrt_P() const requires square_root { return filter_.sqrt_P(); }
  /// The wrapped filter, read-only (its steps go through predict and update above).
  const Filter& filter() const { return filter_; }
  /// The policy, as validated at construction.
  const policy_type& policy() const { return policy_; }
  /// What the policy has done so far: clamps, divergences, recoveries.
  const health_report& health() const { return report_; }

 private:
  static const policy_type& validated(const policy_type& policy) {
    detail::validate(policy);
    return policy;
  }

  vector<N, scalar> variances() const {
    if constexpr (square_root)
      return filter_.sqrt_P().rowwise().squaredNorm();
    else
      return filter_.P().diagonal();
  }

  /// P ← D P D (S ← D S). False when the filter refuses the result (it then keeps its own).
  bool rescale(const vector<N, scalar>& d) {
    status s;
    if constexpr (square_root)
      s = filter_.reset_sqrt(filter_.x(), covariance(d.asDiagonal() * filter_.sqrt_P()));
    else
      s = filter_.reset(filter_.x(), covariance(filter_.P().array() * (d * d.transpose()).array()));
    if (s != status::accepted) ++report_.refused_corrections;
    return s == status::accepted;
  }

  void enforce_bounds() {
    const vector<N, scalar> var = variances();
    vector<N, scalar> d = vector<N, scalar>::Ones();
    bool raised = false;
    bool lowered = false;
    // A clamped variance comes back within a few ulps of its bound; 4ε of slack keeps the next
    // step from counting that rounding as another correction. √bound/√var, not √(bound/var):
    // the quotient of a tiny variance would overflow.
    const scalar slack = scalar(4) * std::numeric_limits<scalar>::epsilon();
    for (int i = 0; i < N; ++i) {
      if (var[i] < policy_.variance_floor[i] * (scalar(1) - slack)) {
        d[i] = std::sqrt(policy_.variance_floor[i]) / std::sqrt(var[i]);
        raised = true;
      } else if (var[i] > policy_.variance_ceiling[i] * (scalar(1) + slack)) {
        d[i] = std::sqrt(policy_.variance_ceiling[i]) / std::sqrt(var[i]);
        lowered = true;
      }
    }
    if (!(raised || lowered) || !rescale(d)) return;
    report_.floor_corrections += raised;
    report_.ceiling_corrections += lowered;
  }

  /// Counts a predict's or an update's status towards a recovery (in `count`, its kind's), and
  /// recovers when the count is full.
  void count_for_recovery(status s, int& count) {
    if (policy_.recovery_after_refusals == 0 || s == status::gated) return;
    if (s == status::accepted) {
      count = 0;
      return;
    }
    if (!detail::counts_for_recovery(s)) return;
    if (++count < policy_.recovery_after_refusals) return;
    report_.refused_predicts_in_a_row = 0;
    report_.refused_updates_in_a_row = 0;
    if (filter_.reset(filter_.x(), policy_.recovery_covariance) != status::accepted) {
      ++report_.refused_corrections;  // x itself is not finite: nothing the guard can mend
      return;
    }
    ++report_.recoveries;
    enforce_bounds();  // a recovery covariance outside the bounds is brought inside them
  }

  /// P ← λ P; true when P was inflated.
  bool inflate() {
    if (!(policy_.divergence_inflation > 1.0)) return false;
    const vector<N, scalar> d =
        vector<N, scalar>::Constant(static_cast<scalar>(std::sqrt(policy_.divergence_inflation)));
    if (!rescale(d)) return false;
    ++report_.inflations;
    return true;
  }

  /// Enters one NIS; true when a full window crosses the bound (the window is then emptied).
  bool monitor(double nis, int m) {
    const int W = policy_.nis_window;
    if (W == 0) return false;
    const double clip = m < static_cast<int>(nis_clip_.size())
                            ? nis_clip_[static_cast<std::size_t>(m)]
                            : chi_square_quantile(nis_clip_probability, m);
    const auto slot = static_cast<std::size_t>(next_);
    window_nis_[slot] = std::isnan(nis) ? clip : std::min(nis, clip);
    window_dof_[slot] = m;
    next_ = (next_ + 1) % W;
    report_.window_updates = std::min(report_.window_updates + 1, W);
    // Summed afresh (at most 256 additions): a running sum would drift by rounding over hours.
    double sum = 0.0;
    int dof = 0;
    for (int i = 0; i < report_.window_updates; ++i) {
      sum += window_nis_[static_cast<std::size_t>(i)];
      dof += window_dof_[static_cast<std::size_t>(i)];
    }
    report_.window_nis = sum;
    report_.window_dof = dof;
    if (report_.window_updates < W) return false;
    if (dof != bound_dof_) {  // the χ² quantile is recomputed only when the dimensions change
      bound_dof_ = dof;
      bound_ = chi_square_quantile(policy_.divergence_probability, dof);
    }
    report_.window_bound = bound_;
    report_.diverging = sum > bound_;
    if (!report_.diverging) return false;
    ++report_.divergence_events;
    report_.window_updates = 0;
    report_.window_nis = 0.0;
    report_.window_dof = 0;
    next_ = 0;
    return true;
  }

  /// Each NIS enters the window clipped at its χ²(m) quantile of this probability.
  static constexpr double nis_clip_probability = 0.99;

  Filter filter_;
  policy_type policy_;
  health_report report_;
  std::array<double, 33> nis_clip_{};
  std::array<double, policy_type::max_nis_window> window_nis_{};
  std::array<int, policy_type::max_nis_window> window_dof_{};
  int next_ = 0;
  int bound_dof_ = 0;
  double bound_ = 0.0;
};

/// Deduces the filter type: `kf::guarded_filter guarded{filter, policy};`.
template <class Filter, class Policy>
guarded_filter(Filter, Policy) -> guarded_filter<Filter>;

}  // namespace kf
