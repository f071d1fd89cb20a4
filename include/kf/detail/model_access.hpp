// SPDX-License-Identifier: MIT
// One way for every filter to call a model: with or without an input, with its own Jacobian or
// by automatic differentiation, with its own ⊞/⊖/residual or the vector ones. Keeping the
// dispatch here is what lets a model be a plain struct with only the members it needs.
#pragma once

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

/// Q(x, dt) or Q(x, u, dt).
template <class Process>
matrix<state_dim<Process>, state_dim<Process>, scalar_of<state_of<Process>>> call_Q(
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
  matrix<state_dim<Process>, state_dim<Process>, scalar_of<state_of<Process>>> F;
};

/// The model's own F when it has one, forward-mode automatic differentiation of a template f
/// otherwise (one evaluation of f over dual numbers gives f(x) and F together).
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
  } else {
    const auto r = kf::jacobian([&](const auto& xd) { return call_f(m, xd, u, dt); }, x);
    return {r.value, r.J};
  }
}

/// f(x), F and Q of one step: the model's joint `linearize` when it has one, otherwise f and F
/// by linearize_f and Q by call_Q.
template <class Process>
transition<state_dim<Process>, scalar_of<state_of<Process>>> linearize_step(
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

/// h(x) and its Jacobian H.
template <class Measurement>
struct linearized_observation {
  measurement_of<Measurement> zhat;
  matrix<measurement_dim<Measurement>, state_dim<Measurement>, scalar_of<state_of<Measurement>>> H;
};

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
                          const state_of<Process>& dx) {
  if constexpr (has_manifold_operations<Process>) {
    return m.boxplus(x, dx);
  } else {
    return x + dx;
  }
}

template <class Process>
state_of<Process> boxminus(const Process& m, const state_of<Process>& a,
                           const state_of<Process>& b) {
  if constexpr (has_manifold_operations<Process>) {
    return m.boxminus(a, b);
  } else {
    return a - b;
  }
}

}  // namespace kf::detail
