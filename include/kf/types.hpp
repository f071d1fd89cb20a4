// SPDX-License-Identifier: MIT
// Fixed-size vector and matrix aliases and the small vocabulary shared by every kf header.
// Every size is known at compile time, so a filter step never touches the heap and a wrong shape
// is a compile error, not a run-time surprise.
#pragma once

#include <Eigen/Core>
#include <type_traits>

namespace kf {

/// A column vector of N scalars (N fixed at compile time).
template <int N, class Scalar = double>
using vector = Eigen::Matrix<Scalar, N, 1>;

/// A Rows × Cols matrix (both fixed at compile time).
template <int Rows, int Cols, class Scalar = double>
using matrix = Eigen::Matrix<Scalar, Rows, Cols>;

/// One linearised step of a process model: the propagated state f(x), its Jacobian F and the
/// process noise Q. A model may return all three from one `linearize` member when they share
/// work (an INS: the attitude's sines and cosines); the filters then call it instead of f, F, Q.
/// On a manifold the state has N numbers and its error K (the model's tangent): F and Q are K × K.
template <int N, class Scalar = double, int K = N>
struct transition {
  vector<N, Scalar> x;     ///< f(x), the propagated state
  matrix<K, K, Scalar> F;  ///< ∂f/∂x; on a manifold ∂[f(x ⊞ δ) ⊟ f(x)]/∂δ at δ = 0
  matrix<K, K, Scalar> Q;  ///< the process noise covariance over the step
};

/// The input type of a process model that declares none: `predict(dt)` then takes no input.
struct no_input {};

namespace detail {
/// The place of a member that a configuration does not have (with [[no_unique_address]]).
struct absent {};

template <class T>
struct is_fixed_vector : std::false_type {};
template <class Scalar, int N, int Options, int MaxRows, int MaxCols>
struct is_fixed_vector<Eigen::Matrix<Scalar, N, 1, Options, MaxRows, MaxCols>>
    : std::bool_constant<(N > 0)> {};
}  // namespace detail

/// True for `kf::vector<N, Scalar>` with N fixed and positive.
template <class T>
concept fixed_vector = detail::is_fixed_vector<std::remove_cvref_t<T>>::value;

/// The number of components of a fixed-size vector type.
template <fixed_vector V>
inline constexpr int dim = std::remove_cvref_t<V>::RowsAtCompileTime;

/// The scalar of a fixed-size vector type.
template <fixed_vector V>
using scalar_of = typename std::remove_cvref_t<V>::Scalar;

}  // namespace kf
