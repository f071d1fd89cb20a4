// SPDX-License-Identifier: MIT
// kf::sr_ekf, the square-root extended Kalman filter: it keeps a lower-triangular factor S with
// P = S Sᵀ and updates it by orthogonal (QR) array algorithms, never by refactoring P. Its P is
// positive semi-definite by construction and it keeps about twice the digits of the covariance
// form on ill-conditioned problems (Grewal & Andrews, Kalman Filtering, ch. 6). The shell it
// shares with the other filters is detail/filter_shell.hpp; this file is its algebra.
#pragma once

#include <utility>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky.hpp"
#include "kf/detail/filter_shell.hpp"
#include "kf/detail/innovation.hpp"
#include "kf/detail/products.hpp"
#include "kf/detail/square_root.hpp"

namespace kf {

/// The square-root extended Kalman filter; the same models as kf::ekf.
///
/// predict: S⁻ from the QR triangularisation of the pre-array [F S, √Q]ᵀ, so that
///          S⁻ S⁻ᵀ = F S Sᵀ Fᵀ + Q.
/// update:  the array algorithm of Morf & Kailath (1975): an orthogonal Θ takes
///          [√R  H S; 0  S] to the lower-triangular [√S_y 0; K̄ S⁺], with √S_y √S_yᵀ = H P Hᵀ + R,
///          K̄ = P Hᵀ √S_y⁻ᵀ (so K = K̄ √S_y⁻¹) and S⁺ S⁺ᵀ = P − K̄ K̄ᵀ.
///
/// predict, update, x(), P(), sqrt_P(), reset and the other members every filter shares are its
/// base's, kf::detail::filter_shell (not in this reference): the main page lists them.
template <class Process>
class sr_ekf : public detail::filter_shell<sr_ekf<Process>> {
  using shell = detail::filter_shell<sr_ekf<Process>>;
  friend shell;

 public:
  using shell::N;
  using typename shell::state, typename shell::tangent, typename shell::covariance,
      typename shell::scalar;

  /// Starts from x0 and P0 (factored here, once). Throws std::invalid_argument if x0 is not
  /// finite, P0 is not symmetric positive definite, or an option is out of range.
  sr_ekf(Process model, const state& x0, const covariance& P0, filter_options options = {})
      : shell(std::move(model), x0, P0, options) {}

 private:
  /// S⁻ from the pre-array [F S, √Q]ᵀ, whose lower block √Qᵀ is triangular already.
  status time_update(const typename shell::linearized_step& step, state& x, covariance& S) const {
    covariance sqrt_Q;
    if (const status s = this->process_noise_factor(step.Q, sqrt_Q); s != status::accepted)
      return s;
    const covariance FS_t = detail::product(step.F, this->sqrt_P()).transpose();
    x = step.x;
    S = detail::lower_triangularize_with_factor(FS_t, sqrt_Q);
    return status::accepted;
  }

  template <class Measurement, class Observed, int M>
  status correct(const Measurement&, const Observed& observed, const vector<M, scalar>&,
                 const matrix<M, M, scalar>& R, const matrix<M, M, scalar>& sqrt_R,
                 update_result<M, scalar>& result, tangent& dx, covariance& S) const {
    const auto& H = detail::dense_jacobian<N, scalar>(observed.H);
    const covariance& S_prior = this->sqrt_P();
    const matrix<M, N, scalar> HS = H * S_prior;
    const auto full = array_update<M>(sqrt_R, HS, S_prior);
    result.innovation_covariance = full.sqrt_Sy * full.sqrt_Sy.transpose();
    if (const status s = innovation_statistics(full.sqrt_Sy, result); s != status::accepted)
      return s;
    if (this->options_.sequential_updates && R.isDiagonal(scalar(0))) {
      // The exact innovation covariance for the result and the gate came from the full array;
      // then one 1-dimensional array update per component, linearised at the prior (equal to the
      // vector update).
      dx.setZero();
      S = S_prior;
      for (int i = 0; i < M; ++i) {
        const matrix<1, 1, scalar> sqrt_Ri{sqrt_R(i, i)};
        const matrix<1, N, scalar> HSi = H.row(i) * S;
        const auto step = array_update<1>(sqrt_Ri, HSi, S);
        if (!(step.sqrt_Sy(0, 0) > scalar(0))) return status::not_positive_definite;
        // The gain K̄/√S_y first: dividing a huge residual by a small √S_y could overflow.
        dx += (step.Kbar / step.sqrt_Sy(0, 0)) * (result.innovation[i] - H.row(i).dot(dx));
        S = step.S;
      }
    } else {
      // K y = K̄ √S_y⁻¹ y.
      dx = detail::whitened_correction(full.Kbar, result.innovation, [&](vector<M, scalar> v) {
        detail::forward_substitute(full.sqrt_Sy, v);
        return v;
      });
      S = full.S;
    }
    // The shell's commit refuses a zero pivot (an update that rounds some variance to nothing
    // would leave P singular).
    return status::accepted;
  }

  template <int M>
  struct post_array {
    matrix<M, M, scalar> sqrt_Sy;
    matrix<N, M, scalar> Kbar;
    covariance S;
  };

  /// Triangularises [√R  H S; 0  S] (lower form) through the QR factorisation of its transpose.
  template <int M>
  static post_array<M> array_update(const matrix<M, M, scalar>& sqrt_R,
                                    const matrix<M, N, scalar>& HS, const covariance& S) {
    matrix<M + N, M + N, scalar> pre_T = matrix<M + N, M + N, scalar>::Zero();
    pre_T.template topLeftCorner<M, M>() = sqrt_R.transpose();
    pre_T.template bottomLeftCorner<N, M>() = HS.transpose();
    pre_T.template bottomRightCorner<N, N>() = S.transpose();
    const matrix<M + N, M + N, scalar> post = detail::lower_triangularize(pre_T);
    return {post.template topLeftCorner<M, M>(), post.template bottomLeftCorner<N, M>(),
            post.template bottomRightCorner<N, N>()};
  }

  /// The NIS from the factor √S_y, and the gate.
  template <int M>
  status innovation_statistics(const matrix<M, M, scalar>& sqrt_Sy,
                               update_result<M, scalar>& result) const {
    // √S_y finite is not enough: S_y = √S_y √S_yᵀ must be representable too.
    if (!detail::finite(sqrt_Sy) || !detail::finite(result.innovation_covariance))
      return status::non_finite_model;
    if (!(sqrt_Sy.diagonal().array() > scalar(0)).all()) return status::not_positive_definite;
    vector<M, scalar> w = result.innovation;
    detail::forward_substitute(sqrt_Sy, w);
    result.nis = detail::whitened_nis(w);
    if (!this->passes_gate(result)) return result.status;
    return status::accepted;
  }
};

/// kf::sr_ekf's traits: its process model, no sigma-point scheme, only the factor S stored.
template <class Process>
struct filter_traits<sr_ekf<Process>>
    : detail::traits_of<Process, void, covariance_storage::factor> {
  static constexpr const char* name = "kf::sr_ekf";  ///< the filter's name in messages
  /// With a declared Q_sparsity the time update checks Q itself (process_noise_factor), its
  /// finiteness and its zeros together.
  static constexpr bool checks_Q = declares_Q_sparsity<Process>;
};

///@{

/// Deduces the process model's type: `kf::sr_ekf filter{model, x0, P0};`.
template <class Process, class State, class Covariance>
sr_ekf(Process, State, Covariance) -> sr_ekf<Process>;
template <class Process, class State, class Covariance>
sr_ekf(Process, State, Covariance, filter_options) -> sr_ekf<Process>;
///@}

}  // namespace kf
