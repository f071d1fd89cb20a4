// SPDX-License-Identifier: MIT
// Small fixed-size Cholesky factorisation, triangular solves and Householder triangularisation,
// written as plain loops. For the sizes of a filter (2 to ~30) they are as fast as Eigen's
// blocked kernels or faster, never allocate, and cost a fraction of the compile time: Eigen
// instantiates its LLT, triangular-solver unrollers and blocked Householder code anew for every
// matrix shape, and a filter meets many shapes.
#pragma once

#include <algorithm>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>

#include "kf/types.hpp"

namespace kf::detail {

/// A = L Lᵀ in place, and inv_pivot = 1/Lⱼⱼ: on success the lower triangle holds L (positive
/// diagonal) and the strict upper triangle is zeroed. Returns false as soon as a pivot is not
/// positive and finite; A is then partly overwritten, so callers factor a copy.
template <class Scalar, int N>
bool cholesky_in_place(matrix<N, N, Scalar>& A, vector<N, Scalar>& inv_pivot) {
  for (int j = 0; j < N; ++j) {
    Scalar d = A(j, j);
    for (int k = 0; k < j; ++k) d -= A(j, k) * A(j, k);
    if (!(d > Scalar(0)) || !std::isfinite(d)) return false;
    const Scalar ljj = std::sqrt(d);
    const Scalar inv_ljj = Scalar(1) / ljj;  // one division per column, not one per entry
    inv_pivot[j] = inv_ljj;
    A(j, j) = ljj;
    for (int i = j + 1; i < N; ++i) {
      Scalar s = A(i, j);
      for (int k = 0; k < j; ++k) s -= A(i, k) * A(j, k);
      A(i, j) = s * inv_ljj;
    }
    for (int i = 0; i < j; ++i) A(i, j) = Scalar(0);
  }
  return true;
}

/// A = L Lᵀ in place (the same, without the reciprocal pivots).
template <class Scalar, int N>
bool cholesky_in_place(matrix<N, N, Scalar>& A) {
  vector<N, Scalar> inv_pivot;
  return cholesky_in_place(A, inv_pivot);
}

/// L⁻¹ B in place, L lower triangular with a non-zero diagonal (forward substitution).
template <class Scalar, int N, int C>
void forward_substitute(const matrix<N, N, Scalar>& L, matrix<N, C, Scalar>& B) {
  for (int c = 0; c < C; ++c)
    for (int i = 0; i < N; ++i) {
      Scalar s = B(i, c);
      for (int k = 0; k < i; ++k) s -= L(i, k) * B(k, c);
      B(i, c) = s / L(i, i);
    }
}

/// L⁻ᵀ B in place (back substitution with the transpose of a lower-triangular L).
template <class Scalar, int N, int C>
void back_substitute_transposed(const matrix<N, N, Scalar>& L, matrix<N, C, Scalar>& B) {
  for (int c = 0; c < C; ++c)
    for (int i = N - 1; i >= 0; --i) {
      Scalar s = B(i, c);
      for (int k = i + 1; k < N; ++k) s -= L(k, i) * B(k, c);
      B(i, c) = s / L(i, i);
    }
}

/// A lower L with L Lᵀ = A for a symmetric positive semi-definite A: Cholesky in which a pivot
/// that is zero to rounding (|d| ≤ n ε max Aᵢᵢ) gives a zero column, as a PSD matrix's Schur
/// complement then has. Returns false if a pivot is clearly negative or not finite.
template <class Scalar, int N>
bool psd_cholesky(const matrix<N, N, Scalar>& A, matrix<N, N, Scalar>& L) {
  const Scalar tol = Scalar(4 * N) * std::numeric_limits<Scalar>::epsilon() *
                     std::max(A.diagonal().maxCoeff(), Scalar(0));
  L.setZero();
  for (int j = 0; j < N; ++j) {
    Scalar d = A(j, j);
    for (int k = 0; k < j; ++k) d -= L(j, k) * L(j, k);
    if (!std::isfinite(d) || d < -tol) return false;
    if (d <= tol) continue;  // a zero pivot: column j of L stays zero
    const Scalar ljj = std::sqrt(d);
    L(j, j) = ljj;
    for (int i = j + 1; i < N; ++i) {
      Scalar s = A(i, j);
      for (int k = 0; k < j; ++k) s -= L(i, k) * L(j, k);
      L(i, j) = s / ljj;
    }
  }
  return true;
}

/// T = Rᵀ with each column's sign flipped so that its diagonal is non-negative, from the upper
/// triangle of the first Cols rows of a QR's reduced array: the lower factor with T Tᵀ = Rᵀ R.
template <int Cols, class Derived>
matrix<Cols, Cols, typename Derived::Scalar> lower_factor_of_R(
    const Eigen::MatrixBase<Derived>& R) {
  using Scalar = typename Derived::Scalar;
  matrix<Cols, Cols, Scalar> T = matrix<Cols, Cols, Scalar>::Zero();
  for (int i = 0; i < Cols; ++i) {
    const Scalar sign = R(i, i) < Scalar(0) ? Scalar(-1) : Scalar(1);
    for (int k = i; k < Cols; ++k) T(k, i) = sign * R(i, k);
  }
  return T;
}

/// Given a pre-array A (Rows ≥ Cols), the lower-triangular T (Cols × Cols) with T Tᵀ = Aᵀ A and a
/// non-negative diagonal: the transposed R factor of the Householder QR of A (Golub & Van Loan,
/// Matrix Computations, Algorithm 5.2.1), the orthogonal transformation Q never formed.
template <class Scalar, int InputRows, int Cols>
matrix<Cols, Cols, Scalar> householder_lower_factor(const matrix<InputRows, Cols, Scalar>& input) {
  static_assert(InputRows >= Cols,
                "kf::detail::householder_lower_factor needs at least as many rows");
  // The rows are padded with zeros to a multiple of the SIMD width (zero rows leave Aᵀ A and so
  // T unchanged), and each reflector u is held as a full column with zeros above row j: every dot
  // product and update then runs over whole aligned columns (Eigen picks 2-wide packets for a
  // 26-row column, full-width ones for 32), and the zeros leave the rows above j, the R factor
  // built so far, untouched.
  constexpr int width = Eigen::internal::packet_traits<Scalar>::size;
  constexpr int Rows = (InputRows + width - 1) / width * width;
  matrix<Rows, Cols, Scalar> A;
  A.template topRows<InputRows>() = input;
  if constexpr (Rows > InputRows) A.template bottomRows<Rows - InputRows>().setZero();
  vector<Rows, Scalar> u;
  for (int j = 0; j < Cols; ++j) {
    // The reflector H = I − u uᵀ with u = v/√(vᵀv/2), v = a − α e₀, α = −sign(a₀)‖a‖. Everything
    // is computed from the column scaled to max |aᵢ| = 1, and u without forming vᵀv, which
    // overflows once ‖a‖ passes ≈ 1e154 (and underflows below ≈ 1e-154): with ‖â‖ the norm of the
    // scaled column and r = |a₀|/‖a‖, vᵀv/2 = ‖a‖²(1 + r), so u₀ = sign(a₀)√(1 + r) and
    // uᵢ = âᵢ/(‖â‖√(1 + r)) below it, every one of them of order 1.
    const auto a = A.col(j).tail(Rows - j);
    const Scalar scale = a.cwiseAbs().maxCoeff();
    if (scale == Scalar(0)) continue;
    u.setZero();
    if (scale >= std::numeric_limits<Scalar>::min())
      u.tail(Rows - j) = a * (Scalar(1) / scale);
    else
      u.tail(Rows - j) = a / scale;  // 1/scale would overflow: a subnormal column
    const Scalar scaled_norm = u.norm();
    const Scalar a0 = A(j, j);
    const Scalar alpha = a0 > Scalar(0) ? -scale * scaled_norm : scale * scaled_norm;
    const Scalar root = std::sqrt(Scalar(1) + std::abs(u[j]) / scaled_norm);
    u *= Scalar(1) / (scaled_norm * root);
    u[j] = a0 > Scalar(0) ? root : -root;
    // A ← (I − u uᵀ) A on the columns right of j: first every dot product (independent of each
    // other, so they overlap), then every update.
    std::array<Scalar, Cols> w{};
    for (int k = j + 1; k < Cols; ++k) w[static_cast<std::size_t>(k)] = u.dot(A.col(k));
    for (int k = j + 1; k < Cols; ++k) A.col(k) -= w[static_cast<std::size_t>(k)] * u;
    A(j, j) = alpha;
  }
  return lower_factor_of_R<Cols>(A);
}

/// The lower-triangular T (Cols × Cols, non-negative diagonal) with T Tᵀ = Dᵀ D + L Lᵀ, for a
/// dense D (Rows × Cols) and a lower-triangular L (a Cholesky factor: √Q, √R): the QR of the
/// pre-array [D; Lᵀ] as householder_lower_factor computes it, using the triangle it starts from.
/// Lᵀ is upper triangular, so when the reflector of column j is formed, that column holds below
/// the rows of R already made only row j of the triangle and D's rows: the reflector is those
/// Rows + 1 entries, where a dense QR's spans the Rows + Cols − j rows not yet reduced, and rows
/// j + 1 … of the triangle stay as they are until their turn. The triangle's rows become R's in
/// place. At Rows = Cols = 13 (kf::sr_ekf's [F S, √Q]ᵀ) a reflector is 14 entries (16 padded)
/// instead of 26 − j (32 padded); at 26 deviations (kf::sr_ukf) 27 (32) instead of 39 − j (40).
template <class Scalar, int InputRows, int Cols>
matrix<Cols, Cols, Scalar> householder_lower_factor_with_triangle(
    const matrix<InputRows, Cols, Scalar>& D, const matrix<Cols, Cols, Scalar>& L) {
  // D's rows padded with zeros to the SIMD width, as in householder_lower_factor.
  constexpr int width = Eigen::internal::packet_traits<Scalar>::size;
  constexpr int Rows = (InputRows + width - 1) / width * width;
  matrix<Rows, Cols, Scalar> A;
  A.template topRows<InputRows>() = D;
  if constexpr (Rows > InputRows) A.template bottomRows<Rows - InputRows>().setZero();
  matrix<Cols, Cols, Scalar> R = L.transpose().template triangularView<Eigen::Upper>();
  vector<Rows, Scalar> u;
  for (int j = 0; j < Cols; ++j) {
    // The reflector of the column (R(j, j), A(:, j)), scaled as in householder_lower_factor:
    // u = (u₀, u_A) with u₀ = sign(r₀)√(1 + r) and u_A = â/(‖â‖√(1 + r)).
    const Scalar r0 = R(j, j);
    const Scalar scale = std::max(std::abs(r0), A.col(j).cwiseAbs().maxCoeff());
    if (scale == Scalar(0)) continue;
    Scalar s0;
    if (scale >= std::numeric_limits<Scalar>::min()) {
      const Scalar inverse = Scalar(1) / scale;
      u = A.col(j) * inverse;
      s0 = r0 * inverse;
    } else {
      u = A.col(j) / scale;  // 1/scale would overflow: a subnormal column
      s0 = r0 / scale;
    }
    const Scalar scaled_norm = std::sqrt(s0 * s0 + u.squaredNorm());
    const Scalar alpha = r0 > Scalar(0) ? -scale * scaled_norm : scale * scaled_norm;
    const Scalar root = std::sqrt(Scalar(1) + std::abs(s0) / scaled_norm);
    u *= Scalar(1) / (scaled_norm * root);
    const Scalar u0 = r0 > Scalar(0) ? root : -root;
    // (I − u uᵀ) on the columns right of j: row j of R and the columns of A.
    std::array<Scalar, Cols> w{};
    for (int k = j + 1; k < Cols; ++k)
      w[static_cast<std::size_t>(k)] = u0 * R(j, k) + u.dot(A.col(k));
    for (int k = j + 1; k < Cols; ++k) {
      R(j, k) -= w[static_cast<std::size_t>(k)] * u0;
      A.col(k) -= w[static_cast<std::size_t>(k)] * u;
    }
    R(j, j) = alpha;
  }
  return lower_factor_of_R<Cols>(R);
}

}  // namespace kf::detail
