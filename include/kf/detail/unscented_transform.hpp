// SPDX-License-Identifier: MIT
// The unscented transform as kf::ukf and kf::sr_ukf both run it: the scheme and its weights, the
// sigma points of (x, L) through f or h, and their weighted mean on the state's manifold. What the
// two filters then do with the deviations (a covariance sum, or a QR of them) is their own.
#pragma once

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/model_access.hpp"
#include "kf/detail/requirements.hpp"
#include "kf/sigma_points.hpp"

namespace kf::detail {

/// The sigma points χ (as stored states, N numbers each) and their images Z = h(χ) of one
/// unscented measurement update.
template <int N, int M, int Points, class Scalar>
struct sigma_observation {
  matrix<N, Points, Scalar> chi;
  matrix<M, Points, Scalar> Z;
};

/// h returned finite values at every sigma point.
template <int N, int M, int Points, class Scalar>
bool finite(const sigma_observation<N, M, Points, Scalar>& o) {
  return finite(o.Z);
}

/// The images X = f(χ) of the sigma points over one step, Q at the mean, and the points χ
/// themselves (the unscented smoother's cross-covariance needs them). Points are stored states
/// (N numbers); Q lives in the error space (K × K, K = N unless the model declares a tangent).
template <int N, int Points, class Scalar, int K = N>
struct sigma_propagation {
  matrix<N, Points, Scalar> X;
  matrix<K, K, Scalar> Q;
  matrix<N, Points, Scalar> chi;
};

/// f returned finite values at every sigma point, and Q is finite.
template <int N, int Points, class Scalar, int K>
bool finite(const sigma_propagation<N, Points, Scalar, K>& p) {
  return finite(p.X) && finite(p.Q);
}

/// A scheme with its weights for the error dimension K, computed (and so validated) once. On a
/// manifold (a declared tangent) the points are drawn in the tangent space and mapped through
/// ⊞, their mean is found by iterating ⊟ and ⊞ (manifold_mean), and the deviations are ⊟.
template <class Process, class Scheme>
class unscented_transform {
 public:
  using state = safe_state<Process>;
  using tangent = safe_tangent<Process>;
  using scalar = scalar_of<state>;
  static constexpr int N = dim<state>;    ///< numbers stored per state
  static constexpr int K = dim<tangent>;  ///< the error dimension, which sets the points
  static constexpr int points = Scheme::template count<K>;
  using weights_type = sigma_weights<K, points, scalar>;

  explicit unscented_transform(const Scheme& scheme)
      : scheme_(scheme), w_(scheme_.template weights<K, scalar>()) {}

  const Scheme& scheme() const { return scheme_; }
  const weights_type& weights() const { return w_; }

  /// χ = the sigma points of (x, L L ᵀ), through f: X = f(χ, u, dt), and Q(x, u, dt). A model
  /// with f_batch takes all the points in one call (has_batched_transition).
  sigma_propagation<N, points, scalar, K> propagate(const Process& model, const state& x,
                                                    const matrix<K, K, scalar>& L,
                                                    const input_of<Process>& u, scalar dt) const {
    sigma_propagation<N, points, scalar, K> p;
    p.chi = sigma_points(w_, x, L, plus(model));
    if constexpr (has_batched_transition<Process, points>) {
      p.X = call_f_batch(model, p.chi, u, dt);
    } else {
      for (int i = 0; i < points; ++i) p.X.col(i) = call_f(model, state(p.chi.col(i)), u, dt);
    }
    p.Q = call_Q(model, x, u, dt);
    return p;
  }

  /// χ = fresh sigma points of (x, L Lᵀ), through h: Z = h(χ).
  template <class Measurement>
  auto observe(const Process& process, const Measurement& model, const state& x,
               const matrix<K, K, scalar>& L) const {
    constexpr int M = measurement_dim<Measurement>;
    sigma_observation<N, M, points, scalar> o;
    o.chi = sigma_points(w_, x, L, plus(process));
    for (int i = 0; i < points; ++i) o.Z.col(i) = model.h(state(o.chi.col(i)));
    return o;
  }

  /// ẑ = Z₀ + Σ Wmᵢ (Zᵢ ⊖ Z₀), with the measurement model's residual.
  template <class Measurement, int M>
  vector<M, scalar> mean_measurement(const Measurement& model,
                                     const matrix<M, points, scalar>& Z) const {
    using meas = vector<M, scalar>;
    return weighted_mean(
        w_.Wm, Z, [](const meas& a, const meas& d) { return meas(a + d); },
        measurement_minus<M>(model));
  }

  /// The mean x of propagated points and their deviations Xᵢ ⊟ x. Without a declared tangent,
  /// x = X₀ ⊞ Σ Wmᵢ (Xᵢ ⊟ X₀), exact in a vector space and the wrapped mean for angles; on a
  /// manifold the same step is repeated from the new estimate until it converges
  /// (manifold_mean).
  void mean_and_deviations(const Process& model, const matrix<N, points, scalar>& X, state& x,
                           matrix<K, points, scalar>& dX) const {
    if constexpr (declares_tangent<Process>) {
      x = manifold_mean(w_.Wm, X, plus(model), minus(model));
    } else {
      x = weighted_mean(w_.Wm, X, plus(model), minus(model));
    }
    dX = deviations(X, x, minus(model));
  }

  /// The deviations Zᵢ ⊖ ẑ and χᵢ ⊟ x of one update.
  template <class Measurement, int M>
  void update_deviations(const Process& process, const Measurement& model,
                         const sigma_observation<N, M, points, scalar>& o, const state& x,
                         const vector<M, scalar>& zhat, matrix<M, points, scalar>& dZ,
                         matrix<K, points, scalar>& dX) const {
    dZ = deviations(o.Z, zhat, measurement_minus<M>(model));
    dX = deviations(o.chi, x, minus(process));
  }

 private:
  static auto plus(const Process& model) {
    return [&model](const state& x, const tangent& dx) { return boxplus(model, x, dx); };
  }
  static auto minus(const Process& model) {
    return [&model](const state& a, const state& b) { return boxminus(model, a, b); };
  }
  template <int M, class Measurement>
  static auto measurement_minus(const Measurement& model) {
    return [&model](const vector<M, scalar>& a, const vector<M, scalar>& b) {
      return vector<M, scalar>(residual(model, a, b));
    };
  }

  Scheme scheme_;
  weights_type w_;
};

}  // namespace kf::detail
