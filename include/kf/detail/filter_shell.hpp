// SPDX-License-Identifier: MIT
// The shell every kf filter shares: construction and its checks, both predict overloads, the
// opening and closing of every update, reset, and the accessors. A filter (ekf.hpp, ukf.hpp,
// sr_ekf.hpp, sr_ukf.hpp) derives from it (CRTP) and supplies only its mathematics, so that a
// rule about bad input, about what a rejected step may touch, or about which status an event gets,
// is written once and holds for all four by construction (docs/robustness.md).
//
// The protocol. The shell validates what it is given, evaluates the models (f, F, Q and h, H for
// the linearising filters; f and h at the sigma points for the unscented ones, whose scheme and
// weights it keeps), checks that they returned finite values, and asks the filter for a candidate:
//   predict: `status time_update(evaluated, x, C) const` writes the propagated mean and
//            covariance from f, F and Q at x (kf::transition) or the sigma points' images;
//   update:  `status correct(model, observed, ẑ, R, √R, result, dx, C) const` computes the
//            innovation statistics and the correction (it calls passes_gate() when the NIS is
//            known).
// C is the covariance in the filter's storage form (P, or its factor S). Nothing is written
// before commit(), which checks the candidate and replaces x and C together, so every refused
// step leaves the filter bitwise as it was.
#pragma once

#include <optional>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/innovation.hpp"
#include "kf/detail/model_access.hpp"
#include "kf/detail/requirements.hpp"
#include "kf/detail/square_root.hpp"
#include "kf/detail/unscented_transform.hpp"
#include "kf/options.hpp"
#include "kf/result.hpp"

namespace kf::detail {

/// h(x) and H of a linearising filter are usable: every entry finite (a selection is).
template <class Measurement, int K>
bool finite(const linearized_observation<Measurement, K>& o) {
  if constexpr (is_selection<decltype(o.H)>)
    return finite(o.zhat);
  else
    return finite(o.zhat) && finite(o.H);
}

/// The traits every filter declares through this base: the storage says whether it is a
/// square-root filter.
template <class Process, class Scheme, covariance_storage Storage>
struct traits_of {
  using process_type = Process;
  using scheme_type = Scheme;
  static constexpr covariance_storage storage = Storage;
  static constexpr bool square_root = Storage == covariance_storage::factor;
};

/// f(x), F and Q of a linearising filter's step are usable: every entry finite. F and Q in one
/// sum of F·0 + Q·0 (one pass and one reduction instead of two; see finite in checks.hpp).
template <int N, class Scalar, int K>
bool finite(const transition<N, Scalar, K>& t) {
  return finite(t.x) && (t.F.array() * Scalar(0) + t.Q.array() * Scalar(0)).sum() == Scalar(0);
}

/// A filter's traits say it checks F (checks_F) or Q (checks_Q) itself; false when they say
/// nothing.
template <class Traits>
inline constexpr bool checks_F_itself = requires {
  requires Traits::checks_F;
};
template <class Traits>
inline constexpr bool checks_Q_itself = requires {
  requires Traits::checks_Q;
};

/// A matrix with a declared pattern usable: accepted when it is finite and zero outside Pattern,
/// outside_declared_sparsity when it is finite and is not, non_finite_model otherwise.
template <auto Pattern, class Scalar, int N>
status pattern_status(const matrix<N, N, Scalar>& A) {
  if (finite_and_zero_outside<Pattern>(A)) return status::accepted;
  return finite(A) ? status::outside_declared_sparsity : status::non_finite_model;
}

template <class Derived>
class filter_shell {
 public:
  using traits = filter_traits<Derived>;
  using process_type = typename traits::process_type;
  using state = safe_state<process_type>;
  /// The error space: the state itself, or the model's tangent on a manifold
  /// (docs/writing-a-model.md, "States on manifolds").
  using tangent = safe_tangent<process_type>;
  using scalar = scalar_of<state>;
  using input = input_of<process_type>;
  /// N, the dimension of the error space: of P, Q, F and the gain's rows. The state's own size
  /// when the model declares no tangent (then both are N).
  static constexpr int N = dim<tangent>;
  using covariance = matrix<N, N, scalar>;
  /// f(x), F and Q of one linearised step: x in the state's storage, F and Q in the error space.
  using linearized_step = transition<dim<state>, scalar, N>;
  static constexpr bool square_root = traits::square_root;
  static constexpr bool keeps_factor = traits::storage == covariance_storage::covariance_and_factor;
  static constexpr bool unscented = !std::is_void_v<typename traits::scheme_type>;

 private:
  using scheme_or_void = typename traits::scheme_type;
  // The model's checks (requirements.hpp) report each mistake by a static_assert of their own
  // and say whether the model passed. A model that did not stops here: the members that use it
  // are not instantiated, so the compiler shows kf's message and nothing that cascades from the
  // same mistake (docs/compile-errors.md). What the filter needs beyond a valid process model is
  // checked only once the model itself is.
  static constexpr bool process_valid = check_process_model<process_type>();
  static constexpr bool model_valid = [] {
    if constexpr (process_valid) {
      return check_filter_process<process_type, scheme_or_void, square_root>();
    } else {
      return false;
    }
  }();
  // Declared with the class, so that the checks run when the filter type is formed (a filter
  // that is only constructed is checked too), not when a member first uses model_valid.
  using checked = std::bool_constant<model_valid>;
  using transform =
      std::conditional_t<unscented, unscented_transform<process_type, scheme_or_void>, absent>;

  /// The same for one update: the measurement model, what this filter needs of it (H, or its
  /// automatic differentiation, for the linearising filters), and then the argument z.
  /// Each check is named only where the ones before it passed: naming a check instantiates it,
  /// even on the right of a `&&` that is false.
  template <class Measurement, class Z>
  static constexpr bool update_valid() {
    if constexpr (!model_valid) {
      return false;
    } else if constexpr (!check_measurement_model<Measurement, state, N>()) {
      return false;
    } else if constexpr (!unscented) {
      if constexpr (!check_linearizable_measurement<Measurement, square_root, N>()) {
        return false;
      } else {
        return check_measurement_argument<Z, Measurement>();
      }
    } else {
      return check_measurement_argument<Z, Measurement>();
    }
  }

 public:
  /// Propagates over dt for a model without input.
  predict_result predict(scalar dt) requires(!declares_input<process_type>) {
    return propagate(no_input{}, dt);
  }

  /// Propagates over dt with input u, for a model that declares `using input = ...`.
  predict_result predict(const input& u, scalar dt) requires declares_input<process_type> {
    return propagate(u, dt);
  }

  /// Fuses measurement z of the measurement model. On any status but `accepted`, x() and P()
  /// (sqrt_P() for a square-root filter) are bitwise unchanged.
  template <class Measurement>
  update_result<dim<safe_measurement<Measurement>>, scalar> update(
      const Measurement& model, const safe_measurement<Measurement>& z) {
    if constexpr (!update_valid<Measurement, safe_measurement<Measurement>>()) {
      return {};
    } else {
      return fuse(model, z);
    }
  }

  /// The same for z of another type: an Eigen expression of the measurement's size and scalar
  /// is converted; anything else is refused with kf's message, naming the sizes found and
  /// expected (instead of Eigen's YOU_MIXED_MATRICES_OF_DIFFERENT_SIZES from the conversion).
  template <class Measurement, class Z>
  requires(!std::is_same_v<std::remove_cvref_t<Z>, safe_measurement<Measurement>>)
      update_result<dim<safe_measurement<Measurement>>, scalar> update(const Measurement& model,
                                                                       const Z& z) {
    if constexpr (!update_valid<Measurement, Z>()) {
      return {};
    } else {
      return fuse(model, safe_measurement<Measurement>(z));
    }
  }

  /// Replaces x and P (factored here for the filters that keep a factor): a re-initialisation,
  /// or a covariance policy's correction (kf::guarded_filter). Returns non_finite_input if x is
  /// not finite and not_positive_definite if P is not symmetric positive definite; the filter is
  /// then unchanged.
  status reset(const state& x, const covariance& P) {
    if (!finite(x)) return status::non_finite_input;
    return adopt(x, P);
  }

  /// Replaces x and the factor S (P = S Sᵀ), as a covariance policy does (kf::guarded_filter):
  /// S must be lower-triangular with a positive diagonal and S Sᵀ representable. Returns
  /// non_finite_input, non_finite_model or not_positive_definite otherwise, and the filter is
  /// then unchanged.
  status reset_sqrt(const state& x, const covariance& S) requires square_root {
    if (!finite(x)) return status::non_finite_input;
    if (!S.isLowerTriangular(scalar(0))) return status::not_positive_definite;
    if (const status s = factor_status(S, status::not_positive_definite); s != status::accepted)
      return s;
    x_ = x;
    stored_ = S;
    return status::accepted;
  }

  const state& x() const { return x_; }

  /// P; for a square-root filter S Sᵀ, formed on request (the filter works on S only, and keeping
  /// a copy of P in step would cost an N³ product per step that nobody may read).
  decltype(auto) P() const { return covariance_from<square_root>(stored_); }

  /// The lower-triangular factor S with P = S Sᵀ and a positive diagonal.
  const covariance& sqrt_P() const requires square_root { return stored_; }

  const process_type& model() const { return model_; }
  process_type& model() { return model_; }
  const filter_options& options() const { return options_; }

  /// The sigma-point scheme (unscented filters).
  const auto& scheme() const requires unscented { return ut_.scheme(); }
  /// The scheme's weights for this N (unscented filters; computed once, at construction).
  const auto& weights() const requires unscented { return ut_.weights(); }

 protected:
  /// Q positive semi-definite: with its declared pattern when the model has one (Q_sparsity:
  /// finite and zero outside it, checked here, then symmetric on the pattern's pairs), else
  /// is_psd_of_finite (Q's finiteness checked by usable). For the covariance forms' time updates.
  status process_noise_status(const covariance& Q) const {
    if constexpr (declares_Q_sparsity<process_type>) {
      if (const status s = pattern_status<process_type::Q_sparsity>(Q); s != status::accepted)
        return s;
      return is_psd_with_pattern<process_type::Q_sparsity>(Q) ? status::accepted
                                                              : status::not_positive_definite;
    } else {
      return is_psd_of_finite(Q) ? status::accepted : status::not_positive_definite;
    }
  }

  /// √Q, lower triangular, for the square-root filters' time updates, or why Q is refused. With a
  /// declared Q_sparsity, Q is checked against it as kf::ekf and kf::ukf check it
  /// (process_noise_status), and a diagonal pattern's Q factors as the square roots of its
  /// diagonal; otherwise psd_square_root decides.
  status process_noise_factor(const covariance& Q, covariance& sqrt_Q) const {
    if constexpr (declares_Q_sparsity<process_type>) {
      if (const status s = process_noise_status(Q); s != status::accepted) return s;
      if constexpr (symmetric_pairs<process_type::Q_sparsity>::count == 0) {
        sqrt_Q = Q.diagonal().cwiseSqrt().asDiagonal();
        return status::accepted;
      } else {
        return psd_cholesky(Q, sqrt_Q) ? status::accepted : status::not_positive_definite;
      }
    } else {
      const auto factor = psd_square_root(Q);
      if (!factor) return status::not_positive_definite;
      sqrt_Q = *factor;
      return status::accepted;
    }
  }

  /// Starts from x0 and P0. Throws std::invalid_argument, naming the filter, if an option is out
  /// of range, x0 is not finite or P0 is not symmetric positive definite.
  filter_shell(process_type model, const state& x0, const covariance& P0,
               const filter_options& options) requires(!unscented)
      : filter_shell(std::move(model), x0, P0, options, absent{}) {}

  /// The same with the unscented filters' scheme (validated here too, by computing its weights).
  template <class Scheme>
  filter_shell(process_type model, const state& x0, const covariance& P0,
               const filter_options& options, const Scheme& scheme)
      : model_(std::move(model)),
        options_(validated(options, traits::name)),
        gate_(options_.gate_probability),
        ut_(scheme) {
    if (!finite(x0)) throw std::invalid_argument(std::string(traits::name) + ": x0 is not finite");
    if (adopt(x0, P0) != status::accepted)
      throw std::invalid_argument(std::string(traits::name) +
                                  ": P0 is not symmetric positive definite");
  }

  /// The lower Cholesky factor of P: L (kf::ukf) or S (the square-root filters).
  const covariance& factor() const requires(square_root || keeps_factor) {
    if constexpr (square_root) {
      return stored_;
    } else {
      return L_;
    }
  }

  /// True when the NIS in `result` passes the gate; otherwise sets status::gated.
  template <int M>
  bool passes_gate(update_result<M, scalar>& result) const {
    if (gate_.passes(static_cast<double>(result.nis), M)) return true;
    result.status = status::gated;
    return false;
  }

  process_type model_;
  filter_options options_;
  nis_gate gate_;
  [[no_unique_address]] transform ut_;  ///< the scheme and its weights (unscented filters)
  state x_;

 private:
  const Derived& self() const { return static_cast<const Derived&>(*this); }

  /// One update on a valid model and z: the protocol's opening checks, the filter's correction,
  /// the commit.
  template <class Measurement>
  update_result<dim<safe_measurement<Measurement>>, scalar> fuse(
      const Measurement& model, const safe_measurement<Measurement>& z) {
    constexpr int M = dim<safe_measurement<Measurement>>;
    update_result<M, scalar> result;
    if (!finite(z)) {
      result.status = status::non_finite_input;
      return result;
    }
    const auto observed = observe(model);
    const matrix<M, M, scalar> R = model.R(x_);
    if (!finite(observed) || !finite(R)) {
      result.status = status::non_finite_model;
      return result;
    }
    // R positive definite, and factored for the square-root filters' corrections (the others are
    // handed R again in the place of √R, which they do not read).
    std::optional<matrix<M, M, scalar>> factored;
    if constexpr (square_root) factored = cholesky_factor(R);
    if (square_root ? !factored : !positive_definite_of_finite(R)) {
      result.status = status::not_positive_definite;
      return result;
    }
    const matrix<M, M, scalar>& sqrt_R = square_root ? *factored : R;
    const vector<M, scalar> zhat = predicted_measurement(model, observed);
    result.innovation = residual(model, z, zhat);
    if (!finite(result.innovation)) {  // z ⊖ ẑ overflowed
      result.status = status::non_finite_input;
      return result;
    }
    tangent dx;
    covariance C;
    result.status = self().correct(model, observed, zhat, R, sqrt_R, result, dx, C);
    if (result.status == status::accepted) result.status = commit(boxplus(model_, x_, dx), C);
    return result;
  }

  /// h and H at x (linearising filters), or χ and h(χ) at the sigma points of (x, P).
  template <class Measurement>
  auto observe(const Measurement& model) const {
    if constexpr (unscented) {
      return ut_.observe(model_, model, x_, factor());
    } else {
      return linearize_h(model_, model, x_);
    }
  }

  /// ẑ: h(x), or the weighted mean of the sigma points' images.
  template <class Measurement, class Observed>
  auto predicted_measurement(const Measurement& model, const Observed& observed) const {
    if constexpr (unscented) {
      return ut_.mean_measurement(model, observed.Z);
    } else {
      return observed.zhat;
    }
  }

  /// f, F and Q at x (linearising filters), or f at the sigma points of (x, P) and Q.
  auto evaluate_process(const input& u, scalar dt) const {
    if constexpr (unscented) {
      return ut_.propagate(model_, x_, factor(), u, dt);
    } else {
      return linearize_step(model_, x_, u, dt);
    }
  }

  /// The model's output for a step finite, except what the filter checks itself with a declared
  /// pattern (traits checks_F: kf::ekf checks F; checks_Q: every filter checks Q).
  template <class Evaluated>
  static bool usable(const Evaluated& evaluated) {
    constexpr bool own_F = checks_F_itself<traits>;
    constexpr bool own_Q = checks_Q_itself<traits>;
    if constexpr (!unscented && (own_F || own_Q)) {
      return finite(evaluated.x) && (own_F || finite(evaluated.F)) &&
             (own_Q || finite(evaluated.Q));
    } else if constexpr (unscented && own_Q) {
      return finite(evaluated.X);
    } else {
      return finite(evaluated);
    }
  }

  predict_result propagate(const input& u, scalar dt) {
    if constexpr (!model_valid) {
      return {};  // the model's mistake is reported by its check; nothing more is compiled
    } else {
      return propagate_valid(u, dt);
    }
  }

  predict_result propagate_valid(const input& u, scalar dt) {
    if (!valid_dt(dt)) return {status::invalid_time_step};
    if (!all_finite(u)) return {status::non_finite_input};
    const auto evaluated = evaluate_process(u, dt);
    if (!usable(evaluated)) return {status::non_finite_model};
    state x;
    covariance C;
    const status s = self().time_update(evaluated, x, C);
    if (s != status::accepted) return {s};
    return {commit(x, C)};
  }

  /// Takes (x, P) after the caller checked x: P must be symmetric positive definite (factored).
  status adopt(const state& x, const covariance& P) {
    const auto L = cholesky_factor(P);
    if (!L) return status::not_positive_definite;
    x_ = x;
    if constexpr (square_root) {
      stored_ = *L;
    } else {
      stored_ = P;
      if constexpr (keeps_factor) L_ = *L;
    }
    return status::accepted;
  }

  /// Replaces x and the covariance by a step's candidate, or returns why it may not:
  /// non_finite_model for a non-finite x or a covariance that is not representable,
  /// not_positive_definite for one that is not positive definite. The covariance form checks
  /// P's diagonal, or factors P where the filter keeps the factor; the square-root form checks
  /// S's pivots and that S Sᵀ is representable (factor_status).
  status commit(const state& x, const covariance& C) {
    if (!finite(x)) return status::non_finite_model;
    if constexpr (square_root) {
      if (const status s = factor_status(C, status::not_positive_definite); s != status::accepted)
        return s;
    } else {
      if (!finite(C)) return status::non_finite_model;
      if constexpr (keeps_factor) {
        const auto L = cholesky_factor(C);
        if (!L) return status::not_positive_definite;
        L_ = *L;
      } else if (!(C.diagonal().array() > scalar(0)).all()) {
        return status::not_positive_definite;
      }
    }
    x_ = x;
    stored_ = C;
    return status::accepted;
  }

  covariance stored_;  ///< P, or S with P = S Sᵀ for the square-root form
  [[no_unique_address]] std::conditional_t<keeps_factor, covariance, absent> L_{};
};

}  // namespace kf::detail
