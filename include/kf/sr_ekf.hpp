// SPDX-License-Identifier: MIT
// kf::sr_ekf, the square-root extended Kalman filter: it keeps a lower-triangular factor S with
// P = S Sᵀ and updates it by orthogonal (QR) array algorithms, never by refactoring P. Its P is
// positive semi-definite by construction and it keeps about twice the digits of the covariance
// form on ill-conditioned problems (Grewal & Andrews, Kalman Filtering, ch. 6).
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

namespace kf {

/// The square-root extended Kalman filter; the same models as kf::ekf.
///
/// predict: S⁻ from the QR triangularisation of the pre-array [F S, √Q]ᵀ, so that
///          S⁻ S⁻ᵀ = F S Sᵀ Fᵀ + Q.
/// update:  the array algorithm of Morf & Kailath (1975): an orthogonal Θ takes
///          [√R  H S; 0  S] to the lower-triangular [√S_y 0; K̄ S⁺], with √S_y √S_yᵀ = H P Hᵀ + R,
///          K̄ = P Hᵀ √S_y⁻ᵀ (so K = K̄ √S_y⁻¹) and S⁺ S⁺ᵀ = P − K̄ K̄ᵀ.
template <class Process>
class sr_ekf {
  static_assert(detail::check_process_model<Process>());
  static_assert(!process_model<Process> || linearizable_process_model<Process>,
                "kf::sr_ekf: needs the Jacobian `kf::matrix<N, N> F(const state& x, double dt) "
                "const` (or `F(x, u, dt)` with an input), or a template `f` for automatic "
                "differentiation (`template <class T> kf::vector<N, T> f(const kf::vector<N, T>& "
                "x, double dt) const`); kf::sr_ukf needs neither, and "
                "kf::with_numeric_jacobians<Model> adds F by central differences");

 public:
  using process_type = Process;
  using state = detail::safe_state<Process>;
  using scalar = scalar_of<state>;
  using input = input_of<Process>;
  static constexpr int N = dim<state>;
  using covariance = matrix<N, N, scalar>;

  /// Starts from x0 and P0 (factored here, once). Throws std::invalid_argument if x0 is not
  /// finite, P0 is not symmetric positive definite, or an option is out of range.
  sr_ekf(Process model, const state& x0, const covariance& P0, filter_options options = {})
      : model_(std::move(model)),
        x_(x0),
        options_(detail::validated(options, "kf::sr_ekf")),
        gate_(options_.gate_probability) {
    if (!detail::finite(x0)) throw std::invalid_argument("kf::sr_ekf: x0 is not finite");
    const auto S0 = detail::cholesky_factor(P0);
    if (!S0) throw std::invalid_argument("kf::sr_ekf: P0 is not symmetric positive definite");
    S_ = *S0;
  }

  predict_result predict(scalar dt) requires(!declares_input<Process>) {
    return propagate(no_input{}, dt);
  }

  predict_result predict(const input& u, scalar dt) requires declares_input<Process> {
    return propagate(u, dt);
  }

  /// Fuses measurement z. On any status but `accepted`, x() and sqrt_P() are bitwise unchanged.
  template <class Measurement>
  update_result<dim<detail::safe_measurement<Measurement>>, scalar> update(
      const Measurement& model, const detail::safe_measurement<Measurement>& z) {
    static_assert(detail::check_measurement_model<Measurement, state>());
    static_assert(linearizable_measurement_model<Measurement>,
                  "kf::sr_ekf::update: the measurement model needs the Jacobian `kf::matrix<M, N> "
                  "H(const state& x) const`, or a template `h` for automatic differentiation "
                  "(`template <class T> kf::vector<M, T> h(const kf::vector<N, T>& x) const`); "
                  "kf::sr_ukf needs neither, and kf::with_numeric_jacobians<Model> adds H");
    constexpr int M = dim<detail::safe_measurement<Measurement>>;
    update_result<M, scalar> result;
    if (!detail::finite(z)) {
      result.status = status::non_finite_input;
      return result;
    }
    const auto [zhat, H] = detail::linearize_h(model, x_);
    const matrix<M, M, scalar> R = model.R(x_);
    if (!detail::finite(zhat) || !detail::finite(H) || !detail::finite(R)) {
      result.status = status::non_finite_model;
      return result;
    }
    const auto sqrt_R = detail::cholesky_factor(R);
    if (!sqrt_R) {
      result.status = status::not_positive_definite;
      return result;
    }
    result.innovation = detail::residual(model, z, zhat);
    if (!detail::finite(result.innovation)) {  // z ⊖ ẑ overflowed
      result.status = status::non_finite_input;
      return result;
    }
    const matrix<M, N, scalar> HS = H * S_;

    state dx = state::Zero();
    covariance S = S_;
    if (options_.sequential_updates && R.isDiagonal(scalar(0))) {
      // The exact innovation covariance for the result and the gate, then one 1-dimensional array
      // update per component, linearised at the prior (equal to the vector update).
      const auto full = array_update<M>(*sqrt_R, HS, S_);
      result.innovation_covariance = full.sqrt_Sy * full.sqrt_Sy.transpose();
      if (!innovation_usable(full.sqrt_Sy, result)) return result;
      for (int i = 0; i < M; ++i) {
        const matrix<1, 1, scalar> sqrt_Ri{(*sqrt_R)(i, i)};
        const matrix<1, N, scalar> HSi = H.row(i) * S;
        const auto step = array_update<1>(sqrt_Ri, HSi, S);
        if (!(step.sqrt_Sy(0, 0) > scalar(0))) {
          result.status = status::not_positive_definite;
          return result;
        }
        // The gain K̄/√S_y first: dividing a huge residual by a small √S_y could overflow.
        dx += (step.Kbar / step.sqrt_Sy(0, 0)) * (result.innovation[i] - H.row(i).dot(dx));
        S = step.S;
      }
    } else {
      const auto post = array_update<M>(*sqrt_R, HS, S_);
      result.innovation_covariance = post.sqrt_Sy * post.sqrt_Sy.transpose();
      if (!innovation_usable(post.sqrt_Sy, result)) return result;
      // K y = K̄ √S_y⁻¹ y.
      dx = detail::whitened_correction(post.Kbar, result.innovation, [&](vector<M, scalar> v) {
        detail::forward_substitute(post.sqrt_Sy, v);
        return v;
      });
      S = post.S;
    }
    const state x = detail::boxplus(model_, x_, dx);
    if (!detail::finite(x)) {
      result.status = status::non_finite_model;
      return result;
    }
    // A zero pivot (an update that rounds some variance to nothing) would leave P singular.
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
  /// P = S Sᵀ, formed on request (the filter itself works on S only).
  covariance P() const { return S_ * S_.transpose(); }
  /// The lower-triangular factor S with P = S Sᵀ and a non-negative diagonal.
  const covariance& sqrt_P() const { return S_; }
  const Process& model() const { return model_; }
  Process& model() { return model_; }
  const filter_options& options() const { return options_; }

 private:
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

  /// NIS and gate from the factor √S_y; false (with the status set) when the update must stop.
  template <int M>
  bool innovation_usable(const matrix<M, M, scalar>& sqrt_Sy,
                         update_result<M, scalar>& result) const {
    // √S_y finite is not enough: S_y = √S_y √S_yᵀ must be representable too.
    if (!detail::finite(sqrt_Sy) || !detail::finite(result.innovation_covariance)) {
      result.status = status::non_finite_model;
      return false;
    }
    if (!(sqrt_Sy.diagonal().array() > scalar(0)).all()) {
      result.status = status::not_positive_definite;
      return false;
    }
    vector<M, scalar> w = result.innovation;
    detail::forward_substitute(sqrt_Sy, w);
    result.nis = detail::whitened_nis(w);
    if (!gate_.passes(static_cast<double>(result.nis), M)) {
      result.status = status::gated;
      return false;
    }
    return true;
  }

  predict_result propagate(const input& u, scalar dt) {
    if (!detail::valid_dt(dt) || !detail::all_finite(u)) return {status::non_finite_input};
    const auto [fx, F, Q] = detail::linearize_step(model_, x_, u, dt);
    if (!detail::finite(fx) || !detail::finite(F) || !detail::finite(Q))
      return {status::non_finite_model};
    const auto sqrt_Q = detail::psd_square_root(Q);
    if (!sqrt_Q) return {status::not_positive_definite};
    matrix<2 * N, N, scalar> pre;
    pre.template topRows<N>() = detail::product(F, S_).transpose();
    pre.template bottomRows<N>() = sqrt_Q->transpose();
    const covariance S = detail::lower_triangularize(pre);
    if (const status s = detail::factor_status(S, status::not_positive_definite);
        s != status::accepted)
      return {s};
    x_ = fx;
    S_ = S;
    return {};
  }

  Process model_;
  state x_;
  covariance S_;
  filter_options options_;
  detail::nis_gate gate_;
};

template <class Process, class State, class Covariance>
sr_ekf(Process, State, Covariance) -> sr_ekf<Process>;
template <class Process, class State, class Covariance>
sr_ekf(Process, State, Covariance, filter_options) -> sr_ekf<Process>;

}  // namespace kf
