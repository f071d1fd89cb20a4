// SPDX-License-Identifier: MIT
// A model's f over many states at once, one state per SIMD lane. The unscented filters evaluate
// f at every sigma point of a step (27 at N = 13); a model whose f is a template over its scalar
// (as automatic differentiation already asks) can run those evaluations together by instantiating
// the same f on xsimd::batch<double>, whose +, −, ×, ÷, sqrt, sin, cos, asin … act on 2 (SSE2),
// 4 (AVX2) or 8 (AVX-512) doubles in one instruction each. libm's scalar sin and cos are most of
// such an f's time; xsimd's are vectorised for double, which Eigen 3.4's are not.
//
// The model offers the batched f as one more member, and writes it with kf::in_lanes:
//
//   #include "kf/simd.hpp"
//   struct ins {
//     template <class T> kf::vector<13, T> f(const kf::vector<13, T>& x, const imu& u, double dt)
//     const;
//     template <int P>
//     kf::matrix<13, P> f_batch(const kf::matrix<13, P>& points, const imu& u, double dt) const {
//       return kf::in_lanes(points, [&](const auto& x) { return f(x, u, dt); });
//     }
//   };
//
// kf::ukf and kf::sr_ukf call f_batch instead of f point by point when a model has it
// (kf::has_batched_transition). Column i of its result must be f of column i: the scalar f is the
// reference it is tested against (docs/writing-a-model.md, "Sigma points evaluated together").
//
// This header includes xsimd (Debian's libxsimd-dev, header-only): only a model that batches
// includes it, the rest of kf does not depend on it. It also makes xsimd::batch an Eigen scalar
// (so that kf::vector<3, batch> and its products work) and gives kf::sin_cos a batch overload
// (one xsimd::sincos, whose range reduction serves both).
#pragma once

#include <Eigen/Core>
#include <type_traits>
#include <utility>
#include <xsimd/xsimd.hpp>

#include "kf/dual.hpp"
#include "kf/types.hpp"

namespace kf {

/// The widest batch of Scalar this translation unit was compiled for (xsimd's default
/// architecture: AVX-512 8 doubles, AVX2 4, SSE2 2).
template <class Scalar>
using simd_batch = xsimd::batch<Scalar>;

/// sin and cos of each lane, from one range reduction (xsimd::sincos).
template <class T, class A>
sin_cos_pair<xsimd::batch<T, A>> sin_cos(const xsimd::batch<T, A>& a) {
  const auto [s, c] = xsimd::sincos(a);
  return {s, c};
}

/// x clamped to [lo, hi] lane by lane, and a NaN lane left NaN, as std::clamp leaves a NaN: the
/// filter's checks must still see it. (xsimd::min and max alone would not do: the instructions
/// return their second operand when either is NaN, and std::min and std::max their first.)
template <class T, class A>
xsimd::batch<T, A> clamp(const xsimd::batch<T, A>& x, T lo, T hi) {
  using batch = xsimd::batch<T, A>;
  return xsimd::select(xsimd::isnan(x), x, xsimd::min(xsimd::max(x, batch(lo)), batch(hi)));
}

/// f applied to every column of points, the columns taken a batch at a time: f is called with a
/// kf::vector<R, kf::simd_batch<Scalar>> whose lane j holds column b·W + j, and its result's lanes
/// are stored back into those columns. The points are first transposed into rows of lanes (one
/// copy, then every batch is a contiguous load), the last batch padded with copies of the last
/// column (a valid state, so that no lane computes a NaN or a domain error nobody asked for), and
/// the padding lanes are dropped from the result. No heap: every buffer is fixed-size.
template <int R, int Cols, class Scalar, class Function>
auto in_lanes(const matrix<R, Cols, Scalar>& points, Function&& f) {
  using batch = simd_batch<Scalar>;
  constexpr int W = static_cast<int>(batch::size);
  constexpr int batches = (Cols + W - 1) / W;
  constexpr int padded = batches * W;
  using result = std::remove_cvref_t<decltype(f(std::declval<const vector<R, batch>&>()))>;
  constexpr int RO = result::RowsAtCompileTime;
  static_assert(RO > 0 && result::ColsAtCompileTime == 1,
                "kf::in_lanes: f must return a fixed-size column vector of batches");

  Eigen::Matrix<Scalar, R, padded, Eigen::RowMajor> lanes_in;
  lanes_in.template leftCols<Cols>() = points;
  for (int c = Cols; c < padded; ++c) lanes_in.col(c) = points.col(Cols - 1);
  Eigen::Matrix<Scalar, RO, padded, Eigen::RowMajor> lanes_out;
  for (int b = 0; b < batches; ++b) {
    vector<R, batch> x;
    for (int r = 0; r < R; ++r) x[r] = batch::load_unaligned(&lanes_in(r, b * W));
    const result y = f(x);
    for (int r = 0; r < RO; ++r) y[r].store_unaligned(&lanes_out(r, b * W));
  }
  return matrix<RO, Cols, Scalar>(lanes_out.template leftCols<Cols>());
}

}  // namespace kf

namespace Eigen {

/// xsimd::batch as an Eigen scalar: its operations are element-wise over the lanes, it is real
/// and signed, and costs one scalar operation's work per lane-wide operation.
template <class T, class A>
struct NumTraits<xsimd::batch<T, A>> : GenericNumTraits<xsimd::batch<T, A>> {
  using Real = xsimd::batch<T, A>;        ///< the batch itself
  using NonInteger = xsimd::batch<T, A>;  ///< the batch itself
  using Nested = xsimd::batch<T, A>;      ///< held by value
  using Literal = T;                      ///< a lane's scalar
  /// Real, signed, needs initialising, one operation per lane-wide operation.
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    ReadCost = 1,
    AddCost = 1,
    MulCost = 1,
  };
  ///@{
  /// T's limits in every lane.
  static inline Real epsilon() { return Real(NumTraits<T>::epsilon()); }
  static inline Real dummy_precision() { return Real(NumTraits<T>::dummy_precision()); }
  static inline Real highest() { return Real(NumTraits<T>::highest()); }
  static inline Real lowest() { return Real(NumTraits<T>::lowest()); }
  static inline Real infinity() { return Real(NumTraits<T>::infinity()); }
  static inline Real quiet_NaN() { return Real(NumTraits<T>::quiet_NaN()); }
  ///@}
  ///@{
  /// T's digits.
  static inline int digits10() { return NumTraits<T>::digits10(); }
  static inline int digits() { return NumTraits<T>::digits(); }
  static inline int max_digits10() { return NumTraits<T>::max_digits10(); }
  ///@}
};

/// batch ∘ T is a batch (a scalar times a vector of batches, for example).
template <class T, class A, class BinaryOp>
struct ScalarBinaryOpTraits<xsimd::batch<T, A>, T, BinaryOp> {
  using ReturnType = xsimd::batch<T, A>;  ///< the batch
};
/// T ∘ batch is a batch (the mirror of the above).
template <class T, class A, class BinaryOp>
struct ScalarBinaryOpTraits<T, xsimd::batch<T, A>, BinaryOp> {
  using ReturnType = xsimd::batch<T, A>;  ///< the batch
};

}  // namespace Eigen
