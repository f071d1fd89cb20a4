// SPDX-License-Identifier: MIT
// kf::ekf, the extended Kalman filter: covariance form, Jacobians from the model or by automatic
// differentiation, Joseph-form update. It is the reference the other variants are measured
// against: on a linear-Gaussian model it is the exact Kalman filter. The shell it shares with the
// other filters (checks, statuses, commit) is detail/filter_shell.hpp; this file is its algebra.
#pragma once

#include <cmath>
#include <utility>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/filter_shell.hpp"
#include "kf/detail/innovation.hpp"
#include "kf/detail/products.hpp"

namespace kf {

template <class Process>
class ekf;

/// kf::ekf's traits: its process model, no sigma-point scheme, P stored as itself.
template <class Process>
struct filter_traits<ekf<Process>>
    : detail::traits_of<Process, void, covariance_storage::covariance> {
  static constexpr const char* name = "kf::ekf";  ///< the filter's name in messages
  /// With a declared F_sparsity (Q_sparsity) the time update checks F (Q) itself, its
  /// finiteness and its zeros together.
  static constexpr bool checks_F = declares_F_sparsity<Process>;
  static constexpr bool checks_Q = declares_Q_sparsity<Process>;  ///< as checks_F, for Q
};

/// The extended Kalman filter over a process model (see docs/writing-a-model.md).
///
/// predict: x⁻ = f(x, u, dt), P⁻ = F P Fᵀ + Q with F = ∂f/∂x at x (from F's nonzeros alone when
///          the model declares them: a `static constexpr kf::sparsity<N, N> F_sparsity`).
/// update:  y = z ⊖ h(x⁻), S = H P⁻ Hᵀ + R, K = P⁻ Hᵀ S⁻¹, x = x⁻ ⊞ K y,
///          P = (I − K H) P⁻ (I − K H)ᵀ + K R Kᵀ (Joseph form: symmetric and positive
///          semi-definite for any K, which the short form P = (I − K H) P⁻ is not), evaluated
///          as P⁻ − K H P⁻ − (K H P⁻)ᵀ + K S Kᵀ, the same matrix for any K, in O(N²M) instead
///          of O(N³), unless that would round a much reduced variance (keeps_resolution).
///
/// predict, update, x(), P(), reset and the other members every filter shares are its base's,
/// kf::detail::filter_shell (not in this reference): the main page lists them.
template <class Process>
class ekf : public detail::filter_shell<ekf<Process>> {
  using shell = detail::filter_shell<ekf<Process>>;

 public:
  using shell::N;
  using typename shell::state, typename shell::tangent, typename shell::covariance,
      typename shell::scalar;
  /// \cond
  friend shell;  // it calls the mathematics below
  /// \endcond

  /// Starts from x0 and P0. Throws std::invalid_argument if x0 is not finite, P0 is not
  /// symmetric positive definite, or an option is out of range.
  ekf(Process model, const state& x0, const covariance& P0, filter_options options = {})
      : shell(std::move(model), x0, P0, options) {}

 private:
  status time_update(const typename shell::linearized_step& step, state& x, covariance& P) const {
    if constexpr (declares_F_sparsity<Process>) {
      // F finite and zero outside its declared nonzeros, one pass (the shell has checked f(x));
      // an F that breaks the declaration is refused, not multiplied without its extra entries.
      // Then F P Fᵀ + Q from the declared nonzeros alone, exactly symmetric.
      if (const status s = detail::pattern_status<Process::F_sparsity>(step.F);
          s != status::accepted)
        return s;
      if (const status s = this->process_noise_status(step.Q); s != status::accepted) return s;
      P = detail::sparse_sandwich_plus<Process::F_sparsity>(step.F, this->P(), step.Q);
    } else {
      if (const status s = this->process_noise_status(step.Q); s != status::accepted) return s;
      P = detail::sandwich(step.F, this->P());
      detail::add_symmetrized(P, step.Q);
    }
    x = step.x;
    // F P Fᵀ + Q is positive semi-definite in exact arithmetic, but a singular F with Q = 0 leaves
    // a zero variance and a nearly singular P can round to a negative one: the shell's commit
    // refuses either, as no update may start from it.
    return status::accepted;
  }

  /// The multiplied-out Joseph form P − K H P − (K H P)ᵀ + K S Kᵀ (detail/products.hpp) rounds
  /// each entry to about ε √(Pᵢᵢ Pⱼⱼ) of the prior, the printed (I − K H) P (I − K H)ᵀ + K R Kᵀ to
  /// about ε √(P⁺ᵢᵢ P⁺ⱼⱼ) of the posterior: the same while the update shrinks no variance by
  /// much, and far apart when a precise measurement meets a wide prior (a first fix, a diffuse
  /// start: a 1e10 prior and a 1e-4 fix would keep two digits of P⁺ in double, none in float).
  /// The fast form is kept when every variance keeps at least min_variance_ratio of its prior,
  /// which bounds its extra rounding to ε/min_variance_ratio of the posterior σᵢσⱼ (1e-14 in
  /// double); otherwise the printed form is evaluated instead. A zero prior variance has a zero
  /// row and column in both forms.
  static constexpr scalar min_variance_ratio = scalar(1e-2);
  static bool keeps_resolution(const covariance& prior, const covariance& posterior) {
    for (int i = 0; i < N; ++i)
      if (!(posterior(i, i) >= min_variance_ratio * prior(i, i))) return false;
    return true;
  }

  template <class Measurement, class Observed, int M>
  status correct(const Measurement&, const Observed& observed, const vector<M, scalar>&,
                 const matrix<M, M, scalar>& R, const matrix<M, M, scalar>&,
                 update_result<M, scalar>& result, tangent& dx, covariance& P) const {
    // H P⁻ Hᵀ and P⁻ Hᵀ: products, or gathers of P⁻'s rows and columns when the model's H is a
    // kf::selection (the same numbers: the other terms of the products are exact zeros).
    const covariance& P_prior = this->P();
    const matrix<N, M, scalar> PHt = detail::times_transpose<M>(P_prior, observed.H);
    result.innovation_covariance = detail::left_multiply<M>(observed.H, PHt) + R;
    const detail::factored_innovation<M, scalar> S(
        result.innovation_covariance, detail::min_innovation_rcond<scalar>(this->options_));
    if (S.status() != status::accepted) return S.status();
    result.nis = S.nis(result.innovation);
    if (!this->passes_gate(result)) return result.status;

    if (this->options_.sequential_updates && R.isDiagonal(scalar(0))) {
      // One scalar update per component, all linearised at the prior: the i-th innovation is
      // y_i − H_i dx, where dx is the correction accumulated so far (equal to the vector update).
      const auto& H = detail::dense_jacobian<N, scalar>(observed.H);
      dx.setZero();
      P = P_prior;
      for (int i = 0; i < M; ++i) {
        const auto Hi = H.row(i);
        const vector<N, scalar> PHi = P * Hi.transpose();
        const scalar s = Hi.dot(PHi) + R(i, i);
        if (!(s > scalar(0))) return status::not_positive_definite;
        const vector<N, scalar> k = PHi / s;
        dx += k * (result.innovation[i] - Hi.dot(dx));
        // The Joseph form multiplied out, of rank one (M = 1, L = √s).
        const covariance posterior =
            detail::joseph_posterior(P, matrix<N, 1, scalar>(k), matrix<N, 1, scalar>(PHi),
                                     matrix<1, 1, scalar>(std::sqrt(s)));
        if (keeps_resolution(P, posterior)) {
          P = posterior;
        } else {
          const covariance IKH = covariance::Identity() - k * Hi;
          P = detail::sandwich(IKH, P);
          P.noalias() += (R(i, i) * k) * k.transpose();
          detail::symmetrize(P);
        }
      }
    } else {
      // K = P Hᵀ S⁻¹ and the posterior over rows padded to the SIMD width (detail/products.hpp).
      const auto PHt_padded = detail::padded_rows(PHt);
      auto K_padded = PHt_padded;
      S.right_solve_in_place(K_padded);
      const auto K = K_padded.template topRows<N>();
      dx.noalias() = K * result.innovation;
      detail::joseph_posterior_padded(P_prior, K_padded, PHt_padded, S.factor(), P);  // P ≠ P⁻
      if (!keeps_resolution(P_prior, P)) {
        const matrix<N, M, scalar> K_rows = K;
        const covariance IKH =
            covariance::Identity() -
            detail::product(K_rows, detail::dense_jacobian<N, scalar>(observed.H));
        P = detail::sandwich(IKH, P_prior) + detail::sandwich(K_rows, R);
        detail::symmetrize(P);
      }
    }
    // P is symmetric: the multiplied-out form by construction, the printed one symmetrised.
    return status::accepted;
  }
};

///@{

/// Deduces the process model's type: `kf::ekf filter{model, x0, P0};`.
template <class Process, class State, class Covariance>
ekf(Process, State, Covariance) -> ekf<Process>;
template <class Process, class State, class Covariance>
ekf(Process, State, Covariance, filter_options) -> ekf<Process>;
///@}

}  // namespace kf
