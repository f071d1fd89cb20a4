// SPDX-License-Identifier: MIT
// kf::ukf, the unscented Kalman filter with additive noise: it propagates sigma points through f
// and h instead of linearising, so it needs no Jacobians at all. The sigma-point scheme is a
// policy (kf::merwe_scaled by default). Every update draws fresh sigma points from the current x
// and P, so several updates in a row are exact on a linear model. The shell it shares with the
// other filters is detail/filter_shell.hpp; this file is its algebra.
#pragma once

#include <utility>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/filter_shell.hpp"
#include "kf/detail/innovation.hpp"
#include "kf/detail/products.hpp"
#include "kf/sigma_points.hpp"

namespace kf {

template <class Process, sigma_point_scheme Scheme>
class ukf;

/// kf::ukf's traits: its process model, its sigma-point scheme, P stored with its factor L.
template <class Process, class Scheme>
struct filter_traits<ukf<Process, Scheme>>
    : detail::traits_of<Process, Scheme, covariance_storage::covariance_and_factor> {
  static constexpr const char* name = "kf::ukf";  ///< the filter's name in messages
  /// With a declared Q_sparsity the time update checks Q itself, its finiteness and its zeros
  /// together (the shell checks the propagated points).
  static constexpr bool checks_Q = declares_Q_sparsity<Process>;
};

/// The unscented Kalman filter over a process model (Julier & Uhlmann 1997; Wan & van der Merwe
/// 2000), additive-noise form.
///
/// predict: χ = sigma points of (x, P), Xᵢ = f(χᵢ, u, dt), x⁻ = X₀ ⊞ Σ Wmᵢ (Xᵢ ⊟ X₀),
///          P⁻ = Σ Wcᵢ (Xᵢ ⊟ x⁻)(Xᵢ ⊟ x⁻)ᵀ + Q.
/// update:  χ = fresh sigma points of (x⁻, P⁻), Zᵢ = h(χᵢ), ẑ = Z₀ + Σ Wmᵢ (Zᵢ ⊖ Z₀),
///          S = Σ Wcᵢ (Zᵢ ⊖ ẑ)(Zᵢ ⊖ ẑ)ᵀ + R, Pxz = Σ Wcᵢ (χᵢ ⊟ x⁻)(Zᵢ ⊖ ẑ)ᵀ, K = Pxz S⁻¹,
///          x = x⁻ ⊞ K (z ⊖ ẑ), P = P⁻ − K S Kᵀ.
///
/// The Cholesky factor L of P (the sigma points' square root) is computed once, when P is
/// formed, and kept with it (covariance_storage::covariance_and_factor): the factorisation is
/// then also the definitive positive-definiteness check of every new P, at no extra cost.
///
/// predict, update, x(), P(), scheme(), reset and the other members every filter shares are its
/// base's, kf::detail::filter_shell (not in this reference): the main page lists them.
// Scheme is constrained on the class itself (not only by the static_assert below) so that the
// deduction guide implied by the (model, x0, P0, scheme) constructor is discarded, without
// instantiating the class, when the fourth argument is a kf::filter_options.
template <class Process, sigma_point_scheme Scheme = merwe_scaled>
class ukf : public detail::filter_shell<ukf<Process, Scheme>> {
  using shell = detail::filter_shell<ukf<Process, Scheme>>;

 public:
  using shell::N;
  using typename shell::state, typename shell::tangent, typename shell::covariance,
      typename shell::scalar;
  /// \cond
  friend shell;  // it calls the mathematics below
  /// \endcond
  using scheme_type = Scheme;                               ///< the sigma-point scheme
  static constexpr int points = Scheme::template count<N>;  ///< the number of sigma points

  /// Starts from x0 and P0 with the default scheme. Throws std::invalid_argument if x0 is not
  /// finite, P0 is not symmetric positive definite, or an option is out of range.
  ukf(Process model, const state& x0, const covariance& P0, filter_options options = {})
      : ukf(std::move(model), x0, P0, Scheme{}, options) {}

  /// Starts from x0 and P0 with the given scheme (its parameters are validated here too).
  ukf(Process model, const state& x0, const covariance& P0, Scheme scheme,
      filter_options options = {})
      : shell(std::move(model), x0, P0, options, scheme) {}

 private:
  template <class Propagated>
  status time_update(const Propagated& propagated, state& x, covariance& P) const {
    const auto& X = propagated.X;
    const auto& Q = propagated.Q;
    if (const status s = this->process_noise_status(Q); s != status::accepted) return s;
    matrix<N, points, scalar> dX;
    this->ut_.mean_and_deviations(this->model_, X, x, dX);
    P = detail::weighted_outer(dX, this->weights().Wc);
    detail::add_symmetrized(P, Q);
    return status::accepted;
  }

  template <class Measurement, class Observed, int M>
  status correct(const Measurement& model, const Observed& observed, const vector<M, scalar>& zhat,
                 const matrix<M, M, scalar>& R, const matrix<M, M, scalar>&,
                 update_result<M, scalar>& result, tangent& dx, covariance& P) const {
    const auto& Wc = this->weights().Wc;
    matrix<M, points, scalar> dZ;
    matrix<N, points, scalar> dX;
    this->ut_.update_deviations(this->model_, model, observed, this->x_, zhat, dZ, dX);
    result.innovation_covariance = dZ * Wc.asDiagonal() * dZ.transpose() + R;
    detail::symmetrize(result.innovation_covariance);
    const detail::factored_innovation<M, scalar> S(
        result.innovation_covariance, detail::min_innovation_rcond<scalar>(this->options_));
    if (S.status() != status::accepted) return S.status();
    result.nis = S.nis(result.innovation);
    if (!this->passes_gate(result)) return result.status;

    const matrix<N, M, scalar> Pxz = detail::weighted_cross(dX, Wc, dZ);
    const matrix<N, M, scalar> K = S.right_solve(Pxz);
    P = this->P() - K * result.innovation_covariance * K.transpose();
    detail::symmetrize(P);
    // P⁺ = P⁻ − K S Kᵀ is a difference resolved to about ε P⁻ᵢᵢ: a variance it takes below
    // min_innovation_rcond of its prior is rounding (ε/ratio of it is error), and is refused as
    // ill_conditioned. In float, P0 = diag(1e30, 1) and a fix of R₀₀ = 0.25 gave P⁺₀₀ = 8e22.
    // A variance the difference took to zero or below is left to the commit, which refuses it
    // as not_positive_definite.
    if (const double min_ratio = detail::min_innovation_rcond<scalar>(this->options_);
        min_ratio > 0) {
      for (int i = 0; i < N; ++i)
        if (P(i, i) > scalar(0) &&
            !(static_cast<double>(P(i, i)) >= min_ratio * static_cast<double>(this->P()(i, i))))
          return status::ill_conditioned;
    }
    dx = K * result.innovation;
    return status::accepted;
  }
};

///@{

/// Deduces the process model's type, and the scheme's when one is given:
/// `kf::ukf filter{model, x0, P0, kf::julier{}};`.
template <class Process, class State, class Covariance>
ukf(Process, State, Covariance) -> ukf<Process>;
template <class Process, class State, class Covariance>
ukf(Process, State, Covariance, filter_options) -> ukf<Process>;
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
ukf(Process, State, Covariance, Scheme) -> ukf<Process, Scheme>;
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
ukf(Process, State, Covariance, Scheme, filter_options) -> ukf<Process, Scheme>;
///@}

}  // namespace kf
