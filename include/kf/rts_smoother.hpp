// SPDX-License-Identifier: MIT
// Fixed-interval smoothing over a stored forward pass: the Rauch–Tung–Striebel smoother for
// kf::ekf and kf::sr_ekf, and Särkkä's unscented RTS smoother (2008) for kf::ukf and kf::sr_ukf,
// chosen from the filter's type. Each backward step recomputes the prediction from the filtered
// estimate with the filter's own model (its Jacobian, or sigma points of the filter's scheme), so
// a pass stores only the filtered estimates and the (u, dt) of each prediction. The square-root
// filters get a square-root smoother: the smoothed factor comes from one QR of a sum of squares.
#pragma once

#include <cmath>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky.hpp"
#include "kf/detail/model_access.hpp"
#include "kf/detail/sigma_square_root.hpp"
#include "kf/detail/square_root.hpp"
#include "kf/detail/unscented_transform.hpp"
#include "kf/forward_pass.hpp"
#include "kf/result.hpp"
#include "kf/sigma_points.hpp"

namespace kf {

/// The smoother a filter gets.
enum class smoother_kind {
  rts,  ///< Rauch–Tung–Striebel, re-linearised at each filtered estimate (ekf, sr_ekf)
  unscented_rts,  ///< Särkkä's unscented RTS, sigma points of each filtered estimate (ukf, sr_ukf)
};

/// The smoother kf::smooth runs for a filter type.
template <class Filter>
inline constexpr smoother_kind smoother_for =
    unscented_filter<Filter> ? smoother_kind::unscented_rts : smoother_kind::rts;

namespace detail {

/// The sigma-point weights an unscented filter's smoother needs (nothing for the others), and
/// for a square-root one the same square-root sigma-point steps as kf::sr_ukf's.
template <class Filter, bool = unscented_filter<Filter>>
struct smoother_weights {
  explicit smoother_weights(const Filter&) {}
};

template <class Filter>
struct smoother_weights<Filter, true> {
  using transform_type = unscented_transform<typename Filter::process_type,
                                             typename filter_traits<Filter>::scheme_type>;
  using weights_type = typename transform_type::weights_type;
  using scalar = scalar_of<typename Filter::state>;
  static constexpr int points = weights_type::count;
  using steps_type = sigma_square_root<weights_type::dimension, points, scalar>;

  explicit smoother_weights(const Filter& filter)
      : ut(filter.scheme()), steps(make_steps(ut.weights())) {}

  /// The filter's unscented transform: its scheme, and the same weights.
  transform_type ut;
  /// √Wcᵢ and the centre weight, for the square-root smoother's QR (square-root filters only:
  /// the conventional smoother never reads them, and its scheme's weights need not have roots).
  [[no_unique_address]] std::conditional_t<square_root_filter<Filter>, steps_type, absent> steps;

 private:
  static auto make_steps(const weights_type& weights) {
    if constexpr (square_root_filter<Filter>) {
      return steps_type(weights, filter_traits<Filter>::name);
    } else {
      (void)weights;
      return absent{};
    }
  }
};

/// One backward step of the smoother of a filter type: (x_{k|n}, P_{k|n}) from the filtered
/// (x_k, P_k), the prediction k → k + 1 and (x_{k+1|n}, P_{k+1|n}). kf::smooth and
/// kf::fixed_lag_smoother share it, so they agree to the last bit.
///
/// With the predicted x⁻ and P⁻ of step k + 1 recomputed from (x_k, P_k) and the cross-covariance
/// Pxx⁻ between x_k and x_{k+1} (P_k Fᵀ for RTS; Σ Wcᵢ (χᵢ ⊟ x_k)(Yᵢ ⊟ x⁻)ᵀ over the sigma points
/// χᵢ of (x_k, P_k) and Yᵢ = f(χᵢ) for the unscented form):
///   C = Pxx⁻ (P⁻)⁻¹,  x_{k|n} = x_k ⊞ C (x_{k+1|n} ⊟ x⁻),
///   P_{k|n} = P_k + C (P_{k+1|n} − P⁻) Cᵀ                                   (ekf, ukf),
///   S_{k|n} from the QR of [(I − C F) S_k, C √Q, C S_{k+1|n}]                (sr_ekf),
///   S_{k|n} from the QR of [√Wcᵢ (χᵢ ⊟ x_k − C (Yᵢ ⊟ x⁻)), C √Q, C S_{k+1|n}] (sr_ukf; the centre
///           point by a rank-one update, or a downdate when Wc₀ < 0).
/// The last two are P_k − C P⁻ Cᵀ + C P_{k+1|n} Cᵀ written as sums of squares (C P⁻ = Pxx⁻ makes
/// the cross terms cancel), so the smoothed factor is positive semi-definite by construction.
template <class Filter>
class backward_step {
 public:
  using estimate = gaussian_estimate<Filter>;
  using process = typename Filter::process_type;
  using state = typename Filter::state;
  using tangent = safe_tangent<process>;  ///< the error space (the state, unless on a manifold)
  using scalar = scalar_of<state>;
  using covariance = typename Filter::covariance;
  static constexpr int N = covariance::RowsAtCompileTime;  ///< the error dimension
  static constexpr bool square_root = square_root_filter<Filter>;
  static constexpr bool unscented = unscented_filter<Filter>;

  /// Uses the filter's model (and scheme weights); the filter must outlive the step object.
  explicit backward_step(const Filter& filter) : model_(filter.model()), sigma_(filter) {}

  /// Writes (x_{k|n}, P_{k|n}) to `out` and returns status::accepted, or returns why not and leaves
  /// `out` as it was: invalid_time_step (dt), non_finite_input (u), non_finite_model (f, F, Q or
  /// the result), not_positive_definite (Q; the predicted covariance P⁻ singular to working
  /// precision, so that the gain C is undetermined; or a smoothed covariance that is not positive
  /// definite), or downdate_failed (sr_ukf with a negative centre weight).
  status operator()(const estimate& filtered, const prediction<Filter>& t, const estimate& next,
                    estimate& out) const {
    if (!valid_dt(t.dt)) return status::invalid_time_step;
    if (!all_finite(t.u)) return status::non_finite_input;
    if constexpr (unscented) {
      return unscented_step(filtered, t, next, out);
    } else {
      return linearized_step(filtered, t, next, out);
    }
  }

 private:
  /// P⁻ = L Lᵀ is usable for the gain when every Cholesky pivot Lᵢᵢ² stays above rounding of the
  /// diagonal entry P⁻ᵢᵢ = ‖row i of L‖² it came from: Lᵢᵢ² / P⁻ᵢᵢ is 1 minus the squared
  /// multiple correlation of component i with the ones before it, so the test does not depend on
  /// units, and it fails exactly when a component is a combination of the others to working
  /// precision.
  static bool usable_factor(const covariance& L) {
    const scalar tol = scalar(N) * std::numeric_limits<scalar>::epsilon();
    for (int i = 0; i < N; ++i) {
      const scalar d = L(i, i) * L(i, i);
      if (!(L(i, i) > scalar(0)) || !(d > tol * L.row(i).squaredNorm())) return false;
    }
    return true;
  }

  /// C = Pxx⁻ (P⁻)⁻¹ from B = Pxx⁻ᵀ and P⁻ = L Lᵀ: two triangular solves give Cᵀ = (P⁻)⁻¹ B,
  /// transposed by a loop (constructing a square matrix from an Eigen transpose expression trips
  /// g++'s -Wmaybe-uninitialized in builds with Eigen's aliasing checks on).
  static covariance gain(const covariance& L, covariance B) {
    forward_substitute(L, B);
    back_substitute_transposed(L, B);
    covariance C;
    for (int j = 0; j < N; ++j)
      for (int i = 0; i < N; ++i) C(i, j) = B(j, i);
    return C;
  }

  state smoothed_mean(const state& x, const covariance& C, const state& next_x,
                      const state& x_pred) const {
    return boxplus(model_, x, tangent(C * boxminus(model_, next_x, x_pred)));
  }

  static status finish_conventional(const state& xs, covariance Ps, estimate& out) {
    symmetrize(Ps);
    if (!xs.allFinite() || !Ps.allFinite()) return status::non_finite_model;
    if (!cholesky_factor(Ps)) return status::not_positive_definite;
    out = estimate(xs, Ps);
    return status::accepted;
  }

  static status finish_square_root(const state& xs, const covariance& Ss, estimate& out) {
    if (!xs.allFinite() || !Ss.allFinite()) return status::non_finite_model;
    if (!(Ss.diagonal().array() > scalar(0)).all()) return status::not_positive_definite;
    out = estimate(xs, Ss);
    return status::accepted;
  }

  status linearized_step(const estimate& filtered, const prediction<Filter>& t,
                         const estimate& next, estimate& out) const {
    const state& x = filtered.x();
    // The model's joint linearize when it has one (the filter's own predict used it too).
    const auto [x_pred, F, Q] = linearize_step(model_, x, t.u, t.dt);
    if (!x_pred.allFinite() || !F.allFinite() || !Q.allFinite()) return status::non_finite_model;
    if constexpr (square_root) {
      const auto sqrt_Q = psd_square_root(Q);
      if (!sqrt_Q) return status::not_positive_definite;
      const covariance& S = filtered.stored();
      const covariance FS = F * S;
      // [F S, √Q]ᵀ as kf::sr_ekf triangularises it, √Qᵀ the triangle it starts from.
      const covariance S_pred =
          lower_triangularize_with_factor(covariance(FS.transpose()), *sqrt_Q);
      if (!S_pred.allFinite()) return status::non_finite_model;
      if (!usable_factor(S_pred)) return status::not_positive_definite;
      // Pxx⁻ᵀ = F P_k = (F S) Sᵀ.
      const covariance C = gain(S_pred, covariance(FS * S.transpose()));
      const state xs = smoothed_mean(x, C, next.x(), x_pred);
      matrix<3 * N, N, scalar> post;
      post.template topRows<N>() = ((covariance::Identity() - C * F) * S).transpose();
      post.template middleRows<N>(N) = (C * *sqrt_Q).transpose();
      post.template bottomRows<N>() = (C * next.stored()).transpose();
      return finish_square_root(xs, lower_triangularize(post), out);
    } else {
      if (!plausible_covariance(Q)) return status::not_positive_definite;
      const covariance& P = filtered.stored();
      const covariance FP = F * P;
      covariance P_pred = FP * F.transpose() + Q;
      symmetrize(P_pred);
      if (!P_pred.allFinite()) return status::non_finite_model;
      const auto L = cholesky_factor(P_pred);
      if (!L || !usable_factor(*L)) return status::not_positive_definite;
      const covariance C = gain(*L, FP);
      const state xs = smoothed_mean(x, C, next.x(), x_pred);
      return finish_conventional(xs, P + C * (next.stored() - P_pred) * C.transpose(), out);
    }
  }

  status unscented_step(const estimate& filtered, const prediction<Filter>& t, const estimate& next,
                        estimate& out) const {
    using weights = smoother_weights<Filter>;
    constexpr int points = weights::points;
    const auto& ut = sigma_.ut;
    const auto& w = ut.weights();
    const state& x = filtered.x();
    covariance L;
    if constexpr (square_root) {
      L = filtered.stored();
    } else {
      const auto factor = cholesky_factor(filtered.stored());
      if (!factor) return status::not_positive_definite;
      L = *factor;
    }
    const auto minus = [this](const state& a, const state& b) { return boxminus(model_, a, b); };
    const auto [Y, Q, chi] = ut.propagate(model_, x, L, t.u, t.dt);
    if (!Y.allFinite() || !Q.allFinite()) return status::non_finite_model;
    state x_pred;
    matrix<N, points, scalar> dY;
    ut.mean_and_deviations(model_, Y, x_pred, dY);
    const matrix<N, points, scalar> dX = deviations(chi, x, minus);
    // Pxx⁻ᵀ = Σ Wcᵢ (Yᵢ ⊟ x⁻)(χᵢ ⊟ x_k)ᵀ.
    const covariance Pxx_t = dY * w.Wc.asDiagonal() * dX.transpose();
    if constexpr (square_root) {
      const auto sqrt_Q = psd_square_root(Q);
      if (!sqrt_Q) return status::not_positive_definite;
      const auto& steps = sigma_.steps;
      covariance S_pred = steps.triangularize_with_factor(dY, *sqrt_Q);
      if (!(S_pred.diagonal().array() > scalar(0)).all()) return status::not_positive_definite;
      if (const status s = steps.center_update(S_pred, tangent(dY.col(0))); s != status::accepted)
        return s;
      if (!S_pred.allFinite() || !x_pred.allFinite()) return status::non_finite_model;
      if (!usable_factor(S_pred)) return status::not_positive_definite;
      const covariance C = gain(S_pred, Pxx_t);
      const state xs = smoothed_mean(x, C, next.x(), x_pred);
      const matrix<N, points, scalar> E = dX - C * dY;
      matrix<N, 2 * N, scalar> B;
      B.template leftCols<N>() = C * *sqrt_Q;
      B.template rightCols<N>() = C * next.stored();
      covariance Ss = steps.triangularize(E, B);
      if (!(Ss.diagonal().array() > scalar(0)).all()) return status::not_positive_definite;
      if (const status s = steps.center_update(Ss, tangent(E.col(0))); s != status::accepted)
        return s;
      return finish_square_root(xs, Ss, out);
    } else {
      if (!plausible_covariance(Q)) return status::not_positive_definite;
      covariance P_pred = dY * w.Wc.asDiagonal() * dY.transpose() + Q;
      symmetrize(P_pred);
      if (!P_pred.allFinite() || !x_pred.allFinite()) return status::non_finite_model;
      const auto L_pred = cholesky_factor(P_pred);
      if (!L_pred || !usable_factor(*L_pred)) return status::not_positive_definite;
      const covariance C = gain(*L_pred, Pxx_t);
      const state xs = smoothed_mean(x, C, next.x(), x_pred);
      return finish_conventional(
          xs, filtered.stored() + C * (next.stored() - P_pred) * C.transpose(), out);
    }
  }

  const process& model_;
  smoother_weights<Filter> sigma_;
};

}  // namespace detail

/// The result of kf::smooth: the smoothed estimates x_{k|n}, P_{k|n} of every step k = 0..n of the
/// pass, in the filter's representation (P, or the factor S for a square-root filter). On any
/// status but `accepted` the estimates are empty and `failed_step` is the step k whose backward
/// step k ← k + 1 failed (the pass runs from n down to 0).
template <class Filter>
struct [[nodiscard]] smoothed_trajectory {
  kf::status status = kf::status::accepted;          ///< accepted, or why a backward step failed
  std::size_t failed_step = 0;                       ///< k, when the step k ← k + 1 failed
  std::vector<gaussian_estimate<Filter>> estimates;  ///< steps 0..n in order; empty on failure

  /// True when the pass was smoothed (status accepted).
  constexpr explicit operator bool() const noexcept { return status == kf::status::accepted; }
};

/// Smooths a stored forward pass with the smoother of the filter's type (smoother_for<Filter>):
/// RTS for kf::ekf and kf::sr_ekf, the unscented RTS for kf::ukf and kf::sr_ukf, in square-root
/// form for the square-root filters. `filter` supplies the model (and the sigma-point scheme) that
/// the backward steps recompute each prediction with: normally the filter that made the pass.
/// Cost: one prediction's worth of work plus a few N³ per step (see docs/smoothing.md); memory:
/// the result's std::vector of n + 1 estimates.
template <class Filter>
smoothed_trajectory<Filter> smooth(const Filter& filter, const forward_pass<Filter>& pass) {
  smoothed_trajectory<Filter> result;
  const std::size_t n = pass.size();
  result.estimates.resize(n);
  result.estimates[n - 1] = pass.filtered(n - 1);
  const detail::backward_step<Filter> step(filter);
  for (std::size_t k = n - 1; k-- > 0;) {
    const status s = step(pass.filtered(k), pass.prediction_from(k), result.estimates[k + 1],
                          result.estimates[k]);
    if (s != status::accepted) {
      result.status = s;
      result.failed_step = k;
      result.estimates.clear();
      return result;
    }
  }
  return result;
}

/// Smooths what a recorder recorded, with its filter's model.
template <class Filter>
smoothed_trajectory<Filter> smooth(const recorder<Filter>& recorded) {
  return smooth(recorded.filter(), recorded.pass());
}

}  // namespace kf
