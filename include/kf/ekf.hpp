// SPDX-License-Identifier: MIT
// kf::ekf, the extended Kalman filter: covariance form, Jacobians from the model or by automatic
// differentiation, Joseph-form update. It is the reference the other variants are measured
// against: on a linear-Gaussian model it is the exact Kalman filter.
#pragma once

#include <stdexcept>
#include <utility>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/innovation.hpp"
#include "kf/detail/model_access.hpp"
#include "kf/detail/products.hpp"
#include "kf/detail/requirements.hpp"
#include "kf/options.hpp"
#include "kf/result.hpp"

namespace kf {

/// The extended Kalman filter over a process model (see docs/writing-a-model.md).
///
/// predict: x⁻ = f(x, u, dt), P⁻ = F P Fᵀ + Q with F = ∂f/∂x at x.
/// update:  y = z ⊖ h(x⁻), S = H P⁻ Hᵀ + R, K = P⁻ Hᵀ S⁻¹, x = x⁻ ⊞ K y,
///          P = (I − K H) P⁻ (I − K H)ᵀ + K R Kᵀ (Joseph form: symmetric and positive
///          semi-definite for any K, which the short form P = (I − K H) P⁻ is not).
template <class Process>
class ekf {
  static_assert(detail::check_process_model<Process>());
  static_assert(
      !process_model<Process> || linearizable_process_model<Process>,
      "kf::ekf: needs the Jacobian `kf::matrix<N, N> F(const state& x, double dt) "
      "const` (or `F(x, u, dt)` with an input), or a template `f` for automatic "
      "differentiation (`template <class T> kf::vector<N, T> f(const kf::vector<N, T>& "
      "x, double dt) const`); kf::ukf needs neither, and kf::with_numeric_jacobians<Model> "
      "adds F by central differences");

 public:
  using process_type = Process;
  using state = detail::safe_state<Process>;
  using scalar = scalar_of<state>;
  using input = input_of<Process>;
  static constexpr int N = dim<state>;
  using covariance = matrix<N, N, scalar>;

  /// Starts from x0 and P0. Throws std::invalid_argument if x0 is not finite, P0 is not
  /// symmetric positive definite, or an option is out of range.
  ekf(Process model, const state& x0, const covariance& P0, filter_options options = {})
      : model_(std::move(model)),
        x_(x0),
        P_(P0),
        options_(detail::validated(options, "kf::ekf")),
        gate_(options_.gate_probability) {
    if (!detail::finite(x0)) throw std::invalid_argument("kf::ekf: x0 is not finite");
    if (!detail::is_spd(P0))
      throw std::invalid_argument("kf::ekf: P0 is not symmetric positive definite");
  }

  /// Propagates over dt for a model without input.
  predict_result predict(scalar dt) requires(!declares_input<Process>) {
    return propagate(no_input{}, dt);
  }

  /// Propagates over dt with input u, for a model that declares `using input = ...`.
  predict_result predict(const input& u, scalar dt) requires declares_input<Process> {
    return propagate(u, dt);
  }

  /// Fuses measurement z of the measurement model. On any status but `accepted`, x() and P() are
  /// bitwise unchanged.
  template <class Measurement>
  update_result<dim<detail::safe_measurement<Measurement>>, scalar> update(
      const Measurement& model, const detail::safe_measurement<Measurement>& z) {
    static_assert(detail::check_measurement_model<Measurement, state>());
    static_assert(linearizable_measurement_model<Measurement>,
                  "kf::ekf::update: the measurement model needs the Jacobian `kf::matrix<M, N> "
                  "H(const state& x) const`, or a template `h` for automatic differentiation "
                  "(`template <class T> kf::vector<M, T> h(const kf::vector<N, T>& x) const`); "
                  "kf::ukf needs neither, and kf::with_numeric_jacobians<Model> adds H");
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
    if (!detail::is_spd(R)) {
      result.status = status::not_positive_definite;
      return result;
    }
    result.innovation = detail::residual(model, z, zhat);
    if (!detail::finite(result.innovation)) {  // z ⊖ ẑ overflowed
      result.status = status::non_finite_input;
      return result;
    }
    const matrix<N, M, scalar> PHt = detail::product(P_, matrix<N, M, scalar>(H.transpose()));
    result.innovation_covariance = H * PHt + R;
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

    state dx;
    covariance P;
    if (options_.sequential_updates && R.isDiagonal(scalar(0))) {
      // One scalar update per component, all linearised at the prior: the i-th innovation is
      // y_i − H_i dx, where dx is the correction accumulated so far (equal to the vector update).
      dx.setZero();
      P = P_;
      for (int i = 0; i < M; ++i) {
        const auto Hi = H.row(i);
        const vector<N, scalar> PHi = P * Hi.transpose();
        const scalar s = Hi.dot(PHi) + R(i, i);
        if (!(s > scalar(0))) {
          result.status = status::not_positive_definite;
          return result;
        }
        const vector<N, scalar> k = PHi / s;
        dx += k * (result.innovation[i] - Hi.dot(dx));
        const covariance IKH = covariance::Identity() - k * Hi;
        P = detail::sandwich(IKH, P);
        P.noalias() += (R(i, i) * k) * k.transpose();
      }
    } else {
      const matrix<N, M, scalar> K = S.solve(PHt.transpose()).transpose();
      dx = K * result.innovation;
      const covariance IKH = covariance::Identity() - detail::product(K, H);
      P = detail::sandwich(IKH, P_) + detail::sandwich(K, R);
    }
    detail::symmetrize(P);
    const state x = detail::boxplus(model_, x_, dx);
    if (!detail::finite(x) || !detail::finite(P)) {
      result.status = status::non_finite_model;
      return result;
    }
    if (!(P.diagonal().array() > scalar(0)).all()) {
      result.status = status::not_positive_definite;
      return result;
    }
    x_ = x;
    P_ = P;
    return result;
  }

  /// Replaces x and P: a re-initialisation, or a covariance policy's correction
  /// (kf::guarded_filter). Returns non_finite_input if x is not finite and not_positive_definite
  /// if P is not symmetric positive definite; the filter is then unchanged.
  status reset(const state& x, const covariance& P) {
    if (!detail::finite(x)) return status::non_finite_input;
    if (!detail::is_spd(P)) return status::not_positive_definite;
    x_ = x;
    P_ = P;
    return status::accepted;
  }

  const state& x() const { return x_; }
  const covariance& P() const { return P_; }
  const Process& model() const { return model_; }
  Process& model() { return model_; }
  const filter_options& options() const { return options_; }

 private:
  predict_result propagate(const input& u, scalar dt) {
    if (!detail::valid_dt(dt) || !detail::all_finite(u)) return {status::non_finite_input};
    const auto [fx, F, Q] = detail::linearize_step(model_, x_, u, dt);
    if (!detail::finite(fx) || !detail::finite(F) || !detail::finite(Q))
      return {status::non_finite_model};
    if (!detail::is_psd(Q)) return {status::not_positive_definite};
    covariance P = detail::sandwich(F, P_) + Q;
    detail::symmetrize(P);
    if (!detail::finite(P)) return {status::non_finite_model};
    // F P Fᵀ + Q is positive semi-definite in exact arithmetic, but a singular F with Q = 0 leaves
    // a zero variance and a nearly singular P can round to a negative one: either would be a P
    // that no update may start from (the update checks its own posterior the same way).
    if (!(P.diagonal().array() > scalar(0)).all()) return {status::not_positive_definite};
    x_ = fx;
    P_ = P;
    return {};
  }

  Process model_;
  state x_;
  covariance P_;
  filter_options options_;
  detail::nis_gate gate_;
};

template <class Process, class State, class Covariance>
ekf(Process, State, Covariance) -> ekf<Process>;
template <class Process, class State, class Covariance>
ekf(Process, State, Covariance, filter_options) -> ekf<Process>;

}  // namespace kf
