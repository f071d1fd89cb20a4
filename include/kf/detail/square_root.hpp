// SPDX-License-Identifier: MIT
// Square-root building blocks: a checked lower factor of a covariance (positive definite, or only
// semi-definite as process noise often is), and the triangularisation of a pre-array by Householder
// QR, the orthogonal transformation behind every square-root time and measurement update.
#pragma once

#include <optional>

#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky.hpp"
#include "kf/result.hpp"
#include "kf/types.hpp"

namespace kf::detail {

/// A lower-triangular L with L Lᵀ = A for a symmetric positive semi-definite A (a singular Q is
/// fine); nullopt when A is not symmetric PSD within rounding.
template <class Scalar, int N>
std::optional<matrix<N, N, Scalar>> psd_square_root(const matrix<N, N, Scalar>& A) {
  if (!finite(A) || !plausible_covariance(A)) return std::nullopt;
  matrix<N, N, Scalar> L;
  if (A.isDiagonal(Scalar(0))) {
    L = A.diagonal().cwiseSqrt().asDiagonal();
    return L;
  }
  if (!psd_cholesky(A, L)) return std::nullopt;
  return L;
}

/// The lower Cholesky factor of a symmetric positive definite A; nullopt if A is not SPD.
template <class Scalar, int N>
std::optional<matrix<N, N, Scalar>> cholesky_factor(const matrix<N, N, Scalar>& A) {
  if (!finite(A)) return std::nullopt;
  if (A.isDiagonal(Scalar(0))) {
    // A diagonal A (a measurement's R, most often) is symmetric and factors as L = √A: the
    // numbers the loops of cholesky_in_place give (every off-diagonal term is an exact zero),
    // without the loops.
    if (!(A.diagonal().array() > Scalar(0)).all()) return std::nullopt;
    return matrix<N, N, Scalar>(A.diagonal().cwiseSqrt().asDiagonal());
  }
  if (!plausible_covariance(A)) return std::nullopt;
  matrix<N, N, Scalar> L = A;
  if (!cholesky_in_place(L)) return std::nullopt;
  return L;
}

/// Whether a finite A is symmetric positive definite, as cholesky_factor would find, without
/// keeping the factor: the diagonal's signs for a diagonal A (a measurement's R, most often).
template <class Scalar, int N>
bool positive_definite_of_finite(const matrix<N, N, Scalar>& A) {
  if (A.isDiagonal(Scalar(0))) return (A.diagonal().array() > Scalar(0)).all();
  if (!plausible_covariance(A)) return false;
  matrix<N, N, Scalar> L = A;
  return cholesky_in_place(L);
}

/// Whether a new lower factor S may replace a square-root filter's: S finite, its diagonal positive
/// (P = S Sᵀ positive definite, not merely semi-definite), and P representable: P's diagonal, the
/// squared row norms of S, finite, and with it every entry of P (|Pᵢⱼ| ≤ √(Pᵢᵢ Pⱼⱼ)). A finite S
/// alone is not enough: S ≈ 1e160 is finite, S Sᵀ is not. `singular` is the status a zero pivot
/// gets (the caller's name for it).
template <class Scalar, int N>
status factor_status(const matrix<N, N, Scalar>& S, status singular) {
  if (!finite(S) || !finite(S.rowwise().squaredNorm())) return status::non_finite_model;
  if (!(S.diagonal().array() > Scalar(0)).all()) return singular;
  return status::accepted;
}

/// Given a pre-array A (Rows × Cols, Rows ≥ Cols), the lower-triangular T (Cols × Cols) with
/// T Tᵀ = Aᵀ A and a non-negative diagonal (see householder_lower_factor).
template <class Scalar, int Rows, int Cols>
matrix<Cols, Cols, Scalar> lower_triangularize(const matrix<Rows, Cols, Scalar>& A) {
  return householder_lower_factor(A);
}

/// The lower-triangular T (Cols × Cols) with T Tᵀ = Dᵀ D + L Lᵀ and a non-negative diagonal, for
/// a lower-triangular L: lower_triangularize of [D; Lᵀ], using the triangle (see
/// householder_lower_factor_with_triangle).
template <class Scalar, int Rows, int Cols>
matrix<Cols, Cols, Scalar> lower_triangularize_with_factor(const matrix<Rows, Cols, Scalar>& D,
                                                           const matrix<Cols, Cols, Scalar>& L) {
  return householder_lower_factor_with_triangle(D, L);
}

}  // namespace kf::detail
