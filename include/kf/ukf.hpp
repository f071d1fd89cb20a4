// SPDX-License-Identifier: MIT
// kf::ukf, the unscented Kalman filter with additive noise: it propagates sigma points through f
// and h instead of linearising, so it needs no Jacobians at all. The sigma-point scheme is a
// policy (kf::merwe_scaled by default). Every update draws fresh sigma points from the current x
// and P, so several updates in a row are exact on a linear model.
#pragma once

#include <stdexcept>
#include <utility>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/innovation.hpp"
#include "kf/detail/model_access.hpp"
#include "kf/detail/products.hpp"
#include "kf/detail/requirements.hpp"
#include "kf/detail/square_root.hpp"
#include "kf/options.hpp"
#include "kf/result.hpp"
#include "kf/sigma_points.hpp"

namespace kf {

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
/// formed, and kept with it: the factorisation is then also the definitive positive-definiteness
/// check of every new P, at no extra cost, and a step whose P is not SPD is rejected whole.
// Scheme is constrained on the class itself (not only by the static_assert below) so that the
// deduction guide implied by the (model, x0, P0, scheme) constructor is discarded, without
// instantiating the class, when the fourth argument is a kf::filter_options.
template <class Process, sigma_point_scheme Scheme = merwe_scaled>
class ukf {
  static_assert(detail::check_process_model<Process>());
  static_assert(sigma_point_scheme_for<Scheme, dim<detail::safe_state<Process>>>,
                "kf::ukf: the second template argument must be a sigma-point scheme "
                "(kf::merwe_scaled, kf::julier or kf::spherical_cubature, or a struct with "
                "`template <int N> static constexpr int count`, `void validate(int) const` and "
                "`template <int N, class Scalar> kf::sigma_weights<N, count<N>, Scalar> weights() "
                "const`)");

 public:
  using process_type = Process;
  using scheme_type = Scheme;
  using state = detail::safe_state<Process>;
  using scalar = scalar_of<state>;
  using input = input_of<Process>;
  static constexpr int N = dim<state>;
  static constexpr int points = Scheme::template count<N>;
  using covariance = matrix<N, N, scalar>;
  using weights_type = sigma_weights<N, points, scalar>;

  /// Starts from x0 and P0 with the default scheme. Throws std::invalid_argument if x0 is not
  /// finite, P0 is not symmetric positive definite, or an option is out of range.
  ukf(Process model, const state& x0, const covariance& P0, filter_options options = {})
      : ukf(std::move(model), x0, P0, Scheme{}, options) {}

  /// Starts from x0 and P0 with the given scheme (its parameters are validated here too).
  ukf(Process model, const state& x0, const covariance& P0, Scheme scheme,
      filter_options options = {})
      : model_(std::move(model)),
        scheme_(scheme),
        options_(validated(options)),
        gate_(options_.gate_probability),
        w_(scheme_.template weights<N, scalar>()),
        x_(x0),
        P_(P0) {
    if (!detail::finite(x0)) throw std::invalid_argument("kf::ukf: x0 is not finite");
    const auto L = detail::cholesky_factor(P0);
    if (!L) throw std::invalid_argument("kf::ukf: P0 is not symmetric positive definite");
    L_ = *L;
  }

  /// Propagates over dt for a model without input.
  predict_result predict(scalar dt) requires(!declares_input<Process>) {
    return propagate(no_input{}, dt);
  }

  /// Propagates over dt with input u, for a model that declares `using input = ...`.
  predict_result predict(const input& u, scalar dt) requires declares_input<Process> {
    return propagate(u, dt);
  }

  /// Fuses measurement z of the measurement model, from sigma points drawn afresh from the
  /// current x and P. On any status but `accepted`, x() and P() are bitwise unchanged.
  template <class Measurement>
  update_result<dim<detail::safe_measurement<Measurement>>, scalar> update(
      const Measurement& model, const detail::safe_measurement<Measurement>& z) {
    static_assert(detail::check_measurement_model<Measurement, state>());
    constexpr int M = dim<detail::safe_measurement<Measurement>>;
    using meas = vector<M, scalar>;
    update_result<M, scalar> result;
    if (!detail::finite(z)) {
      result.status = status::non_finite_input;
      return result;
    }
    const matrix<N, points, scalar> chi = sigma_points(w_, x_, L_, state_plus());
    matrix<M, points, scalar> Z;
    for (int i = 0; i < points; ++i) Z.col(i) = model.h(state(chi.col(i)));
    const matrix<M, M, scalar> R = model.R(x_);
    if (!detail::finite(Z) || !detail::finite(R)) {
      result.status = status::non_finite_model;
      return result;
    }
    if (!detail::is_spd(R)) {
      result.status = status::not_positive_definite;
      return result;
    }
    const auto minus_z = [&](const meas& a, const meas& b) {
      return meas(detail::residual(model, a, b));
    };
    const meas zhat = detail::weighted_mean(
        w_.Wm, Z, [](const meas& a, const meas& d) { return meas(a + d); }, minus_z);
    const matrix<M, points, scalar> dZ = detail::deviations(Z, zhat, minus_z);
    const matrix<N, points, scalar> dX = detail::deviations(chi, x_, state_minus());

    result.innovation = minus_z(z, zhat);
    if (!detail::finite(result.innovation)) {  // z ⊖ ẑ overflowed
      result.status = status::non_finite_input;
      return result;
    }
    result.innovation_covariance = dZ * w_.Wc.asDiagonal() * dZ.transpose() + R;
    detail::symmetrize(result.innovation_covariance);
    const detail::factored_innovation<M, scalar> S(result.innovation_covariance,
                                                   options_.min_innovation_rcond);
    if (S.status() != status::accepted) {
      result.status = S.status();
      return result;
    }
    result.nis = S.nis(result.innovation);
    if (!gate_.passes(static_cast<double>(result.nis), M)) {
      result.status = status::gated;
      return result;
    }

    const matrix<N, M, scalar> Pxz = detail::weighted_cross(dX, w_.Wc, dZ);
    const matrix<N, M, scalar> K = S.solve(Pxz.transpose()).transpose();
    covariance P = P_ - K * result.innovation_covariance * K.transpose();
    detail::symmetrize(P);
    const state x = detail::boxplus(model_, x_, state(K * result.innovation));
    if (!detail::finite(x) || !detail::finite(P)) {
      result.status = status::non_finite_model;
      return result;
    }
    const auto L = detail::cholesky_factor(P);
    if (!L) {
      result.status = status::not_positive_definite;
      return result;
    }
    x_ = x;
    P_ = P;
    L_ = *L;
    return result;
  }

  /// Replaces x and P: a re-initialisation, or a covariance policy's correction
  /// (kf::guarded_filter). Returns non_finite_input if x is not finite and not_positive_definite
  /// if P is not symmetric positive definite; the filter is then unchanged.
  status reset(const state& x, const covariance& P) {
    if (!detail::finite(x)) return status::non_finite_input;
    const auto L = detail::cholesky_factor(P);
    if (!L) return status::not_positive_definite;
    x_ = x;
    P_ = P;
    L_ = *L;
    return status::accepted;
  }

  const state& x() const { return x_; }
  const covariance& P() const { return P_; }
  const Process& model() const { return model_; }
  Process& model() { return model_; }
  const filter_options& options() const { return options_; }
  const Scheme& scheme() const { return scheme_; }
  /// The scheme's weights for this N (computed once, at construction).
  const weights_type& weights() const { return w_; }

 private:
  static filter_options validated(const filter_options& options) {
    detail::validate(options, "kf::ukf");
    return options;
  }

  auto state_plus() const {
    return [this](const state& x, const state& dx) { return detail::boxplus(model_, x, dx); };
  }
  auto state_minus() const {
    return [this](const state& a, const state& b) { return detail::boxminus(model_, a, b); };
  }

  predict_result propagate(const input& u, scalar dt) {
    if (!detail::valid_dt(dt) || !detail::all_finite(u)) return {status::non_finite_input};
    const matrix<N, points, scalar> chi = sigma_points(w_, x_, L_, state_plus());
    matrix<N, points, scalar> X;
    for (int i = 0; i < points; ++i) X.col(i) = detail::call_f(model_, state(chi.col(i)), u, dt);
    const covariance Q = detail::call_Q(model_, x_, u, dt);
    if (!detail::finite(X) || !detail::finite(Q)) return {status::non_finite_model};
    if (!detail::is_psd(Q)) return {status::not_positive_definite};
    const state x = detail::weighted_mean(w_.Wm, X, state_plus(), state_minus());
    const matrix<N, points, scalar> dX = detail::deviations(X, x, state_minus());
    covariance P = detail::weighted_outer(dX, w_.Wc) + Q;
    detail::symmetrize(P);
    if (!detail::finite(x) || !detail::finite(P)) return {status::non_finite_model};
    const auto L = detail::cholesky_factor(P);
    if (!L) return {status::factorization_failed};
    x_ = x;
    P_ = P;
    L_ = *L;
    return {};
  }

  Process model_;
  Scheme scheme_;
  filter_options options_;
  detail::nis_gate gate_;
  weights_type w_;
  state x_;
  covariance P_;
  covariance L_;  ///< lower Cholesky factor of P_, kept in step with it
};

template <class Process, class State, class Covariance>
ukf(Process, State, Covariance) -> ukf<Process>;
template <class Process, class State, class Covariance>
ukf(Process, State, Covariance, filter_options) -> ukf<Process>;
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
ukf(Process, State, Covariance, Scheme) -> ukf<Process, Scheme>;
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
ukf(Process, State, Covariance, Scheme, filter_options) -> ukf<Process, Scheme>;

}  // namespace kf
