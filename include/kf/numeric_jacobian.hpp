// SPDX-License-Identifier: MIT
// Jacobians by central differences, for models whose f or h cannot be written as a template over
// the scalar (legacy code, a lookup table, a library call). Opt-in only, through
// `kf::with_numeric_jacobians{model}`: kf never differentiates numerically behind a user's back.
#pragma once

#include <algorithm>
#include <cmath>
#include <concepts>
#include <limits>
#include <type_traits>
#include <utility>

#include "kf/autodiff.hpp"
#include "kf/concepts.hpp"
#include "kf/types.hpp"

namespace kf {

namespace detail {

/// The central-difference step for a component of value v: h = ∛ε · max(1, |v|) balances the
/// O(h²) truncation error against the O(ε/h) rounding error (both ≈ ε^(2/3)). It is then rounded
/// to h = (v + h) − v, a step the arithmetic represents exactly, so the point evaluated is the
/// point intended.
template <class Scalar>
Scalar central_step(Scalar v) {
  using std::abs, std::cbrt;
  const Scalar h = cbrt(std::numeric_limits<Scalar>::epsilon()) * std::max(Scalar(1), abs(v));
  const Scalar shifted = v + h;
  return shifted - v;
}

/// The M × N central-difference Jacobian of fn at x in a vector space: column i is
/// (fn(x + hᵢeᵢ) − fn(x − hᵢeᵢ)) / (x⁺ᵢ − x⁻ᵢ), divided by the distance between the points that
/// were actually evaluated. 2N calls of fn.
template <int M, class Fn, int N, class Scalar>
matrix<M, N, Scalar> central_differences(const Fn& fn, const vector<N, Scalar>& x) {
  matrix<M, N, Scalar> J;
  vector<N, Scalar> xp = x;
  vector<N, Scalar> xm = x;
  for (int i = 0; i < N; ++i) {
    const Scalar h = central_step(x[i]);
    xp[i] = x[i] + h;
    xm[i] = x[i] - h;
    const vector<M, Scalar> fp = fn(std::as_const(xp));
    const vector<M, Scalar> fm = fn(std::as_const(xm));
    J.col(i) = (fp - fm) / (xp[i] - xm[i]);
    xp[i] = x[i];
    xm[i] = x[i];
  }
  return J;
}

/// The same on a manifold: perturb by x ⊞ (±hᵢeᵢ) and compare outputs in the tangent space at
/// y₀ = fn(x): column i is ((y⁺ ⊟ y₀) − (y⁻ ⊟ y₀)) / 2hᵢ. This is the error-state Jacobian the
/// filters use when a model defines ⊞/⊟ (angles that wrap would otherwise give a 2π/2h column).
/// 2N + 1 calls of fn.
template <int M, class Fn, int N, class Scalar, class Plus, class Minus>
matrix<M, N, Scalar> central_differences_on_manifold(const Fn& fn, const vector<N, Scalar>& x,
                                                     const Plus& plus, const Minus& minus) {
  matrix<M, N, Scalar> J;
  const vector<M, Scalar> y0 = fn(x);
  vector<N, Scalar> d = vector<N, Scalar>::Zero();
  for (int i = 0; i < N; ++i) {
    const Scalar h = central_step(x[i]);
    d[i] = h;
    const vector<N, Scalar> xp = plus(x, std::as_const(d));
    d[i] = -h;
    const vector<N, Scalar> xm = plus(x, std::as_const(d));
    d[i] = Scalar(0);
    const vector<M, Scalar> yp = fn(xp);
    const vector<M, Scalar> ym = fn(xm);
    J.col(i) = (minus(yp, y0) - minus(ym, y0)) / (Scalar(2) * h);
  }
  return J;
}

/// Which F the adapter adds: F(x, dt) or F(x, u, dt), following the model's f.
template <class Model>
concept transition_without_input = !declares_input<Model> && has_transition<Model>;
template <class Model>
concept transition_with_input = declares_input<Model> && has_transition<Model>;

/// The model's type members, forwarded by the adapter only where the model has them.
template <class Model>
struct forwarded_state {};
template <declares_state Model>
struct forwarded_state<Model> {
  using state = typename Model::state;
};
template <class Model>
struct forwarded_measurement {};
template <declares_measurement Model>
struct forwarded_measurement<Model> {
  using measurement = typename Model::measurement;
};
template <class Model>
struct forwarded_input {};
template <declares_input Model>
struct forwarded_input<Model> {
  using input = typename Model::input;
};

}  // namespace detail

/// The M × N Jacobian of fn at x by central differences (2N calls of fn with a
/// `const kf::vector<N, Scalar>&`; fn returns a fixed-size column vector, M deduced from it).
/// Accurate to about ε^(2/3) relative (≈ 4e-11 for double) for smooth fn of moderate curvature.
template <class Fn, int N, class Scalar>
auto numeric_jacobian(const Fn& fn, const vector<N, Scalar>& x) {
  using arg = const vector<N, Scalar>&;
  static_assert(std::is_invocable_v<const Fn&, arg>,
                "kf::numeric_jacobian(fn, x): fn must be callable with a const kf::vector<N, "
                "Scalar>& of the same Scalar as x");
  if constexpr (std::is_invocable_v<const Fn&, arg>) {
    using R = std::invoke_result_t<const Fn&, arg>;
    static_assert(detail::fixed_column_of<R, Scalar>,
                  "kf::numeric_jacobian(fn, x): fn must return a fixed-size column vector of the "
                  "same Scalar as x");
    if constexpr (detail::fixed_column_of<R, Scalar>) {
      return detail::central_differences<std::remove_cvref_t<R>::RowsAtCompileTime>(fn, x);
    } else {
      return matrix<1, N, Scalar>{};  // unreachable: keeps the one message above alone
    }
  } else {
    return matrix<1, N, Scalar>{};
  }
}

/// Wraps a process or measurement model and adds the Jacobians it lacks, by central differences:
/// `F(x, dt)` (or `F(x, u, dt)` when the model declares an input) of f, and `H(x)` of h.
/// Everything else the model has — state, measurement, input, f, Q, h, R, residual, boxplus,
/// boxminus — is forwarded unchanged, and only if present. When the model defines ⊞/⊟ (process)
/// or residual (measurement), the differences are taken with them.
///
///     kf::with_numeric_jacobians radar{legacy_radar_model{}};
///     ekf.update(radar, z);
///
/// The wrapped model stays reachable as `.model`. If the model also has an analytic F or H, the
/// numeric one replaces it (that is what wrapping asks for).
template <class Model>
struct with_numeric_jacobians : detail::forwarded_state<Model>,
                                detail::forwarded_measurement<Model>,
                                detail::forwarded_input<Model> {
  static_assert(declares_state<Model>,
                "kf::with_numeric_jacobians<Model>: Model must declare `using state = "
                "kf::vector<N>;` (a process or a measurement model)");

 private:
  using x_type = state_of<Model>;
  using scalar = scalar_of<x_type>;
  static constexpr int n = dim<x_type>;

 public:
  Model model;  ///< the wrapped model

  /// Wraps a default-constructed Model.
  with_numeric_jacobians() requires std::default_initializable<Model>
  = default;
  ///@{

  /// Wraps a copy of m, or m itself moved.
  explicit with_numeric_jacobians(const Model& m) : model(m) {}
  explicit with_numeric_jacobians(Model&& m) : model(std::move(m)) {}
  ///@}

  // -------------------------------------------------------------------------------------------
  /// \name Forwarded members
  /// Perfect forwarding keeps the model's own overload set (a template f still accepts duals),
  /// and each exists only when the call is valid on the model.
  ///@{

  /// The model's member of that name, called with the same arguments.
  template <class... A>
  requires requires(const Model& m, A&&... a) { m.f(std::forward<A>(a)...); }
  decltype(auto) f(A&&... a) const { return model.f(std::forward<A>(a)...); }
  template <class... A>
  requires requires(const Model& m, A&&... a) { m.Q(std::forward<A>(a)...); }
  decltype(auto) Q(A&&... a) const { return model.Q(std::forward<A>(a)...); }
  template <class... A>
  requires requires(const Model& m, A&&... a) { m.h(std::forward<A>(a)...); }
  decltype(auto) h(A&&... a) const { return model.h(std::forward<A>(a)...); }
  template <class... A>
  requires requires(const Model& m, A&&... a) { m.R(std::forward<A>(a)...); }
  decltype(auto) R(A&&... a) const { return model.R(std::forward<A>(a)...); }
  template <class... A>
  requires requires(const Model& m, A&&... a) { m.residual(std::forward<A>(a)...); }
  decltype(auto) residual(A&&... a) const { return model.residual(std::forward<A>(a)...); }
  template <class... A>
  requires requires(const Model& m, A&&... a) { m.boxplus(std::forward<A>(a)...); }
  decltype(auto) boxplus(A&&... a) const { return model.boxplus(std::forward<A>(a)...); }
  template <class... A>
  requires requires(const Model& m, A&&... a) { m.boxminus(std::forward<A>(a)...); }
  decltype(auto) boxminus(A&&... a) const { return model.boxminus(std::forward<A>(a)...); }
  ///@}

  // -------------------------------------------------------------------------------------------
  // Added Jacobians.

  /// ∂f/∂x at (x, dt) by central differences (2N calls of f; 2N + 1 with ⊞/⊟).
  matrix<n, n, scalar> F(const x_type& x,
                         scalar dt) const requires detail::transition_without_input<Model> {
    return jacobian_of([&](const x_type& xi) { return model.f(xi, dt); }, x);
  }
  /// ∂f/∂x at (x, u, dt) by central differences; u is held fixed.
  matrix<n, n, scalar> F(const x_type& x, const input_of<Model>& u,
                         scalar dt) const requires detail::transition_with_input<Model> {
    return jacobian_of([&](const x_type& xi) { return model.f(xi, u, dt); }, x);
  }

  /// ∂h/∂x at x by central differences (2N calls of h; output differences by the model's
  /// residual when it has one, so an angle measurement that wraps does not spoil a column).
  /// (The return type, kf::matrix<M, N>, is deduced: spelling it would name the measurement type
  /// of process models too.)
  auto H(const x_type& x) const requires has_observation<Model> {
    using z_type = measurement_of<Model>;
    const auto hx = [&](const x_type& xi) -> z_type { return model.h(xi); };
    constexpr int m = measurement_dim<Model>;
    if constexpr (has_residual<Model> || has_manifold_operations<Model>) {
      const auto plus = [&](const x_type& a, const x_type& d) -> x_type {
        if constexpr (has_manifold_operations<Model>)
          return model.boxplus(a, d);
        else
          return a + d;
      };
      const auto minus = [&](const z_type& a, const z_type& b) -> z_type {
        if constexpr (has_residual<Model>)
          return model.residual(a, b);
        else
          return a - b;
      };
      return detail::central_differences_on_manifold<m>(hx, x, plus, minus);
    } else {
      return detail::central_differences<m>(hx, x);
    }
  }

 private:
  template <class Fn>
  matrix<n, n, scalar> jacobian_of(const Fn& fx, const x_type& x) const {
    const auto fn = [&](const x_type& xi) -> x_type { return fx(xi); };
    if constexpr (has_manifold_operations<Model>) {
      return detail::central_differences_on_manifold<n>(
          fn, x, [&](const x_type& a, const x_type& d) -> x_type { return model.boxplus(a, d); },
          [&](const x_type& a, const x_type& b) -> x_type { return model.boxminus(a, b); });
    } else {
      return detail::central_differences<n>(fn, x);
    }
  }
};

/// Deduces the model's type: `kf::with_numeric_jacobians wrapped{model};`.
template <class Model>
with_numeric_jacobians(Model) -> with_numeric_jacobians<Model>;

}  // namespace kf
