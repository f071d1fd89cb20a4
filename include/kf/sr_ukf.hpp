// SPDX-License-Identifier: MIT
// kf::sr_ukf, the square-root unscented Kalman filter (van der Merwe & Wan 2001): it keeps the
// lower-triangular factor S with P = S Sᵀ and forms every new factor by Householder QR of a
// compound matrix plus rank-one Cholesky updates, never by refactoring P. The same models and
// schemes as kf::ukf; P stays positive semi-definite by construction. The shell it shares with the
// other filters is detail/filter_shell.hpp; this file is its algebra.
#pragma once

#include <stdexcept>
#include <utility>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky_update.hpp"
#include "kf/detail/filter_shell.hpp"
#include "kf/detail/innovation.hpp"
#include "kf/detail/products.hpp"
#include "kf/detail/sigma_square_root.hpp"
#include "kf/detail/square_root.hpp"
#include "kf/sigma_points.hpp"

namespace kf {

/// How kf::sr_ukf forms the posterior factor S⁺ with S⁺ S⁺ᵀ = P − K Syy Syyᵀ Kᵀ.
enum class sr_update_form {
  /// S⁺ from the QR of [√Wcᵢ (χᵢ ⊟ x − K (Zᵢ ⊖ ẑ)), K √R]ᵀ (the Joseph form as an array): the
  /// posterior is a sum of squares, so it needs no downdate by K Syy. But it takes K from solves
  /// with Syy and then the difference χ − K Z, so when Syy is ill-conditioned (two measurements
  /// of nearly the same thing) K's rounding, amplified by Syy's condition, survives in S⁺: a
  /// state measured twice with R = 10⁻¹⁶ gets P 13 times too large, accepted.
  joseph,
  /// S⁺ = cholupdate(S, K Syy, −1), one rank-one downdate per measurement component
  /// (van der Merwe & Wan 2001, the measurement update of the SR-UKF). Cheaper for M ≪ N, but a
  /// downdate takes the difference of nearly equal squares and fails (status::downdate_failed)
  /// when the posterior variance in some direction falls below ~ε of the prior's.
  downdate,
  /// The joint factor: one QR of the pre-array of the measurement and state deviations together,
  /// [√Wcᵢ (Zᵢ ⊖ ẑ; χᵢ ⊟ x), (√R; 0)]ᵀ, whose lower factor is [[Syy, 0], [K Syy, S⁺]] (then the
  /// centre point's rank-one term on the whole). Syy, the gain and S⁺ come out of one orthogonal
  /// transformation, as in the SR-EKF's array update, with no K formed and nothing subtracted, so
  /// S⁺ is right wherever the factor of the innovation is, ill-conditioned or not (the default:
  /// the twice-measured state above gets P to rounding; Dyer–McReynolds as the Joseph form).
  joint,
};

/// The square-root unscented Kalman filter, additive-noise form.
///
/// predict: χ = sigma points of (x, S), Xᵢ = f(χᵢ, u, dt), x⁻ = X₀ ⊞ Σ Wmᵢ (Xᵢ ⊟ X₀),
///          S⁻ = qr([√Wcᵢ (Xᵢ ⊟ x⁻) for the non-centre points, √Q]ᵀ)ᵀ, then
///          S⁻ = cholupdate(S⁻, X₀ ⊟ x⁻, Wc₀) (a downdate when Wc₀ < 0).
/// update:  χ = fresh sigma points of (x⁻, S⁻), Zᵢ = h(χᵢ), ẑ = Z₀ + Σ Wmᵢ (Zᵢ ⊖ Z₀),
///          Syy = qr([√Wcᵢ (Zᵢ ⊖ ẑ), √R]ᵀ)ᵀ updated by Z₀ ⊖ ẑ with Wc₀,
///          Pxz = Σ Wcᵢ (χᵢ ⊟ x⁻)(Zᵢ ⊖ ẑ)ᵀ, K = (Pxz / Syyᵀ) / Syy, x = x⁻ ⊞ K (z ⊖ ẑ),
///          S⁺ by the chosen sr_update_form (by default with Syy and K Syy from one QR of the
///          measurement and state deviations together).
///
/// predict, update, x(), P(), sqrt_P(), scheme(), reset and the other members every filter shares
/// are its base's, kf::detail::filter_shell (not in this reference): the main page lists them.
// Scheme is constrained on the class itself (not only by the static_assert below) so that the
// deduction guide implied by the (model, x0, P0, scheme) constructor is discarded, without
// instantiating the class, when the fourth argument is a kf::filter_options.
template <class Process, sigma_point_scheme Scheme = merwe_scaled>
class sr_ukf : public detail::filter_shell<sr_ukf<Process, Scheme>> {
  using shell = detail::filter_shell<sr_ukf<Process, Scheme>>;
  friend shell;

 public:
  using shell::N;
  using typename shell::state, typename shell::tangent, typename shell::covariance,
      typename shell::scalar;
  using scheme_type = Scheme;                               ///< the sigma-point scheme
  static constexpr int points = Scheme::template count<N>;  ///< the number of sigma points

  /// Starts from x0 and P0 (factored here, once) with the default scheme. Throws
  /// std::invalid_argument if x0 is not finite, P0 is not symmetric positive definite, or an
  /// option is out of range.
  sr_ukf(Process model, const state& x0, const covariance& P0, filter_options options = {},
         sr_update_form form = sr_update_form::joint)
      : sr_ukf(std::move(model), x0, P0, Scheme{}, options, form) {}

  /// Starts from x0 and P0 with the given scheme (its parameters are validated here too).
  sr_ukf(Process model, const state& x0, const covariance& P0, Scheme scheme,
         filter_options options = {}, sr_update_form form = sr_update_form::joint)
      : shell(std::move(model), x0, P0, options, scheme),
        form_(validated(form)),
        steps_(this->weights(), "kf::sr_ukf") {}

  /// The form of the measurement update, chosen at construction.
  sr_update_form update_form() const { return form_; }

 private:
  static sr_update_form validated(sr_update_form form) {
    if (!(form == sr_update_form::joseph || form == sr_update_form::downdate ||
          form == sr_update_form::joint))
      throw std::invalid_argument("kf::sr_ukf: form is not a kf::sr_update_form");
    return form;
  }

  template <class Propagated>
  status time_update(const Propagated& propagated, state& x, covariance& S) const {
    const auto& X = propagated.X;
    const auto& Q = propagated.Q;
    covariance sqrt_Q;
    if (const status s = this->process_noise_factor(Q, sqrt_Q); s != status::accepted) return s;
    matrix<N, points, scalar> dX;
    this->ut_.mean_and_deviations(this->model_, X, x, dX);
    S = steps_.triangularize_with_factor(dX, sqrt_Q);
    // A factor whose S Sᵀ overflows is out before the centre term, which would only fail on it.
    if (!detail::finite(S) || !detail::finite(S.rowwise().squaredNorm()))
      return status::non_finite_model;
    return steps_.center_update(S, tangent(dX.col(0)));
  }

  template <class Measurement, class Observed, int M>
  status correct(const Measurement& model, const Observed& observed, const vector<M, scalar>& zhat,
                 const matrix<M, M, scalar>&, const matrix<M, M, scalar>& sqrt_R,
                 update_result<M, scalar>& result, tangent& dx, covariance& S) const {
    using meas = vector<M, scalar>;
    matrix<M, points, scalar> dZ;
    matrix<N, points, scalar> dX;
    this->ut_.update_deviations(this->model_, model, observed, this->x_, zhat, dZ, dX);
    if (form_ == sr_update_form::joint) {
      const status s = correct_joint(observed, sqrt_R, dZ, dX, result, dx, S);
      return s == status::accepted ? check_posterior(S, dX) : s;
    }

    matrix<M, M, scalar> Syy = steps_.triangularize_with_factor(dZ, sqrt_R);
    if (!detail::finite(Syy)) return status::non_finite_model;  // before the centre term
    if (const status s = steps_.center_update(Syy, meas(dZ.col(0))); s != status::accepted)
      return s;
    if (const status s = check_innovation(Syy, observed, result); s != status::accepted) return s;
    const auto Syy_lower = Syy.template triangularView<Eigen::Lower>();

    // K = Pxz Syy⁻ᵀ Syy⁻¹ by two triangular solves; U = K Syy = Pxz Syy⁻ᵀ is the first of them,
    // and K y = U (Syy⁻¹ y), so neither the downdate form nor the state correction needs K.
    const matrix<N, M, scalar> Pxz = detail::weighted_cross(dX, this->weights().Wc, dZ);
    const matrix<M, N, scalar> Ut = Syy_lower.solve(Pxz.transpose());
    dx = detail::whitened_correction(matrix<N, M, scalar>(Ut.transpose()), result.innovation,
                                     [&](const meas& v) { return meas(Syy_lower.solve(v)); });
    if (form_ == sr_update_form::downdate) {
      S = this->sqrt_P();
      for (int j = 0; j < M; ++j)
        if (!detail::cholesky_update(S, tangent(Ut.row(j).transpose()), scalar(-1)))
          return status::downdate_failed;
      return check_posterior(S, dX);
    }
    const matrix<N, M, scalar> K =
        Syy.transpose().template triangularView<Eigen::Upper>().solve(Ut).transpose();
    const matrix<N, points, scalar> E = dX - K * dZ;
    S = steps_.triangularize(E, matrix<N, M, scalar>(K * sqrt_R));
    if (const status s = steps_.center_update(S, tangent(E.col(0))); s != status::accepted)
      return s;
    return check_posterior(S, dX);
  }

  // The posterior's resolution. Whatever the form, S⁺ comes out of arithmetic on the prior's
  // sigma deviations (the QR of a pre-array holding √Wcᵢ dXᵢ, E = dX − K dZ, or downdates of S),
  // which resolves each row of S⁺ only to about ε times the spread of that state's deviations,
  // ‖√Wc dXᵢ‖, the prior's σᵢ. An update that takes a σ down by more than that is rounding:
  // with P0 = 1e300 I and a fix of σ = 0.5, S⁺₀₀ came out 9e133, and was accepted.
  // A row of S⁺ below min_innovation_rcond (default kf::default_min_factor_resolution, 1e-10)
  // times its spread is refused as ill_conditioned: the σ it would report is known to ε over
  // that ratio at best. A fix of 1 cm against a prior of 100 km is a ratio of 1e-7, and passes.
  // (In float a σ at float's resolution of the state passes: kf::default_min_factor_resolution.)
  status check_posterior(const covariance& S, const matrix<N, points, scalar>& dX) const {
    const double min_ratio =
        this->options_.min_innovation_rcond.value_or(default_min_factor_resolution);
    if (!(min_ratio > 0)) return status::accepted;
    const tangent spread = steps_.spread(dX);
    const tangent sigma = S.rowwise().norm();
    for (int i = 0; i < N; ++i)
      if (!(static_cast<double>(sigma[i]) >= min_ratio * static_cast<double>(spread[i])))
        return status::ill_conditioned;
    return status::accepted;
  }

  // The joint form: the lower factor of [√Wcᵢ (dZᵢ; dXᵢ), (√R; 0)]ᵀ is [[Syy, 0], [K Syy, S⁺]],
  // because its square [[Pzz, Pzx], [Pxz, P]] factors block by block with the Schur complement
  // P − Pxz Pzz⁻¹ Pzx = S⁺ S⁺ᵀ in the corner.
  template <class Observed, int M>
  status correct_joint(const Observed& observed, const matrix<M, M, scalar>& sqrt_R,
                       const matrix<M, points, scalar>& dZ, const matrix<N, points, scalar>& dX,
                       update_result<M, scalar>& result, tangent& dx, covariance& S) const {
    using meas = vector<M, scalar>;
    constexpr int J = M + N;
    matrix<J, points, scalar> D;
    D.template topRows<M>() = dZ;
    D.template bottomRows<N>() = dX;
    matrix<J, M, scalar> B = matrix<J, M, scalar>::Zero();
    B.template topRows<M>() = sqrt_R;
    matrix<J, J, scalar> joint = steps_.triangularize(D, B);
    if (!detail::finite(joint)) return status::non_finite_model;  // before the centre term
    // The innovation is judged first, as in the other forms (its status, NIS and gate before any
    // failure of the posterior): Syy's centre term alone gives the same top-left block, bit for
    // bit, that the centre term on the whole factor gives (the rank-one update's first M columns
    // see only Syy and the first M entries of the vector).
    matrix<M, M, scalar> Syy = joint.template topLeftCorner<M, M>();
    if (const status s = steps_.center_update(Syy, meas(dZ.col(0))); s != status::accepted)
      return s;
    if (const status s = check_innovation(Syy, observed, result); s != status::accepted) return s;
    if (const status s = steps_.center_update(joint, vector<J, scalar>(D.col(0)));
        s != status::accepted)
      return s;
    const auto Syy_lower = Syy.template triangularView<Eigen::Lower>();
    // K y = (K Syy)(Syy⁻¹ y), K Syy the joint factor's lower-left block.
    dx = detail::whitened_correction(matrix<N, M, scalar>(joint.template bottomLeftCorner<N, M>()),
                                     result.innovation,
                                     [&](const meas& v) { return meas(Syy_lower.solve(v)); });
    S = joint.template bottomRightCorner<N, N>();
    return status::accepted;
  }

  // What every form checks of the innovation's factor before it corrects anything: Pzz = Syy Syyᵀ
  // representable, Syy of full rank, the information guard, the NIS and the gate.
  template <class Observed, int M>
  status check_innovation(const matrix<M, M, scalar>& Syy, const Observed& observed,
                          update_result<M, scalar>& result) const {
    result.innovation_covariance = Syy * Syy.transpose();
    if (!detail::finite(Syy) || !detail::finite(result.innovation_covariance))
      return status::non_finite_model;
    if (!(Syy.diagonal().array() > scalar(0)).all()) return status::not_positive_definite;
    // The information guard of a derivative-free square-root update. The Zᵢ carry a rounding
    // error of about ε max|Zᵢ| from evaluating h, and the update resolves the innovation down to
    // the smallest pivot of Syy, so min pivot / max|Zᵢ| plays the part of a reciprocal condition
    // number: the update's information is known to about ε over it. On Dyer–McReynolds it is
    // ≈ δ/2: δ = 10⁻⁹ passes the default 10⁻¹⁰, δ = 10⁻¹⁰ does not, and unguarded δ = 10⁻¹¹
    // leaves P with a relative error of 3·10⁻⁶. The factor is held to min_innovation_rcond
    // directly, where the conventional forms hold S (the factor's square) to it, and its default
    // is the same in every scalar (kf::default_min_factor_resolution): unlike their rcond, this
    // ratio can fall far below ε, so 1e-10 still fires in float.
    if (const double min_rcond =
            this->options_.min_innovation_rcond.value_or(default_min_factor_resolution);
        min_rcond > 0) {
      const scalar z_scale = observed.Z.cwiseAbs().maxCoeff();
      if (!(static_cast<double>(Syy.diagonal().minCoeff()) >=
            min_rcond * static_cast<double>(z_scale)))
        return status::ill_conditioned;
    }
    result.nis = detail::whitened_nis(
        vector<M, scalar>(Syy.template triangularView<Eigen::Lower>().solve(result.innovation)));
    if (!this->passes_gate(result)) return result.status;
    return status::accepted;
  }

  sr_update_form form_;
  detail::sigma_square_root<N, points, scalar> steps_;
};

/// kf::sr_ukf's traits: its process model, its sigma-point scheme, only the factor S stored.
template <class Process, class Scheme>
struct filter_traits<sr_ukf<Process, Scheme>>
    : detail::traits_of<Process, Scheme, covariance_storage::factor> {
  static constexpr const char* name = "kf::sr_ukf";  ///< the filter's name in messages
  /// With a declared Q_sparsity the time update checks Q itself (process_noise_factor), its
  /// finiteness and its zeros together.
  static constexpr bool checks_Q = declares_Q_sparsity<Process>;
};

///@{

/// Deduces the process model's type, and the scheme's when one is given:
/// `kf::sr_ukf filter{model, x0, P0, kf::julier{}};`.
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
sr_ukf(Process, State, Covariance, Scheme) -> sr_ukf<Process, Scheme>;
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
sr_ukf(Process, State, Covariance, Scheme, filter_options) -> sr_ukf<Process, Scheme>;
template <class Process, class State, class Covariance, sigma_point_scheme Scheme>
sr_ukf(Process, State, Covariance, Scheme, filter_options, sr_update_form)
    -> sr_ukf<Process, Scheme>;
template <class Process, class State, class Covariance>
sr_ukf(Process, State, Covariance) -> sr_ukf<Process>;
template <class Process, class State, class Covariance>
sr_ukf(Process, State, Covariance, filter_options) -> sr_ukf<Process>;
template <class Process, class State, class Covariance>
sr_ukf(Process, State, Covariance, filter_options, sr_update_form) -> sr_ukf<Process>;
///@}

}  // namespace kf
