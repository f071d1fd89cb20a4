// SPDX-License-Identifier: MIT
// One way for every filter to call a model: with or without an input, with its own Jacobian or
// by automatic differentiation, with its own ⊞/⊖/residual or the vector ones. Keeping the
// dispatch here is what lets a model be a plain struct with only the members it needs.
#pragma once

#include <type_traits>
#include <utility>

#include "kf/autodiff.hpp"
#include "kf/concepts.hpp"

namespace kf::detail {

/// f(x, dt) or f(x, u, dt), as the model declares.
template <class Process, class X>
auto call_f(const Process& m, const X& x, const input_of<Process>& u,
            scalar_of<state_of<Process>> dt) {
  if constexpr (declares_input<Process>) {
    return m.f(x, u, dt);
  } else {
    (void)u;
    return m.f(x, dt);
  }
}

/// f_batch(X, dt) or f_batch(X, u, dt): f at every column of X (has_batched_transition).
template <class Process, int Points>
matrix<state_dim<Process>, Points, scalar_of<state_of<Process>>> call_f_batch(
    const Process& m, const matrix<state_dim<Process>, Points, scalar_of<state_of<Process>>>& X,
    const input_of<Process>& u, scalar_of<state_of<Process>> dt) {
  if constexpr (declares_input<Process>) {
    return m.f_batch(X, u, dt);
  } else {
    (void)u;
    return m.f_batch(X, dt);
  }
}

/// Q(x, dt) or Q(x, u, dt).
template <class Process>
matrix<tangent_dim<Process>, tangent_dim<Process>, scalar_of<state_of<Process>>> call_Q(
    const Process& m, const state_of<Process>& x, const input_of<Process>& u,
    scalar_of<state_of<Process>> dt) {
  if constexpr (declares_input<Process>) {
    return m.Q(x, u, dt);
  } else {
    (void)u;
    return m.Q(x, dt);
  }
}

/// f(x) and its Jacobian F, evaluated together.
template <class Process>
struct linearized_transition {
  state_of<Process> fx;
  matrix<tangent_dim<Process>, tangent_dim<Process>, scalar_of<state_of<Process>>> F;
};

/// The point x ⊞ δ over dual numbers, δ seeded with unit gradients at 0 (one derivative per
/// tangent direction): the argument through which automatic differentiation on a manifold sees
/// a function of the error δ instead of the stored x.
template <class Process>
vector<state_dim<Process>, tangent_dual<Process>> seed_on_manifold(const Process& m,
                                                                   const state_of<Process>& x) {
  using D = tangent_dual<Process>;
  const vector<tangent_dim<Process>, D> delta =
      seed(vector<tangent_dim<Process>, scalar_of<state_of<Process>>>::Zero().eval());
  return m.boxplus(vector<state_dim<Process>, D>(x.template cast<D>()), delta);
}

/// The gradients of a vector of duals, as the rows of a Jacobian.
template <int R, class D, int K, class Scalar>
void gradients_of(const vector<R, D>& y, matrix<R, K, Scalar>& J) {
  for (int i = 0; i < R; ++i) J.row(i) = y[i].gradient().transpose();
}

/// The values of a vector of duals.
template <int R, class D, class Scalar>
void values_of(const vector<R, D>& y, vector<R, Scalar>& value) {
  for (int i = 0; i < R; ++i) value[i] = y[i].value();
}

/// The model's own F when it has one, forward-mode automatic differentiation of a template f
/// otherwise (one evaluation of f over dual numbers gives f(x) and F together). On a manifold
/// the duals differentiate the error: F = ∂[f(x ⊞ δ) ⊟ f(x)]/∂δ at δ = 0, with one evaluation of
/// f at x ⊞ δ whose value is f(x).
template <class Process>
linearized_transition<Process> linearize_f(const Process& m, const state_of<Process>& x,
                                           const input_of<Process>& u,
                                           scalar_of<state_of<Process>> dt) {
  if constexpr (has_transition_jacobian<Process>) {
    if constexpr (declares_input<Process>) {
      return {m.f(x, u, dt), m.F(x, u, dt)};
    } else {
      (void)u;
      return {m.f(x, dt), m.F(x, dt)};
    }
  } else if constexpr (declares_tangent<Process>) {
    using D = tangent_dual<Process>;
    constexpr int N = state_dim<Process>, K = tangent_dim<Process>;
    const vector<N, D> y = call_f(m, seed_on_manifold(m, x), u, dt);
    linearized_transition<Process> out;
    values_of(y, out.fx);
    gradients_of(vector<K, D>(m.boxminus(y, vector<N, D>(out.fx.template cast<D>()))), out.F);
    return out;
  } else {
    const auto r = kf::jacobian([&](const auto& xd) { return call_f(m, xd, u, dt); }, x);
    return {r.value, r.J};
  }
}

/// f(x), F and Q of one step: the model's joint `linearize` when it has one, otherwise f and F
/// by linearize_f and Q by call_Q.
template <class Process>
transition<state_dim<Process>, scalar_of<state_of<Process>>, tangent_dim<Process>> linearize_step(
    const Process& m, const state_of<Process>& x, const input_of<Process>& u,
    scalar_of<state_of<Process>> dt) {
  if constexpr (has_joint_linearization<Process>) {
    if constexpr (declares_input<Process>) {
      return m.linearize(x, u, dt);
    } else {
      (void)u;
      return m.linearize(x, dt);
    }
  } else {
    auto [fx, F] = linearize_f(m, x, u, dt);
    return {fx, F, call_Q(m, x, u, dt)};
  }
}

/// The type of H in a linearised observation: the model's selection when it declares one,
/// an M × K matrix otherwise.
template <class Measurement, int K>
struct observation_jacobian {
  using type = matrix<measurement_dim<Measurement>, K, scalar_of<state_of<Measurement>>>;
};
template <class Measurement, int K>
requires has_selection_jacobian<Measurement, K>
struct observation_jacobian<Measurement, K> {
  using type = std::remove_cvref_t<decltype(std::declval<const Measurement&>().H(
      std::declval<const state_of<Measurement>&>()))>;
};

/// h(x) and its Jacobian H (M × K, K the filter's error dimension), or the selection H is.
template <class Measurement, int K = state_dim<Measurement>>
struct linearized_observation {
  measurement_of<Measurement> zhat;
  typename observation_jacobian<Measurement, K>::type H;
};

/// h and H at x in a vector space: the model's H, or automatic differentiation of h.
template <class Measurement>
linearized_observation<Measurement> linearize_h(const Measurement& m,
                                                const state_of<Measurement>& x) {
  if constexpr (has_observation_jacobian<Measurement>) {
    return {m.h(x), m.H(x)};
  } else {
    const auto r = kf::jacobian([&](const auto& xd) { return m.h(xd); }, x);
    return {r.value, r.J};
  }
}

/// h and H at x for a filter over `process`: on a manifold the model's H (M × K), or automatic
/// differentiation of h through x ⊞ δ (H = ∂h(x ⊞ δ)/∂δ at δ = 0); otherwise as above.
template <class Process, class Measurement>
linearized_observation<Measurement, tangent_dim<Process>> linearize_h(
    const Process& process, const Measurement& m, const state_of<Measurement>& x) {
  if constexpr (!declares_tangent<Process>) {
    (void)process;
    return linearize_h(m, x);
  } else if constexpr (has_observation_jacobian<Measurement, tangent_dim<Process>>) {
    (void)process;
    return {m.h(x), m.H(x)};
  } else {
    linearized_observation<Measurement, tangent_dim<Process>> out;
    const auto z = m.h(seed_on_manifold(process, x));
    values_of(z, out.zhat);
    gradients_of(z, out.H);
    return out;
  }
}

/// z ⊖ ẑ: the model's residual (angle wrapping) or z − ẑ.
template <class Measurement>
measurement_of<Measurement> residual(const Measurement& m, const measurement_of<Measurement>& z,
                                     const measurement_of<Measurement>& zhat) {
  if constexpr (has_residual<Measurement>) {
    return m.residual(z, zhat);
  } else {
    return z - zhat;
  }
}

/// x ⊞ dx and a ⊟ b: the process model's manifold operations, or + and −.
template <class Process>
state_of<Process> boxplus(const Process& m, const state_of<Process>& x,
                          const tangent_of<Process>& dx) {
  if constexpr (has_manifold_operations<Process>) {
    return m.boxplus(x, dx);
  } else {
    return x + dx;
  }
}

template <class Process>
tangent_of<Process> boxminus(const Process& m, const state_of<Process>& a,
                             const state_of<Process>& b) {
  if constexpr (has_manifold_operations<Process>) {
    return m.boxminus(a, b);
  } else {
    return a - b;
  }
}

}  // namespace kf::detail
