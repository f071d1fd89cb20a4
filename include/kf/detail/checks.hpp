// SPDX-License-Identifier: MIT
// Cheap checks run inside every filter step: finiteness, symmetry, definiteness. They decide the
// status of a step before anything is written, which is what keeps a rejected step lossless.
#pragma once

#include <cmath>
#include <limits>
#include <type_traits>

#include "kf/detail/cholesky.hpp"
#include "kf/detail/products.hpp"
#include "kf/types.hpp"

namespace kf::detail {

/// Every entry of a matrix finite, as one vectorised sum: x·0 is 0 for a finite x and NaN for
/// ±inf or NaN, so the sum of x·0 is 0 exactly when every x is finite. Eigen's allFinite()
/// compares x − x with itself coefficient by coefficient, which does not vectorise; the
/// checks/finite_* benchmarks of benchmarks/linear_bench.cpp compare the two (docs/benchmarks.md).
template <class Derived>
bool finite(const Eigen::MatrixBase<Derived>& A) {
  using scalar = typename Derived::Scalar;
  return (A.array() * scalar(0)).sum() == scalar(0);
}

/// Every entry finite. Inputs that are neither Eigen types nor numbers (a user's own struct) are
/// the model's business and count as finite.
template <class T>
bool all_finite(const T& v) {
  if constexpr (std::is_base_of_v<Eigen::EigenBase<T>, T>) {
    return finite(v);
  } else if constexpr (std::is_arithmetic_v<T>) {
    return std::isfinite(v);
  } else {
    return true;
  }
}

/// A usable time step: finite and positive.
template <class Scalar>
bool valid_dt(Scalar dt) {
  return std::isfinite(dt) && dt > Scalar(0);
}

/// (A + Aᵀ)/2 in place: removes the rounding asymmetry of products such as F P Fᵀ.
template <class Derived>
void symmetrize(Eigen::MatrixBase<Derived>& A) {
  for (Eigen::Index j = 0; j < A.cols(); ++j)
    for (Eigen::Index i = j + 1; i < A.rows(); ++i) {
      const auto s = (A(i, j) + A(j, i)) / 2;
      A(i, j) = s;
      A(j, i) = s;
    }
}

/// Symmetric to a relative tolerance, and with a non-negative diagonal: a cheap necessary test of
/// a covariance (Q may be only semi-definite) that costs O(n²). |A_ij − A_ji| ≤ tol·√(A_ii A_jj)
/// is tested squared, without square roots, so that it vectorises (it runs in every predict).
template <class Derived>
bool plausible_covariance(const Eigen::MatrixBase<Derived>& A) {
  using scalar = typename Derived::Scalar;
  const scalar tol = scalar(64) * std::numeric_limits<scalar>::epsilon();
  const scalar tol2 = tol * tol;
  bool ok = true;  // accumulated without early exits, so that the loop vectorises
  for (Eigen::Index j = 0; j < A.cols(); ++j) {
    const scalar Ajj = A(j, j);
    ok &= Ajj >= scalar(0);  // also false for a NaN
    for (Eigen::Index i = j + 1; i < A.rows(); ++i) {
      const scalar d = A(i, j) - A(j, i);
      ok &= d * d <= tol2 * (A(i, i) * Ajj);
    }
  }
  return ok;
}

/// For a symmetric A with a non-negative diagonal: diagonally dominant (2 Aᵢᵢ ≥ Σⱼ |Aᵢⱼ| in every
/// row, PSD by Gershgorin's theorem; the row sums are whole-column vector additions in two
/// independent chains), or else factored by a Cholesky whose pivots are nowhere clearly negative.
template <class Scalar, int N>
bool dominant_or_psd_cholesky(const matrix<N, N, Scalar>& A) {
  vector<N, Scalar> even = A.col(0).cwiseAbs();
  vector<N, Scalar> odd = vector<N, Scalar>::Zero();
  for (int j = 1; j + 1 < N; j += 2) {
    odd += A.col(j).cwiseAbs();
    even += A.col(j + 1).cwiseAbs();
  }
  if constexpr (N % 2 == 0) odd += A.col(N - 1).cwiseAbs();
  if (((Scalar(2) * A.diagonal() - (even + odd)).array() >= Scalar(0)).all()) return true;
  matrix<N, N, Scalar> L;
  return psd_cholesky(A, L);
}

/// Symmetric positive semi-definite within rounding, as a process noise Q must be, for a finite A
/// (the filters have checked it with the rest of the step): plausible, and either diagonally
/// dominant (2 Aᵢᵢ ≥ Σⱼ |Aᵢⱼ| in every row: PSD by Gershgorin's theorem, an O(N²) test without
/// square roots that settles a diagonal or nearly diagonal Q) or factored by a Cholesky whose
/// pivots are nowhere clearly negative (psd_cholesky). It runs in every predict of the covariance
/// forms, so the cheap test comes first (the checks/is_psd_* benchmarks of
/// benchmarks/linear_bench.cpp measure both tests; docs/benchmarks.md).
template <class Scalar, int N>
bool is_psd_of_finite(const matrix<N, N, Scalar>& A) {
  return plausible_covariance(A) && dominant_or_psd_cholesky(A);
}

/// is_psd_of_finite for an A that is finite and zero outside Pattern (finite_and_zero_outside
/// has said so): the symmetry test compares only the pairs the pattern can hold (none for a
/// diagonal Q), and the row sums of the dominance test are those pairs' sums too (Aᵢᵢ ≥ Σⱼ≠ᵢ |Aᵢⱼ|
/// over them: every other entry is zero), with the same Cholesky when a row is not dominant. A
/// pattern with no pair is diagonal: A is then positive semi-definite exactly when its diagonal
/// is non-negative.
template <auto Pattern, class Scalar, int N>
bool is_psd_with_pattern(const matrix<N, N, Scalar>& A) {
  const Scalar tol = Scalar(64) * std::numeric_limits<Scalar>::epsilon();
  bool ok = (A.diagonal().array() >= Scalar(0)).all();
  using pairs = symmetric_pairs<Pattern>;
  if constexpr (pairs::count == 0) return ok;
  vector<N, Scalar> off_diagonal = vector<N, Scalar>::Zero();  // Σⱼ≠ᵢ |Aᵢⱼ| over the pairs
  for (int n = 0; n < pairs::count; ++n) {
    const auto [i, j] = pairs::value[static_cast<std::size_t>(n)];
    const Scalar d = A(i, j) - A(j, i);
    ok &= d * d <= (tol * tol) * (A(i, i) * A(j, j));
    off_diagonal[i] += std::abs(A(i, j));
    off_diagonal[j] += std::abs(A(j, i));
  }
  if (!ok) return false;
  if (((A.diagonal() - off_diagonal).array() >= Scalar(0)).all()) return true;
  matrix<N, N, Scalar> L;
  return psd_cholesky(A, L);
}

/// Finite, symmetric positive semi-definite within rounding (is_psd_of_finite).
template <class Scalar, int N>
bool is_psd(const matrix<N, N, Scalar>& A) {
  return finite(A) && is_psd_of_finite(A);
}

/// (A + Aᵀ)/2 + (Q + Qᵀ)/2 in place, in one pass over the pairs (i, j): F P Fᵀ's rounding
/// asymmetry removed and Q added.
template <class Scalar, int N>
void add_symmetrized(matrix<N, N, Scalar>& A, const matrix<N, N, Scalar>& Q) {
  for (int j = 0; j < N; ++j) {
    A(j, j) += Q(j, j);
    for (int i = j + 1; i < N; ++i) {
      const Scalar s = (A(i, j) + A(j, i)) / 2 + (Q(i, j) + Q(j, i)) / 2;
      A(i, j) = s;
      A(j, i) = s;
    }
  }
}

/// Symmetric positive definite: symmetric to a relative tolerance and a successful Cholesky.
template <class Scalar, int N>
bool is_spd(const matrix<N, N, Scalar>& A) {
  if (!finite(A) || !plausible_covariance(A)) return false;
  matrix<N, N, Scalar> L = A;
  return cholesky_in_place(L);
}

}  // namespace kf::detail
