// SPDX-License-Identifier: MIT
// The small dense products of a filter step (F P Fᵀ, the Joseph form, the sigma-point sums),
// written so that odd fixed sizes run at vector speed. Eigen sends a 13×13 product through its
// general GEMM kernel, whose packing and edge handling cost more than the arithmetic at this size,
// and its coefficient-wise "lazy" product does not vectorise when the row count is not a multiple
// of the SIMD width. Padding the rows to that width with zeros and taking the lazy product makes
// every column one or two full vector operations. The thresholds below come from the sandwich/*
// benchmarks of benchmarks/linear_bench.cpp (Eigen's product against this one, N = 2 … 30), whose
// figures are in docs/benchmarks.md. The results are the same sums in a different order: equal to
// Eigen's to rounding.
#pragma once

#include <Eigen/Core>
#include <type_traits>

#include "kf/types.hpp"

namespace kf::detail {

/// How a product with R result rows is best evaluated for this scalar and SIMD width.
enum class product_kernel { eigen, padded };

template <class Scalar, int R, int K>
constexpr product_kernel choose_kernel() {
  if constexpr (!std::is_floating_point_v<Scalar>) {
    return product_kernel::eigen;
  } else {
    constexpr int width = Eigen::internal::packet_traits<Scalar>::size;
    // Small sizes (Eigen's own coefficient-wise product is already right for them), large or
    // already aligned ones (its blocked GEMM is at its best there): Eigen's product.
    // From 8 rows up, padding at most doubles the rows, and each column becomes whole vectors.
    if (R < 8 || R > 24 || K > 32 || R % width == 0) return product_kernel::eigen;
    return product_kernel::padded;
  }
}

/// The rows of A padded with zeros to the SIMD width.
template <class Scalar, int R, int C>
auto padded_rows(const matrix<R, C, Scalar>& A) {
  constexpr int width = Eigen::internal::packet_traits<Scalar>::size;
  constexpr int padded = (R + width - 1) / width * width;
  Eigen::Matrix<Scalar, padded, C> Ap;
  Ap.template topRows<R>() = A;
  if constexpr (padded > R) Ap.template bottomRows<padded - R>().setZero();
  return Ap;
}

/// A B, R × K times K × C.
template <class Scalar, int R, int K, int C>
matrix<R, C, Scalar> product(const matrix<R, K, Scalar>& A, const matrix<K, C, Scalar>& B) {
  constexpr product_kernel kernel = choose_kernel<Scalar, R, K>();
  if constexpr (kernel == product_kernel::eigen) {
    return A * B;
  } else {
    const auto AB = padded_rows(A).lazyProduct(B).eval();
    return AB.template topRows<R>();
  }
}

/// A B Aᵀ, for A R × C and B C × C (the covariance propagation F P Fᵀ, the Joseph form).
template <class Scalar, int R, int C>
matrix<R, R, Scalar> sandwich(const matrix<R, C, Scalar>& A, const matrix<C, C, Scalar>& B) {
  constexpr product_kernel kernel = choose_kernel<Scalar, R, C>();
  if constexpr (kernel == product_kernel::eigen) {
    return A * B * A.transpose();
  } else {
    const auto AB = padded_rows(A).lazyProduct(B).eval();
    const auto ABAt = AB.lazyProduct(A.transpose()).eval();
    return ABAt.template topRows<R>();
  }
}

/// A diag(w) Aᵀ = Σ_i w_i a_i a_iᵀ over the columns a_i of A (the sigma-point covariance sums).
template <class Scalar, int R, int C>
matrix<R, R, Scalar> weighted_outer(const matrix<R, C, Scalar>& A, const vector<C, Scalar>& w) {
  constexpr product_kernel kernel = choose_kernel<Scalar, R, C>();
  if constexpr (kernel == product_kernel::padded) {
    auto Aw = padded_rows(A);
    Aw = Aw * w.asDiagonal();
    const auto AwAt = Aw.lazyProduct(A.transpose()).eval();
    return AwAt.template topRows<R>();
  } else {
    return A * w.asDiagonal() * A.transpose();
  }
}

/// A diag(w) Bᵀ = Σ_i w_i a_i b_iᵀ (the sigma-point cross-covariance).
template <class Scalar, int R, int S, int C>
matrix<R, S, Scalar> weighted_cross(const matrix<R, C, Scalar>& A, const vector<C, Scalar>& w,
                                    const matrix<S, C, Scalar>& B) {
  constexpr product_kernel kernel = choose_kernel<Scalar, R, C>();
  if constexpr (kernel == product_kernel::padded) {
    auto Aw = padded_rows(A);
    Aw = Aw * w.asDiagonal();
    const auto AwBt = Aw.lazyProduct(B.transpose()).eval();
    return AwBt.template topRows<R>();
  } else {
    return A * w.asDiagonal() * B.transpose();
  }
}

/// The Joseph-form posterior (I − K H) P (I − K H)ᵀ + K R Kᵀ for an N-state P and an M-component
/// measurement, from G = H P (M × N) and a lower L with L Lᵀ = S = H P Hᵀ + R. Multiplied out,
///   (I − K H) P (I − K H)ᵀ + K R Kᵀ = P − K H P − P Hᵀ Kᵀ + K (H P Hᵀ + R) Kᵀ
///                                   = P + E + Eᵀ,   E = K W,  W = ½ L (K L)ᵀ − G,
/// an identity in K: the same matrix for any gain, optimal or not, so the Joseph form's first-order
/// insensitivity to an error in K is kept (docs/choosing-a-variant.md). It costs N²M + 2NM²
/// multiply-adds instead of the 2N³ of the two N × N × N products of the printed form. K S Kᵀ
/// enters as K L (K L)ᵀ, not as K S Kᵀ: for a nearly singular S the gain is large (‖K‖ ~
/// 1/√λmin(S)) while K L stays of the order of P's square root, so W rounds to ε‖L‖‖K L‖ and E to
/// ε‖K‖ of P, as the printed form does, where S Kᵀ would round to ε‖S‖‖K‖ and E to ε‖K‖² (on
/// Dyer–McReynolds, ε/δ against ε/δ²). The result is exactly symmetric: each entry is
/// (Pᵢⱼ + Pⱼᵢ)/2 + (Eᵢⱼ + Eⱼᵢ), the same sums for (i, j) and (j, i).
template <class Scalar, int N, int M>
matrix<N, N, Scalar> joseph_posterior(const matrix<N, N, Scalar>& P, const matrix<N, M, Scalar>& K,
                                      const matrix<M, N, Scalar>& G,
                                      const matrix<M, M, Scalar>& L) {
  const matrix<N, M, Scalar> C = product(K, L);
  matrix<M, N, Scalar> W = -G;
  W.noalias() += Scalar(0.5) * L * C.transpose();
  const matrix<N, N, Scalar> E = product(K, W);
  matrix<N, N, Scalar> posterior;
  for (int j = 0; j < N; ++j) {
    posterior(j, j) = P(j, j) + Scalar(2) * E(j, j);
    for (int i = j + 1; i < N; ++i)
      posterior(i, j) = posterior(j, i) = (P(i, j) + P(j, i)) / 2 + (E(i, j) + E(j, i));
  }
  return posterior;
}

}  // namespace kf::detail
