// SPDX-License-Identifier: MIT
// The article's closed-loop error-state Kalman filter (spec A§3 "Filter mechanics"): F and G held
// constant per 0.1 s block (evaluated at the block end with the block-mean specific force),
// Phi and Qd by Van Loan, P at 10 Hz, a Joseph update at 1 Hz, then feedback and reset to zero.
// Optionally an NIS gate, as kf's filters have: an update whose NIS exceeds the chi-square
// quantile of its dimension is rejected and leaves P as it was.
#pragma once

#include <Eigen/Cholesky>
#include <array>
#include <cmath>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/article/nominal.hpp"
#include "hydrofoil/sim/sensors.hpp"
#include "kf/chi_square.hpp"
#include "kf/discretize.hpp"

namespace hydrofoil {

/// z = [v_N, v_E, phi, h, lambda]^INS − [v_N, v_E, phi]^GNSS, 0 (height), lambda^GNSS (A§3).
inline kf::vector<5> gnss_innovation(const nominal_state& ins, const gnss_sample& gnss) {
  return kf::vector<5>{ins.v[0] - gnss.v_N, ins.v[2] - gnss.v_E, ins.phi - gnss.phi, ins.h - 0.0,
                       ins.lambda - gnss.lambda};
}

/// z_log = (C e_x)·v^INS − v_x^log.
inline double log_innovation(const nominal_state& ins, double v_x_log) {
  return ins.C.col(0).dot(ins.v) - v_x_log;
}

/// The error-state filter: it owns P (the estimate is zero between updates, since every update is
/// fed back into the nominal algorithm and reset).
class article_filter {
 public:
  using model_type = error_model;
  using state = error_model::state;
  using matrix = error_model::matrix;
  static constexpr int n = error_model::size;

  /// gate_probability: 0 (no gate) or p in (0, 1), the NIS gate of kf::filter_options.
  article_filter(const error_model& model, const matrix& P0, double gate_probability = 0)
      : model_(model), P_(P0), P0_(P0) {
    if (!(gate_probability == 0 || (gate_probability > 0 && gate_probability < 1)))
      throw std::invalid_argument("article_filter: gate_probability must be 0 or in (0, 1), got " +
                                  std::to_string(gate_probability));
    gated_ = gate_probability > 0;
    if (gated_)
      for (std::size_t m = 1; m < limits_.size(); ++m)
        limits_[m] = kf::chi_square_quantile(gate_probability, static_cast<double>(m));
  }

  const error_model& model() const { return model_; }
  const matrix& P() const { return P_; }
  const matrix& P0() const { return P0_; }

  /// 100 Hz: one sample of the bias-compensated body specific force for this block's mean.
  void accumulate(const vec3& W) {
    W_sum_ += W;
    ++W_count_;
  }

  /// 10 Hz: P ← Phi P Phiᵀ + Qd over one block, F and G evaluated at p (the block end) with the
  /// block-mean specific force in place of p.W.
  void propagate(linearization_point p, double block = block_dt) {
    if (W_count_ > 0) p.W = W_sum_ / static_cast<double>(W_count_);
    W_sum_.setZero();
    W_count_ = 0;
    const kf::discrete_model<n> d =
        kf::discretize_van_loan(model_.F(p), model_.G(p), model_.Qc(), block);
    P_ = d.Phi * P_ * d.Phi.transpose() + d.Qd;
    symmetrize();
  }

  /// The estimate of one update and the roll correction it implies, dtheta_total = x3 + k·x;
  /// when the gate rejected the update, accepted is false, x zero and P unchanged.
  struct estimate {
    state x = state::Zero();
    double dtheta_total = 0;
    bool accepted = true;
    double nis = std::numeric_limits<double>::quiet_NaN();  ///< zᵀ S⁻¹ z of the update
  };

  /// 1 Hz: GNSS + height update (Joseph form) at the point p.
  estimate update(const kf::vector<5>& z, const linearization_point& p) {
    return finish(joseph<5>(z, error_model::H_gnss(), model_.R_gnss(p.phi)), p);
  }

  /// 1 Hz: GNSS + height + speed log, one joint update.
  estimate update(const kf::vector<5>& z, double z_log, const linearization_point& p) {
    kf::vector<6> zz;
    zz << z, z_log;
    kf::matrix<6, n> H;
    H << error_model::H_gnss(), model_.H_log(p);
    kf::matrix<6, 6> R = kf::matrix<6, 6>::Zero();
    R.topLeftCorner<5, 5>() = model_.R_gnss(p.phi);
    R(5, 5) = model_.R_log();
    return finish(joseph<6>(zz, H, R), p);
  }

  /// 1 Hz without a GNSS fix: the height pseudo-measurement alone, z_h = h^INS − 0.
  estimate update_height(double z_h, const linearization_point& p) {
    return finish(joseph<1>(kf::vector<1>{z_h}, error_model::H_height(), R_height()), p);
  }

  /// 1 Hz without a GNSS fix, with the speed log: height and log, one joint update.
  estimate update_height(double z_h, double z_log, const linearization_point& p) {
    kf::matrix<2, n> H;
    H << error_model::H_height(), model_.H_log(p);
    const kf::matrix<2, 2> R = kf::vector<2>{R_height()(0, 0), model_.R_log()}.asDiagonal();
    return finish(joseph<2>(kf::vector<2>{z_h, z_log}, H, R), p);
  }

 private:
  /// The correction K z and the NIS; nothing changes when the gate rejects the update.
  struct correction {
    state x = state::Zero();
    bool accepted = true;
    double nis = std::numeric_limits<double>::quiet_NaN();
  };

  kf::matrix<1, 1> R_height() const {
    return kf::matrix<1, 1>{{model_.sigma_hm * model_.sigma_hm}};
  }

  template <int M>
  correction joseph(const kf::vector<M>& z, const kf::matrix<M, n>& H, const kf::matrix<M, M>& R) {
    static_assert(M >= 1 && M <= max_dimension);
    const kf::matrix<M, M> S = H * P_ * H.transpose() + R;
    const Eigen::LDLT<kf::matrix<M, M>> S_ldlt(S);
    correction c;
    c.nis = z.dot(S_ldlt.solve(z));
    // A NaN NIS (S not positive definite) cannot pass the gate either.
    if (gated_ && !(c.nis <= limits_[static_cast<std::size_t>(M)])) {
      c.accepted = false;
      return c;
    }
    const kf::matrix<M, n> HP = H * P_;
    const kf::matrix<n, M> K = S_ldlt.solve(HP).transpose();  // K = P Hᵀ S⁻¹ (S, P symmetric)
    const matrix I_KH = matrix::Identity() - K * H;
    P_ = I_KH * P_ * I_KH.transpose() + K * R * K.transpose();
    symmetrize();
    c.x = K * z;
    return c;
  }

  estimate finish(const correction& c, const linearization_point& p) const {
    return {c.x, c.x[error_model::dtheta] + model_.k(p).dot(c.x), c.accepted, c.nis};
  }

  void symmetrize() { P_ = (0.5 * (P_ + P_.transpose())).eval(); }

  error_model model_;
  matrix P_, P0_;
  vec3 W_sum_ = vec3::Zero();
  int W_count_ = 0;
  static constexpr int max_dimension = 6;  ///< GNSS + height + log
  bool gated_ = false;
  std::array<double, max_dimension + 1> limits_{};  ///< [m]: the chi-square quantile of dim. m
};

}  // namespace hydrofoil
