// SPDX-License-Identifier: MIT
// Rank-one update and downdate of a lower-triangular Cholesky factor, L Lᵀ + σ v vᵀ, in O(N²)
// (the `cholupdate` of the square-root UKF). A downdate that would make the factor indefinite is
// detected before anything is written, so the caller's factor stays bitwise unchanged.
#pragma once

#include <cmath>

#include "kf/detail/checks.hpp"
#include "kf/types.hpp"

namespace kf::detail {

/// L ← L' with L' L'ᵀ = L Lᵀ + σ v vᵀ (Eigen's LLT::rankUpdate convention; σ < 0 downdates).
/// L is lower-triangular with a positive diagonal and stays so. Returns false, and leaves L
/// bitwise unchanged, when the result would not be positive definite (a downdate that removes
/// more than L Lᵀ holds) or not finite. The rotation recurrence of LINPACK's dchud/dchdd: per
/// column k, r = √(L_kk² ± v_k²), c = r / L_kk, s = v_k / L_kk, then L_ik ← (L_ik ± s v_i) / c
/// and v_i ← c v_i − s L_ik for i > k.
template <int N, class Scalar>
bool cholesky_update(matrix<N, N, Scalar>& L, vector<N, Scalar> v, Scalar sigma) {
  if (sigma == Scalar(0)) return true;
  // Fold |σ| into v so that the recurrence only needs the sign.
  v *= std::sqrt(std::abs(sigma));
  const Scalar sign = sigma > Scalar(0) ? Scalar(1) : Scalar(-1);
  // Work on a copy: a downdate can fail at column k after columns 0..k−1 were rewritten, and the
  // caller's factor must then be untouched. N² scalars on the stack cost less than the update.
  matrix<N, N, Scalar> W = L;
  for (int k = 0; k < N; ++k) {
    const Scalar Lkk = W(k, k);
    if (!(Lkk > Scalar(0))) return false;
    const Scalar r2 = Lkk * Lkk + sign * v[k] * v[k];
    if (!(r2 > Scalar(0)) || !std::isfinite(r2)) return false;
    const Scalar r = std::sqrt(r2);
    const Scalar c = r / Lkk;
    const Scalar s = v[k] / Lkk;
    W(k, k) = r;
    for (int i = k + 1; i < N; ++i) {
      W(i, k) = (W(i, k) + sign * s * v[i]) / c;
      v[i] = c * v[i] - s * W(i, k);
    }
  }
  if (!finite(W)) return false;
  L = W;
  return true;
}

}  // namespace kf::detail
