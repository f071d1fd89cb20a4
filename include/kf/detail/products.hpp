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
#include <array>
#include <cstddef>
#include <type_traits>
#include <utility>

#include "kf/sparsity.hpp"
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
/// measurement, from B = P Hᵀ (N × M) and a lower L with L Lᵀ = S = H P Hᵀ + R. Multiplied out,
///   (I − K H) P (I − K H)ᵀ + K R Kᵀ = P − K H P − P Hᵀ Kᵀ + K (H P Hᵀ + R) Kᵀ
///                                   = P + E + Eᵀ,   E = K W,   Wᵀ = ½ (K L) Lᵀ − B,
/// an identity in K: the same matrix for any gain, optimal or not, so the Joseph form's first-order
/// insensitivity to an error in K is kept (docs/choosing-a-variant.md). It costs 2N²M + 2NM²
/// multiply-adds (E and Eᵀ both formed, so that each column is whole vector operations) instead of
/// the 2N³ of the two N × N × N products of the printed form. K S Kᵀ enters as
/// K L (K L)ᵀ, not as K S Kᵀ: for a nearly singular S the gain is large (‖K‖ ~ 1/√λmin(S)) while
/// K L stays of the order of P's square root, so W rounds to ε‖L‖‖K L‖ and E to ε‖K‖ of P, as the
/// printed form does, where S Kᵀ would round to ε‖S‖‖K‖ and E to ε‖K‖² (on Dyer–McReynolds, ε/δ
/// against ε/δ²). Every product is a sum of columns times scalars over rows padded to the SIMD
/// width (no horizontal sums, no transposition). The lower triangle Pᵢⱼ + Eᵢⱼ + Eⱼᵢ (i ≥ j, P's
/// lower triangle) is mirrored into the upper: the result is exactly symmetric. K and B come with
/// their rows padded to the SIMD width (padded_rows, zeros below row N); `posterior` must not be P.
template <class Scalar, int N, int M, int Padded>
void joseph_posterior_padded(const matrix<N, N, Scalar>& P, const matrix<Padded, M, Scalar>& K,
                             const matrix<Padded, M, Scalar>& B, const matrix<M, M, Scalar>& L,
                             matrix<N, N, Scalar>& posterior) {
  static_assert(Padded >= N, "K and B hold N rows and their padding");
  using padded = matrix<Padded, M, Scalar>;
  padded C;  // K L, L lower triangular
  for (int j = 0; j < M; ++j) {
    C.col(j) = K.col(j) * L(j, j);
    for (int k = j + 1; k < M; ++k) C.col(j) += K.col(k) * L(k, j);
  }
  padded Wt;  // Wᵀ = ½ C Lᵀ − B
  for (int j = 0; j < M; ++j) {
    auto half_CLt = (C.col(0) * L(j, 0)).eval();
    for (int k = 1; k <= j; ++k) half_CLt += C.col(k) * L(j, k);
    Wt.col(j) = Scalar(0.5) * half_CLt - B.col(j);
  }
  for (int j = 0; j < N; ++j) {
    auto E_j = (K.col(0) * Wt(j, 0)).eval();   // column j of E = K W
    auto Et_j = (Wt.col(0) * K(j, 0)).eval();  // column j of Eᵀ = Wᵀ Kᵀ
    for (int k = 1; k < M; ++k) {
      E_j += K.col(k) * Wt(j, k);
      Et_j += Wt.col(k) * K(j, k);
    }
    posterior.col(j) = P.col(j) + (E_j + Et_j).template head<N>();
  }
  for (int j = 1; j < N; ++j)
    for (int i = 0; i < j; ++i) posterior(i, j) = posterior(j, i);
}

/// The same from K and B as they are, returned.
template <class Scalar, int N, int M>
matrix<N, N, Scalar> joseph_posterior(const matrix<N, N, Scalar>& P, const matrix<N, M, Scalar>& K,
                                      const matrix<N, M, Scalar>& B,
                                      const matrix<M, M, Scalar>& L) {
  matrix<N, N, Scalar> posterior;
  joseph_posterior_padded(P, padded_rows(K), padded_rows(B), L, posterior);
  return posterior;
}

/// The nonzeros of a kf::sparsity row by row (compressed rows): the columns of row r are
/// column[start[r]] … column[start[r + 1] − 1], in increasing order.
template <auto Pattern>
struct compressed_rows {
  static constexpr int rows = Pattern.rows;
  static constexpr int count = Pattern.count();
  struct table {
    std::array<int, rows + 1> start{};
    std::array<int, (count > 0 ? count : 1)> column{};
  };
  static constexpr table make() {
    table t;
    int n = 0;
    for (int r = 0; r < rows; ++r) {
      t.start[static_cast<std::size_t>(r)] = n;
      for (int c = 0; c < Pattern.cols; ++c)
        if (Pattern.at(r, c)) t.column[static_cast<std::size_t>(n++)] = c;
    }
    t.start[static_cast<std::size_t>(rows)] = n;
    return t;
  }
  static constexpr table value = make();
};

/// Every entry of A finite, and zero outside Pattern: one vectorised sum of |A| over the entries
/// outside (a mask of the pattern's complement) plus A·0 over all (see finite in checks.hpp),
/// zero exactly when both hold.
template <auto Pattern, class Scalar, int R, int C>
bool finite_and_zero_outside(const matrix<R, C, Scalar>& A) {
  static const matrix<R, C, Scalar> outside = [] {
    matrix<R, C, Scalar> m;
    for (int r = 0; r < R; ++r)
      for (int c = 0; c < C; ++c) m(r, c) = Pattern.at(r, c) ? Scalar(0) : Scalar(1);
    return m;
  }();
  return (A.array().abs() * outside.array() + A.array() * Scalar(0)).sum() == Scalar(0);
}

/// The pairs (i, j), i > j, where Pattern holds (i, j) or (j, i): the entries a symmetry test of
/// a matrix with that pattern must compare (elsewhere both are zero).
template <auto Pattern>
struct symmetric_pairs {
  static constexpr int count = [] {
    int n = 0;
    for (int i = 0; i < Pattern.rows; ++i)
      for (int j = 0; j < i; ++j) n += (Pattern.at(i, j) || Pattern.at(j, i)) ? 1 : 0;
    return n;
  }();
  static constexpr auto value = [] {
    std::array<std::pair<int, int>, (count > 0 ? count : 1)> pairs{};
    std::size_t n = 0;
    for (int i = 0; i < Pattern.rows; ++i)
      for (int j = 0; j < i; ++j)
        if (Pattern.at(i, j) || Pattern.at(j, i)) pairs[n++] = {i, j};
    return pairs;
  }();
};

/// Column i of B = P Fᵀ: Σ F(i, m) P's column m over row i's nonzeros m, one vector expression
/// (P symmetric: P's column m is its row m).
template <auto Pattern, int Row, class Scalar, int N, std::size_t... n>
void sparse_times_transpose_column(const matrix<N, N, Scalar>& F, const matrix<N, N, Scalar>& P,
                                   matrix<N, N, Scalar>& B, std::index_sequence<n...>) {
  constexpr const auto& t = compressed_rows<Pattern>::value;
  constexpr std::size_t begin = static_cast<std::size_t>(t.start[static_cast<std::size_t>(Row)]);
  if constexpr (sizeof...(n) == 0)
    B.col(Row).setZero();
  else
    B.col(Row) = ((F(Row, t.column[begin + n]) * P.col(t.column[begin + n])) + ...);
}

/// Row i of the lower triangle of F B + Q: Σ F(i, m) B(m, k) over row i's nonzeros m, for k ≤ i,
/// mirrored to (k, i).
template <auto Pattern, int Row, class Scalar, int N, std::size_t... n>
void sparse_times_row(const matrix<N, N, Scalar>& F, const matrix<N, N, Scalar>& B,
                      const matrix<N, N, Scalar>& Q, matrix<N, N, Scalar>& out,
                      std::index_sequence<n...>) {
  constexpr const auto& t = compressed_rows<Pattern>::value;
  constexpr std::size_t begin = static_cast<std::size_t>(t.start[static_cast<std::size_t>(Row)]);
  [[maybe_unused]] const Scalar f[sizeof...(n) + 1] = {F(Row, t.column[begin + n])..., Scalar(0)};
  for (int k = 0; k <= Row; ++k) {
    const Scalar s = (Q(Row, k) + ... + (f[n] * B(t.column[begin + n], k)));
    out(Row, k) = s;
    out(k, Row) = s;
  }
}

/// F P Fᵀ + Q from the nonzeros of F alone (F's entries outside Pattern are zeros), for P and Q
/// symmetric: B = P Fᵀ a column at a time (whole vector operations), then the lower triangle of
/// F B + Q an entry at a time, mirrored; the loops over the nonzeros are unrolled at compile time.
/// With n nonzeros that is N n + n N / 2 multiply-adds on average instead of 2 N³ (at N = 13 with
/// F = I plus 15 entries: about 550 against 4 400), and the result is exactly symmetric, Q taken
/// from its lower triangle.
template <auto Pattern, class Scalar, int N>
matrix<N, N, Scalar> sparse_sandwich_plus(const matrix<N, N, Scalar>& F,
                                          const matrix<N, N, Scalar>& P,
                                          const matrix<N, N, Scalar>& Q) {
  static_assert(Pattern.rows == N && Pattern.cols == N, "the pattern is F's, N × N");
  matrix<N, N, Scalar> B;
  matrix<N, N, Scalar> out;
  [&]<std::size_t... row>(std::index_sequence<row...>) {
    (sparse_times_transpose_column<Pattern, int(row)>(
         F, P, B, std::make_index_sequence<Pattern.count_in_row(int(row))>{}),
     ...);
    (sparse_times_row<Pattern, int(row)>(
         F, B, Q, out, std::make_index_sequence<Pattern.count_in_row(int(row))>{}),
     ...);
  }
  (std::make_index_sequence<N>{});
  return out;
}

}  // namespace kf::detail
