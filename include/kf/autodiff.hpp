// SPDX-License-Identifier: MIT
// Exact Jacobians by forward-mode automatic differentiation: seed x with unit gradients, call the
// function once on kf::dual numbers, read the value and the Jacobian off the result. This is how
// the EKF linearises a model whose f or h is a template over its scalar.
#pragma once

#include <type_traits>
#include <utility>

#include "kf/dual.hpp"
#include "kf/types.hpp"

namespace kf {

/// f(x) and its Jacobian ∂f/∂x (M × N) at one point.
template <int M, int N, class Scalar>
struct jacobian_result {
  vector<M, Scalar> value;  ///< f(x)
  matrix<M, N, Scalar> J;   ///< ∂f/∂x at x
};

namespace detail {
/// R is a fixed-size column vector (or expression) whose scalar is D.
template <class R, class D>
constexpr bool is_fixed_column_of() {
  using T = std::remove_cvref_t<R>;
  constexpr bool is_eigen = requires {
    typename T::Scalar;
    T::RowsAtCompileTime;
    T::ColsAtCompileTime;
  };
  if constexpr (is_eigen)
    return std::is_same_v<typename T::Scalar, D> && T::RowsAtCompileTime > 0 &&
           T::ColsAtCompileTime == 1;
  else
    return false;
}
template <class R, class D>
concept fixed_column_of = is_fixed_column_of<R, D>();

/// x with each component i seeded as a dual of unit gradient eᵢ.
template <int N, class Scalar>
vector<N, dual<Scalar, N>> seed(const vector<N, Scalar>& x) {
  vector<N, dual<Scalar, N>> xd;  // duals start at zero with a zero gradient
  for (int i = 0; i < N; ++i) {
    xd[i].value() = x[i];
    xd[i].gradient()[i] = Scalar(1);
  }
  return xd;
}
}  // namespace detail

/// The value and Jacobian of `fn` at x. fn is called once, with a
/// `const kf::vector<N, kf::dual<Scalar, N>>&`, and must return a fixed-size column vector of
/// `kf::dual<Scalar, N>` (a kf::vector<M, T> for its template parameter T); M is deduced from it.
template <class Fn, int N, class Scalar>
auto jacobian(const Fn& fn, const vector<N, Scalar>& x) {
  using D = dual<Scalar, N>;
  using arg = const vector<N, D>&;
  static_assert(std::is_invocable_v<const Fn&, arg>,
                "kf::jacobian(fn, x): fn must be callable with a const kf::vector<N, "
                "kf::dual<Scalar, N>>&; write it as a template over the scalar T");
  if constexpr (std::is_invocable_v<const Fn&, arg>) {
    using R = std::invoke_result_t<const Fn&, arg>;
    static_assert(detail::fixed_column_of<R, D>,
                  "kf::jacobian(fn, x): fn must return a fixed-size column vector of "
                  "kf::dual<Scalar, N> (kf::vector<M, T> with T the dual it was called with)");
    if constexpr (detail::fixed_column_of<R, D>) {
      constexpr int M = std::remove_cvref_t<R>::RowsAtCompileTime;
      const vector<N, D> xd = detail::seed(x);
      const vector<M, D> y = fn(xd);
      jacobian_result<M, N, Scalar> out;
      for (int i = 0; i < M; ++i) {
        out.value[i] = y[i].value();
        out.J.row(i) = y[i].gradient().transpose();
      }
      return out;
    } else {
      return jacobian_result<1, N, Scalar>{};  // unreachable: keeps the one message above alone
    }
  } else {
    return jacobian_result<1, N, Scalar>{};
  }
}

/// f(x) and f'(x) of a scalar function written as a template over its scalar.
template <class Scalar>
struct derivative_result {
  Scalar value;       ///< f(x)
  Scalar derivative;  ///< f'(x)
};

/// The value and derivative of a scalar function `fn` at x (fn called once with a dual<Scalar, 1>).
template <class Fn, class Scalar>
requires std::is_floating_point_v<Scalar> derivative_result<Scalar> derivative(const Fn& fn,
                                                                               Scalar x) {
  using D = dual<Scalar, 1>;
  static_assert(
      std::is_same_v<std::remove_cvref_t<std::invoke_result_t<const Fn&, const D&>>, D>,
      "kf::derivative(fn, x): fn must map a kf::dual<Scalar, 1> to a kf::dual<Scalar, 1>");
  const D y = fn(D(x, vector<1, Scalar>::Ones()));
  return {y.value(), y.gradient()[0]};
}

/// The value and gradient of a scalar function of a vector (fn called once with duals).
template <int N, class Scalar>
struct gradient_result {
  Scalar value;                ///< f(x)
  vector<N, Scalar> gradient;  ///< ∇f(x), the N partial derivatives
};

/// The value and gradient of a scalar function `fn` at x: fn is called once, with a
/// `const kf::vector<N, kf::dual<Scalar, N>>&`, and must return one `kf::dual<Scalar, N>`.
template <class Fn, int N, class Scalar>
gradient_result<N, Scalar> gradient(const Fn& fn, const vector<N, Scalar>& x) {
  using D = dual<Scalar, N>;
  static_assert(
      std::is_same_v<std::remove_cvref_t<std::invoke_result_t<const Fn&, const vector<N, D>&>>, D>,
      "kf::gradient(fn, x): fn must map a kf::vector<N, kf::dual<Scalar, N>> to one "
      "kf::dual<Scalar, N>");
  const vector<N, D> xd = detail::seed(x);
  const D y = fn(xd);
  return {y.value(), y.gradient()};
}

}  // namespace kf
