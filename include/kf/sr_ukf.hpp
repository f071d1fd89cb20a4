// SPDX-License-Identifier: MIT
// kf::sr_ukf, the square-root unscented Kalman filter (van der Merwe & Wan 2001): it keeps the
// lower-triangular factor S with P = S Sᵀ and forms every new factor by Householder QR of a
// compound matrix plus rank-one Cholesky updates, never by refactoring P. The same models and
// schemes as kf::ukf; P stays positive semi-definite by construction.
#pragma once

#include <cmath>
#include <stdexcept>
#include <utility>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky_update.hpp"
#include "kf/detail/innovation.hpp"
#include "kf/detail/model_access.hpp"
#include "kf/detail/products.hpp"
#include "kf/detail/requirements.hpp"
#include "kf/detail/square_root.hpp"
#include "kf/options.hpp"
#include "kf/result.hpp"
#include "kf/sigma_points.hpp"

namespace kf {

/// How kf::sr_ukf forms the posterior factor S⁺ with S⁺ S⁺ᵀ = P − K Syy Syyᵀ Kᵀ.
enum class sr_update_form {
  /// S⁺ from the QR of [√Wcᵢ (χᵢ ⊟ x − K (Zᵢ ⊖ ẑ)), K √R]ᵀ (the Joseph form as an array): the
  /// posterior is a sum of squares, so it needs no downdate by K Syy and stays accurate when the
  /// update removes nearly all of P in some direction (the default: on Dyer–McReynolds it keeps
  /// P to 5·10⁻⁸ at δ = 10⁻⁹, where the downdate form fails from δ ≈ 10⁻⁸–10⁻⁹ on).
  joseph,
  /// S⁺ = cholupdate(S, K Syy, −1), one rank-one downdate per measurement component
  /// (van der Merwe & Wan 2001, the measurement update of the SR-UKF). Cheaper for M ≪ N, but a
  /// downdate takes the difference of nearly equal squares and fails (status::downdate_failed)
  /// when the posterior variance in some direction falls below ~ε of the prior's.
  downdate,
};

/// The square-root unscented Kalman filter, additive-noise form.
///
/// predict: χ = sigma points of (x, S), Xᵢ = f(χᵢ, u, dt), x⁻ = X₀ ⊞ Σ Wmᵢ (Xᵢ ⊟ X₀),
///          S⁻ = qr([√Wcᵢ (Xᵢ ⊟ x⁻) for the non-centre points, √Q]ᵀ)ᵀ, then
///          S⁻ = cholupdate(S⁻, X₀ ⊟ x⁻, Wc₀) (a downdate when Wc₀ < 0).
/// update:  χ = fresh sigma points of (x⁻, S⁻), Zᵢ = h(χᵢ), ẑ = Z₀ + Σ Wmᵢ (Zᵢ ⊖ Z₀),
///          Syy = qr([√Wcᵢ (Zᵢ ⊖ ẑ), √R]ᵀ)ᵀ updated by Z₀ ⊖ ẑ with Wc₀,
///          Pxz = Σ Wcᵢ (χᵢ ⊟ x⁻)(Zᵢ ⊖ ẑ)ᵀ, K = (Pxz / Syyᵀ) / Syy, x = x⁻ ⊞ K (z ⊖ ẑ),
///          S⁺ by the chosen sr_update_form.
// Scheme is constrained on the class itself (not only by the static_assert below) so that the
// deduction guide implied by the (model, x0, P0, scheme) constructor is discarded, without
// instantiating the class, when the fourth argument is a kf::filter_options.
template <class Process, sigma_point_scheme Scheme = merwe_scaled>
class sr_ukf {
  static_assert(detail::check_process_model<Process>());
  static_assert(sigma_point_scheme_for<Scheme, dim<detail::safe_state<Process>>>,
                "kf::sr_ukf: the second template argument must be a sigma-point scheme "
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

  /// Starts from x0 and P0 (factored here, once) with the default scheme. Throws
  /// std::invalid_argument if x0 is not finite, P0 is not symmetric positive definite, or an
  /// option is out of range.
  sr_ukf(Process model, const state& x0, const covariance& P0, filter_options options = {},
         sr_update_form form = sr_update_form::joseph)
      : sr_ukf(std::move(model), x0, P0, Scheme{}, options, form) {}

  /// Starts from x0 and P0 with the given scheme (its parameters are validated here too).
  sr_ukf(Process model, const state& x0, const covariance& P0, Scheme scheme,
         filter_options options = {}, sr_update_form form = sr_update_form::joseph)
      : model_(std::move(model)),
        scheme_(scheme),
        options_(validated(options)),
        form_(form),
        gate_(options_.gate_probability),
        w_(scheme_.template weights<N, scalar>()),
        x_(x0) {
    if (!(form == sr_update_form::joseph || form == sr_update_form::downdate))
      throw std::invalid_argument("kf::sr_ukf: form is not a kf::sr_update_form");
    for (int i = offset; i < points; ++i) {
      if (!(w_.Wc[i] >= scalar(0)))
        throw std::invalid_argument(
            "kf::sr_ukf: the scheme's covariance weights Wc must be non-negative except at the "
            "centre point (their square roots enter the QR)");
      sqrt_Wc_[i] = std::sqrt(w_.Wc[i]);
    }
    if (!detail::finite(x0)) throw std::invalid_argument("kf::sr_ukf: x0 is not finite");
    const auto S0 = detail::cholesky_factor(P0);
    if (!S0) throw std::invalid_argument("kf::sr_ukf: P0 is not symmetric positive definite");
    S_ = *S0;
  }

  /// Propagates over dt for a model without input.
  predict_result predict(scalar dt) requires(!declares_input<Process>) {
    return propagate(no_input{}, dt);
  }

  /// Propagates over dt with input u, for a model that declares `using input = ...`.
  predict_result predict(const input& u, scalar dt) requires declares_input<Process> {
    return propagate(u, dt);
  }

  /// Fuses measurement z, from sigma points drawn afresh from the current x and S. On any status
  /// but `accepted`, x() and sqrt_P() are bitwise unchanged.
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
    const matrix<N, points, scalar> chi = sigma_points(w_, x_, S_, state_plus());
    matrix<M, points, scalar> Z;
    for (int i = 0; i < points; ++i) Z.col(i) = model.h(state(chi.col(i)));
    const matrix<M, M, scalar> R = model.R(x_);
    if (!detail::finite(Z) || !detail::finite(R)) {
      result.status = status::non_finite_model;
      return result;
    }
    const auto sqrt_R = detail::cholesky_factor(R);
    if (!sqrt_R) {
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

    matrix<M, M, scalar> Syy = triangularize(dZ, *sqrt_R);
    if (!detail::finite(Syy)) {  // out before the centre term, which would only fail on it
      result.status = status::non_finite_model;
      return result;
    }
    result.status = center_update(Syy, meas(dZ.col(0)), status::not_positive_definite);
    if (result.status != status::accepted) return result;
    result.innovation_covariance = Syy * Syy.transpose();
    if (!detail::finite(Syy) || !detail::finite(result.innovation_covariance)) {
      result.status = status::non_finite_model;
      return result;
    }
    if (!(Syy.diagonal().array() > scalar(0)).all()) {
      result.status = status::not_positive_definite;
      return result;
    }
    // The information guard of a derivative-free square-root update. The Zᵢ carry a rounding
    // error of about ε max|Zᵢ| from evaluating h, and the update resolves the innovation down to
    // the smallest pivot of Syy, so min pivot / max|Zᵢ| plays the part of a reciprocal condition
    // number: the update's information is known to about ε over it. On Dyer–McReynolds it is
    // ≈ δ/2: δ = 10⁻⁹ passes the default 10⁻¹⁰, δ = 10⁻¹⁰ does not, and unguarded δ = 10⁻¹¹
    // leaves P with a relative error of 3·10⁻⁶. The factor is held to min_innovation_rcond
    // directly, where the conventional forms hold S (the factor's square) to it.
    if (options_.min_innovation_rcond > 0) {
      const scalar z_scale = Z.cwiseAbs().maxCoeff();
      if (!(static_cast<double>(Syy.diagonal().minCoeff()) >=
            options_.min_innovation_rcond * static_cast<double>(z_scale))) {
        result.status = status::ill_conditioned;
        return result;
      }
    }
    const auto Syy_lower = Syy.template triangularView<Eigen::Lower>();
    const meas w = Syy_lower.solve(result.innovation);
    result.nis = detail::whitened_nis(w);
    if (!gate_.passes(static_cast<double>(result.nis), M)) {
      result.status = status::gated;
      return result;
    }

    // K = Pxz Syy⁻ᵀ Syy⁻¹ by two triangular solves; U = K Syy = Pxz Syy⁻ᵀ is the first of them,
    // and K y = U (Syy⁻¹ y), so neither the downdate form nor the state correction needs K.
    const matrix<N, M, scalar> Pxz = detail::weighted_cross(dX, w_.Wc, dZ);
    const matrix<M, N, scalar> Ut = Syy_lower.solve(Pxz.transpose());
    const state dx =
        detail::whitened_correction(matrix<N, M, scalar>(Ut.transpose()), result.innovation,
                                    [&](const meas& v) { return meas(Syy_lower.solve(v)); });

    covariance S;
    if (form_ == sr_update_form::downdate) {
      S = S_;
      for (int j = 0; j < M; ++j)
        if (!detail::cholesky_update(S, state(Ut.row(j).transpose()), scalar(-1))) {
          result.status = status::downdate_failed;
          return result;
        }
    } else {
      const matrix<N, M, scalar> K =
          Syy.transpose().template triangularView<Eigen::Upper>().solve(Ut).transpose();
      const matrix<N, points, scalar> E = dX - K * dZ;
      S = triangularize(E, matrix<N, M, scalar>(K * *sqrt_R));
      result.status = center_update(S, state(E.col(0)), status::not_positive_definite);
      if (result.status != status::accepted) return result;
    }
    const state x = detail::boxplus(model_, x_, dx);
    if (!detail::finite(x)) {
      result.status = status::non_finite_model;
      return result;
    }
    result.status = detail::factor_status(S, status::not_positive_definite);
    if (result.status != status::accepted) return result;
    x_ = x;
    S_ = S;
    return result;
  }

  /// Replaces x and P (factored here): a re-initialisation. Returns non_finite_input if x is not
  /// finite and not_positive_definite if P is not symmetric positive definite; the filter is then
  /// unchanged.
  status reset(const state& x, const covariance& P) {
    if (!detail::finite(x)) return status::non_finite_input;
    const auto S = detail::cholesky_factor(P);
    if (!S) return status::not_positive_definite;
    x_ = x;
    S_ = *S;
    return status::accepted;
  }

  /// Replaces x and the factor S (P = S Sᵀ), as a covariance policy does (kf::guarded_filter):
  /// S must be lower-triangular with a positive diagonal and S Sᵀ representable. Returns
  /// non_finite_input, non_finite_model or not_positive_definite otherwise, and the filter is
  /// then unchanged.
  status reset_sqrt(const state& x, const covariance& S) {
    if (!detail::finite(x)) return status::non_finite_input;
    if (!S.isLowerTriangular(scalar(0))) return status::not_positive_definite;
    if (const status s = detail::factor_status(S, status::not_positive_definite);
        s != status::accepted)
      return s;
    x_ = x;
    S_ = S;
    return status::accepted;
  }

  const state& x() const { return x_; }
  /// P = S Sᵀ, formed on request: the filter works on S only, so keeping a copy of P in step
  /// would cost an N³ product per step that nobody may read.
  covariance P() const { return S_ * S_.transpose(); }
  /// The lower-triangular factor S with P = S Sᵀ and a positive diagonal.
  const covariance& sqrt_P() const { return S_; }
  const Process& model() const { return model_; }
  Process& model() { return model_; }
  const filter_options& options() const { return options_; }
  const Scheme& scheme() const { return scheme_; }
  sr_update_form update_form() const { return form_; }
  /// The scheme's weights for this N (computed once, at construction).
  const weights_type& weights() const { return w_; }

 private:
  static constexpr int offset = weights_type::has_center ? 1 : 0;

  static filter_options validated(const filter_options& options) {
    detail::validate(options, "kf::sr_ukf");
    return options;
  }

  auto state_plus() const {
    return [this](const state& x, const state& dx) { return detail::boxplus(model_, x, dx); };
  }
  auto state_minus() const {
    return [this](const state& a, const state& b) { return detail::boxminus(model_, a, b); };
  }

  /// The lower factor T with T Tᵀ = Σ_{non-centre i} Wcᵢ Dᵢ Dᵢᵀ + B Bᵀ: the QR of the compound
  /// matrix [√Wcᵢ Dᵢ, B]ᵀ, whose rows are the non-centre columns scaled by √Wcᵢ, then Bᵀ.
  template <int R, int Extra>
  matrix<R, R, scalar> triangularize(const matrix<R, points, scalar>& D,
                                     const matrix<R, Extra, scalar>& B) const {
    matrix<points - offset + Extra, R, scalar> pre;
    for (int i = offset; i < points; ++i) pre.row(i - offset) = sqrt_Wc_[i] * D.col(i).transpose();
    pre.template bottomRows<Extra>() = B.transpose();
    return detail::lower_triangularize(pre);
  }

  /// T ← cholupdate(T, d₀, Wc₀): the centre point's term, an update or (Wc₀ < 0) a downdate.
  /// On failure T is unchanged and the status says why: a downdate can remove more than T holds
  /// (downdate_failed); an update cannot, so it failed on a zero pivot of T, a factor that the
  /// sigma points could not span (`singular`).
  template <int R>
  status center_update(matrix<R, R, scalar>& T, const vector<R, scalar>& d0,
                       status singular) const {
    if constexpr (weights_type::has_center) {
      if (detail::cholesky_update(T, d0, w_.Wc[0])) return status::accepted;
      return w_.Wc[0] < scalar(0) ? status::downdate_failed : singular;
    } else {
      (void)T;
      (void)d0;
      (void)singular;
      return status::accepted;
    }
  }

  predict_result propagate(const input& u, scalar dt) {
    if (!detail::valid_dt(dt) || !detail::all_finite(u)) return {status::non_finite_input};
    const matrix<N, points, scalar> chi = sigma_points(w_, x_, S_, state_plus());
    matrix<N, points, scalar> X;
    for (int i = 0; i < points; ++i) X.col(i) = detail::call_f(model_, state(chi.col(i)), u, dt);
    const covariance Q = detail::call_Q(model_, x_, u, dt);
    if (!detail::finite(X) || !detail::finite(Q)) return {status::non_finite_model};
    const auto sqrt_Q = detail::psd_square_root(Q);
    if (!sqrt_Q) return {status::not_positive_definite};
    const state x = detail::weighted_mean(w_.Wm, X, state_plus(), state_minus());
    const matrix<N, points, scalar> dX = detail::deviations(X, x, state_minus());
    covariance S = triangularize(dX, *sqrt_Q);
    // A factor whose S Sᵀ overflows is out before the centre term, which would only fail on it.
    if (!detail::finite(S) || !detail::finite(S.rowwise().squaredNorm()))
      return {status::non_finite_model};
    if (const status s = center_update(S, state(dX.col(0)), status::factorization_failed);
        s != status::accepted)
      return {s};
    if (!detail::finite(x)) return {status::non_finite_model};
    if (const status s = detail::factor_status(S, status::factorization_failed);
        s != status::accepted)
      return {s};
    x_ = x;
    S_ = S;
    return {};
  }

  Process model_;
  Scheme scheme_;
  filter_options options_;
  sr_update_form form_;
  detail::nis_gate gate_;
  weights_type w_;
  vector<points, scalar> sqrt_Wc_ = vector<points, scalar>::Zero();
  state x_;
  covariance S_;
};

template <class Process, class State, class Covariance>
sr_ukf(Process, State, Covariance) -> sr_ukf<Process>;
template <class Process, class State, class Covariance>
sr_ukf(Process, State, Covariance, filter_options) -> sr_ukf<Process>;
template <class Process, class State, class Covariance>
sr_ukf(Process, State, Covariance, filter_options, sr_update_form) -> sr_ukf<Process>;
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
sr_ukf(Process, State, Covariance, Scheme) -> sr_ukf<Process, Scheme>;
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
sr_ukf(Process, State, Covariance, Scheme, filter_options) -> sr_ukf<Process, Scheme>;
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
sr_ukf(Process, State, Covariance, Scheme, filter_options, sr_update_form)
    -> sr_ukf<Process, Scheme>;

}  // namespace kf
