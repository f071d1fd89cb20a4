// SPDX-License-Identifier: MIT
// The article's closed-loop error-state Kalman filter (spec A§3 "Filter mechanics"): F and G held
// constant per 0.1 s block (evaluated at the block end with the block-mean specific force),
// Phi and Qd by Van Loan, P at 10 Hz, a Joseph update at 1 Hz, then feedback and reset to zero.
// Optionally an NIS gate, as kf's filters have: an update whose NIS exceeds the chi-square
// quantile of its dimension is rejected and leaves P as it was. The propagation and the updates
// are compiled once each (article_filter.cpp, article_updates.cpp, in kf_hydrofoil_runs): inline,
// they made the article's run the costliest unit of the app to compile (61 s and 1.8 GB at -O3).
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

/// Phi and Qd of the error model over one step dt with F, G and Qc held (Van Loan, by
/// kf::discretize_van_loan): the filter's 10 Hz propagation and the error budget's
/// (runs/budget.hpp).
kf::discrete_model<error_model::size> discretize_error_model(
    const error_model::matrix& F, const error_model::noise_matrix& G,
    const kf::matrix<error_model::noise_size, error_model::noise_size>& Qc, double dt);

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
  void propagate(linearization_point p, double block = block_dt);

  /// The estimate of one update and the roll correction it implies, dtheta_total = x3 + k·x;
  /// when the gate rejected the update, accepted is false, x zero and P unchanged.
  struct estimate {
    state x = state::Zero();
    double dtheta_total = 0;
    bool accepted = true;
    double nis = std::numeric_limits<double>::quiet_NaN();  ///< zᵀ S⁻¹ z of the update
  };

  /// 1 Hz: GNSS + height update (Joseph form) at the point p.
  estimate update(const kf::vector<5>& z, const linearization_point& p);

  /// 1 Hz: GNSS + height + speed log, one joint update.
  estimate update(const kf::vector<5>& z, double z_log, const linearization_point& p);

  /// 1 Hz without a GNSS fix: the height pseudo-measurement alone, z_h = h^INS − 0.
  estimate update_height(double z_h, const linearization_point& p);

  /// 1 Hz without a GNSS fix, with the speed log: height and log, one joint update.
  estimate update_height(double z_h, double z_log, const linearization_point& p);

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

  /// The Joseph update of dimension M (1, 2, 5 or 6).
  template <int M>
  correction joseph(const kf::vector<M>& z, const kf::matrix<M, n>& H, const kf::matrix<M, M>& R);

  estimate finish(const correction& c, const linearization_point& p) const;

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
