// SPDX-License-Identifier: MIT
// The square-root sigma-point steps that kf::sr_ukf and the unscented RTS smoother share: the
// triangularisation of weighted deviations by QR, and the centre point's rank-one update (or, for
// a negative centre weight, downdate). One implementation, so that the filter and its smoother
// agree on every weight and every failure.
#pragma once

#include <cmath>
#include <stdexcept>
#include <string>

#include "kf/detail/cholesky_update.hpp"
#include "kf/detail/square_root.hpp"
#include "kf/result.hpp"
#include "kf/sigma_points.hpp"

namespace kf::detail {

template <int N, int Points, class Scalar>
class sigma_square_root {
 public:
  using weights_type = sigma_weights<N, Points, Scalar>;
  static constexpr int offset = weights_type::has_center ? 1 : 0;

  /// Takes √Wcᵢ of the non-centre points. Throws std::invalid_argument, naming `who`, when one of
  /// them is negative: its square root, which enters the QR, does not exist. (The centre weight
  /// may be negative: it enters by a downdate.)
  sigma_square_root(const weights_type& w, const char* who) : Wc0_(w.Wc[0]) {
    for (int i = offset; i < Points; ++i) {
      if (!(w.Wc[i] >= Scalar(0)))
        throw std::invalid_argument(
            std::string(who) +
            ": the scheme's covariance weights Wc must be non-negative except at the centre "
            "point (their square roots enter the QR)");
      sqrt_Wc_[i] = std::sqrt(w.Wc[i]);
    }
  }

  /// The lower factor T with T Tᵀ = Σ_{non-centre i} Wcᵢ Dᵢ Dᵢᵀ + B Bᵀ: the QR of the compound
  /// matrix [√Wcᵢ Dᵢ, B]ᵀ, whose rows are the non-centre columns scaled by √Wcᵢ, then Bᵀ.
  template <int R, int Extra>
  matrix<R, R, Scalar> triangularize(const matrix<R, Points, Scalar>& D,
                                     const matrix<R, Extra, Scalar>& B) const {
    matrix<Points - offset + Extra, R, Scalar> pre;
    for (int i = offset; i < Points; ++i) pre.row(i - offset) = sqrt_Wc_[i] * D.col(i).transpose();
    pre.template bottomRows<Extra>() = B.transpose();
    return lower_triangularize(pre);
  }

  /// triangularize with B = L, a lower-triangular factor (√Q, √R): T Tᵀ = Σ Wcᵢ Dᵢ Dᵢᵀ + L Lᵀ by a
  /// QR that uses the triangle Lᵀ the pre-array starts from (lower_triangularize_with_factor).
  template <int R>
  matrix<R, R, Scalar> triangularize_with_factor(const matrix<R, Points, Scalar>& D,
                                                 const matrix<R, R, Scalar>& L) const {
    matrix<Points - offset, R, Scalar> pre;
    for (int i = offset; i < Points; ++i) pre.row(i - offset) = sqrt_Wc_[i] * D.col(i).transpose();
    return lower_triangularize_with_factor(pre, L);
  }

  /// The norms of the rows of [√Wcᵢ Dᵢ] over the non-centre points: for the state deviations,
  /// the norm of each state's column in the QR's pre-array, which bounds what the QR resolves.
  template <int R>
  vector<R, Scalar> spread(const matrix<R, Points, Scalar>& D) const {
    vector<R, Scalar> sq = vector<R, Scalar>::Zero();
    for (int i = offset; i < Points; ++i) sq += (sqrt_Wc_[i] * D.col(i)).cwiseAbs2();
    return sq.cwiseSqrt();
  }

  /// T ← cholupdate(T, d₀, Wc₀): the centre point's term, an update or (Wc₀ < 0) a downdate.
  /// On failure T is unchanged and the status says why: a downdate can remove more than T holds
  /// (downdate_failed); an update cannot, so it failed on a zero pivot of T, a factor that the
  /// sigma points could not span (not_positive_definite).
  template <int R>
  status center_update(matrix<R, R, Scalar>& T, const vector<R, Scalar>& d0) const {
    if constexpr (weights_type::has_center) {
      if (cholesky_update(T, d0, Wc0_)) return status::accepted;
      return Wc0_ < Scalar(0) ? status::downdate_failed : status::not_positive_definite;
    } else {
      (void)T;
      (void)d0;
      return status::accepted;
    }
  }

 private:
  Scalar Wc0_;
  vector<Points, Scalar> sqrt_Wc_ = vector<Points, Scalar>::Zero();
};

}  // namespace kf::detail
