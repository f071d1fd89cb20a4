// SPDX-License-Identifier: MIT
// The innovation covariance S, factored once per update and shared by the NIS, the gate and the
// gain of the conventional filters. S is factored after scaling to unit diagonal, so that the
// conditioning guard measures correlation, not units (GNSS positions in radians next to
// velocities in m/s would otherwise look ill-conditioned).
#pragma once

#include <array>
#include <cmath>
#include <limits>

#include "kf/chi_square.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky.hpp"
#include "kf/detail/products.hpp"
#include "kf/options.hpp"
#include "kf/result.hpp"

namespace kf::detail {

/// The NIS ‖w‖² of a whitened innovation w = L⁻¹ y (L Lᵀ = S). For a finite y and a factored S, a
/// NaN can only come from an intermediate overflow (a huge y scaled by 1/√Sᵢᵢ becomes ±∞, and the
/// substitution then meets 0·∞ or ∞ − ∞): the NIS is then +∞, and NaN stays reserved for an S
/// that could not be factored.
template <int M, class Scalar>
Scalar whitened_nis(const vector<M, Scalar>& w) {
  const Scalar nis = w.squaredNorm();
  return std::isnan(nis) ? std::numeric_limits<Scalar>::infinity() : nis;
}

/// K y = K̄ (L⁻¹ y), the state correction of a square-root filter whose gain is held whitened
/// (K̄ = K L, L Lᵀ = S; `whiten(v)` returns L⁻¹ v). A finite but huge y over a small pivot can
/// overflow L⁻¹ y where K y itself is representable: y is then scaled by max |yᵢ| first, so that
/// the correction overflows only when it is out of range itself.
template <int N, int M, class Scalar, class Whiten>
vector<N, Scalar> whitened_correction(const matrix<N, M, Scalar>& Kbar, const vector<M, Scalar>& y,
                                      Whiten&& whiten) {
  const vector<M, Scalar> w = whiten(y);
  if (finite(w)) return Kbar * w;
  const Scalar scale = y.cwiseAbs().maxCoeff();
  return scale * vector<N, Scalar>(Kbar * whiten(vector<M, Scalar>(y / scale)));
}

template <int M, class Scalar>
class factored_innovation {
 public:
  /// Factors S = D^½ Sₙ D^½ with D = diag(S) and Sₙ = L Lᵀ; status() says whether it is usable.
  /// The conditioning guard uses (min Lᵢᵢ / max Lᵢᵢ)², an estimate of 1/cond(Sₙ) from above that
  /// costs nothing once L is known (it is exact for diagonal S and tight for the nearly
  /// dependent measurements that break the conventional update).
  factored_innovation(const matrix<M, M, Scalar>& S, double min_rcond) {
    if (!finite(S)) {
      status_ = status::non_finite_model;
      return;
    }
    for (int i = 0; i < M; ++i) {
      if (!(S(i, i) > Scalar(0))) {
        status_ = status::not_positive_definite;
        return;
      }
      sqrt_d_[i] = std::sqrt(S(i, i));
      inv_sqrt_d_[i] = Scalar(1) / sqrt_d_[i];
    }
    L_ = inv_sqrt_d_.asDiagonal() * S * inv_sqrt_d_.asDiagonal();
    if (!cholesky_in_place(L_, inv_pivot_)) {
      status_ = status::not_positive_definite;
      return;
    }
    const Scalar ratio = L_.diagonal().minCoeff() / L_.diagonal().maxCoeff();
    if (min_rcond > 0 && !(static_cast<double>(ratio * ratio) >= min_rcond))
      status_ = status::ill_conditioned;
  }

  kf::status status() const { return status_; }

  /// B S⁻¹ for B of M columns (the gain K = P Hᵀ S⁻¹): with S⁻¹ = D^-½ L⁻ᵀ L⁻¹ D^-½, X Lᵀ = B D^-½
  /// and then Y L = X, each solved a whole column of B at a time (vector operations over B's rows
  /// padded to the SIMD width, the M pivots' reciprocals taken once), and B S⁻¹ = Y D^-½.
  template <int R>
  matrix<R, M, Scalar> right_solve(const matrix<R, M, Scalar>& B) const {
    auto X = padded_rows(B);
    right_solve_in_place(X);
    return X.template topRows<R>();
  }

  /// X S⁻¹ in place, for X whose rows are already padded (zero rows stay zero).
  template <int R>
  void right_solve_in_place(matrix<R, M, Scalar>& X) const {
    X = X * inv_sqrt_d_.asDiagonal();
    for (int j = 0; j < M; ++j) {
      for (int k = 0; k < j; ++k) X.col(j) -= L_(j, k) * X.col(k);
      X.col(j) *= inv_pivot_[j];
    }
    for (int j = M - 1; j >= 0; --j) {
      for (int k = j + 1; k < M; ++k) X.col(j) -= L_(k, j) * X.col(k);
      X.col(j) *= inv_pivot_[j];
    }
    X = X * inv_sqrt_d_.asDiagonal();
  }

  /// L = D^½ Lₙ, the lower Cholesky factor of S itself (L Lᵀ = S; its strict upper triangle is
  /// zero): the factor of the multiplied-out Joseph form (detail/products.hpp).
  matrix<M, M, Scalar> factor() const { return sqrt_d_.asDiagonal() * L_; }

  /// yᵀ S⁻¹ y, the normalised innovation squared.
  Scalar nis(const vector<M, Scalar>& y) const {
    vector<M, Scalar> w = inv_sqrt_d_.asDiagonal() * y;
    for (int i = 0; i < M; ++i) {  // w = L⁻¹ w, by the pivots' reciprocals
      Scalar s = w[i];
      for (int k = 0; k < i; ++k) s -= L_(i, k) * w[k];
      w[i] = s * inv_pivot_[i];
    }
    return whitened_nis(w);
  }

 private:
  matrix<M, M, Scalar> L_ = matrix<M, M, Scalar>::Zero();
  vector<M, Scalar> sqrt_d_ = vector<M, Scalar>::Zero();
  vector<M, Scalar> inv_sqrt_d_ = vector<M, Scalar>::Zero();
  vector<M, Scalar> inv_pivot_ = vector<M, Scalar>::Zero();  ///< 1/Lᵢᵢ
  kf::status status_ = status::accepted;
};

/// The chi-square gate: thresholds χ²_p(m) precomputed for m ≤ 32 at construction, so the update
/// loop only compares.
class nis_gate {
 public:
  explicit nis_gate(double probability) : probability_(probability) {
    if (probability_ > 0)
      for (int m = 1; m < static_cast<int>(thresholds_.size()); ++m)
        thresholds_[m] = chi_square_quantile(probability_, m);
  }
  bool enabled() const { return probability_ > 0; }
  /// True when the NIS of an m-dimensional measurement passes (or the gate is off).
  bool passes(double nis, int m) const {
    if (!enabled()) return true;
    const double limit = m < static_cast<int>(thresholds_.size())
                             ? thresholds_[m]
                             : chi_square_quantile(probability_, m);
    return nis <= limit;
  }

 private:
  double probability_;
  std::array<double, 33> thresholds_{};
};

}  // namespace kf::detail
