// SPDX-License-Identifier: MIT
// kf::selection<i, j, ...>: a measurement Jacobian that selects state components. Navigation
// measurements very often read components of the state as they are (a GNSS fix: position and
// velocity; a speed log aligned with an axis; a barometer: height), so H is a row selection of the
// identity, and H P, H P Hᵀ and P Hᵀ are gathers of P's rows and columns rather than products. A
// measurement model says so by returning a selection from H:
//
//   struct gnss_fix {
//     using state = kf::vector<13>;
//     using measurement = kf::vector<5>;
//     measurement h(const state& x) const { return x.head<5>(); }
//     kf::selection<0, 1, 2, 3, 4> H(const state&) const { return {}; }
//     kf::matrix<5, 5> R(const state&) const { return ...; }
//   };
//
// The EKF then forms P Hᵀ and H P Hᵀ by gathers (bitwise the dense product's result: the other
// terms are exact zeros). Everything else that needs H as a matrix (the SR-EKF's array, the
// observability and error-budget tools) gets the dense form, dense_jacobian below. The indices
// are H's columns: the filter's error coordinates, the tangent on a manifold.
#pragma once

#include <algorithm>
#include <array>
#include <cstddef>
#include <type_traits>

#include "kf/detail/products.hpp"
#include "kf/types.hpp"

namespace kf {

/// H as a selection: row r is the unit row of component index[r] (docs/writing-a-model.md).
template <int... I>
struct selection {
  static_assert(sizeof...(I) > 0, "kf::selection needs at least one index");
  static_assert(((I >= 0) && ...), "kf::selection: every index must be >= 0");

  static constexpr int rows = static_cast<int>(sizeof...(I));  ///< M, the measurement's size
  static constexpr std::array<int, sizeof...(I)> index{I...};  ///< the selected components
  static constexpr int max_index = std::max({I...});           ///< the largest index

  /// The matrix it stands for, with K columns.
  template <int K, class Scalar = double>
  static matrix<rows, K, Scalar> dense() {
    static_assert(max_index < K, "kf::selection: an index is not below the state's size");
    matrix<rows, K, Scalar> H = matrix<rows, K, Scalar>::Zero();
    for (int r = 0; r < rows; ++r) H(r, index[static_cast<std::size_t>(r)]) = Scalar(1);
    return H;
  }
};

/// True for a kf::selection.
template <class T>
inline constexpr bool is_selection = false;
/// True for a kf::selection (the specialisation for one).
template <int... I>
inline constexpr bool is_selection<selection<I...>> = true;

/// T is a kf::selection of Rows indices, each below K.
template <class T, int Rows, int K>
concept selection_of = is_selection<std::remove_cvref_t<T>> &&
                       std::remove_cvref_t<T>::rows == Rows&& std::remove_cvref_t<T>::max_index < K;

namespace detail {

/// H as a matrix of K columns: the matrix itself, or a selection's dense form.
template <int K, class Scalar, class Jacobian>
decltype(auto) dense_jacobian(const Jacobian& H) {
  if constexpr (is_selection<Jacobian>) {
    return Jacobian::template dense<K, Scalar>();
  } else {
    return (H);  // a reference to the caller's matrix, no copy
  }
}

/// P Hᵀ for a symmetric N × N P: the columns index[r] of P for a selection, the product
/// otherwise.
template <int M, int N, class Scalar, class Jacobian>
matrix<N, M, Scalar> times_transpose(const matrix<N, N, Scalar>& P, const Jacobian& H) {
  if constexpr (is_selection<Jacobian>) {
    (void)H;
    matrix<N, M, Scalar> PHt;
    for (int r = 0; r < M; ++r) PHt.col(r) = P.col(Jacobian::index[static_cast<std::size_t>(r)]);
    return PHt;
  } else {
    return product(P, matrix<N, M, Scalar>(H.transpose()));
  }
}

/// H B for B with N rows: the rows index[r] of B for a selection, the product otherwise.
template <int M, class Jacobian, class Scalar, int N, int C>
matrix<M, C, Scalar> left_multiply(const Jacobian& H, const matrix<N, C, Scalar>& B) {
  if constexpr (is_selection<Jacobian>) {
    (void)H;
    matrix<M, C, Scalar> HB;
    for (int r = 0; r < M; ++r) HB.row(r) = B.row(Jacobian::index[static_cast<std::size_t>(r)]);
    return HB;
  } else {
    return H * B;
  }
}

}  // namespace detail
}  // namespace kf
