// SPDX-License-Identifier: MIT
// minimal_ekf: the fastest plain fixed-size EKF a user would write by hand, the baseline kf::ekf is
// measured against (docs/benchmarks.md). Fixed-size Eigen, noalias products, the gain from an LLT
// solve, the short-form update P −= K (H P), and nothing else: no check of any input or output,
// no symmetrisation, no Joseph form. It runs the same model functions as kf's filters: the
// process's joint linearize(x, u, dt) when it has one (f, F and Q from one evaluation, as kf::ekf
// uses it), else f, F and Q.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>

#include "kf/concepts.hpp"

namespace kf_bench {

template <class Process>
struct minimal_ekf {
  using state = typename Process::state;
  static constexpr int N = state::RowsAtCompileTime;
  using covariance = Eigen::Matrix<double, N, N>;

  Process model;
  state x;
  covariance P;

  template <class Input>
  void predict(const Input& u, double dt) {
    covariance FP;
    if constexpr (kf::has_joint_linearization<Process>) {
      const auto step = model.linearize(x, u, dt);
      x = step.x;
      FP.noalias() = step.F * P;
      P = step.Q;
      P.noalias() += FP * step.F.transpose();
    } else {
      const covariance F = model.F(x, u, dt);
      P = model.Q(x, u, dt);
      x = model.f(x, u, dt);
      FP.noalias() = F * P;
      P.noalias() += FP * F.transpose();
    }
  }

  template <class Measurement>
  void update(const Measurement& m, const typename Measurement::measurement& z) {
    constexpr int M = Measurement::measurement::RowsAtCompileTime;
    const Eigen::Matrix<double, M, N> H = m.H(x);
    Eigen::Matrix<double, N, M> PHt;
    PHt.noalias() = P * H.transpose();
    Eigen::Matrix<double, M, M> S = m.R(x);
    S.noalias() += H * PHt;
    const Eigen::Matrix<double, N, M> K = S.llt().solve(PHt.transpose()).transpose();
    x.noalias() += K * (z - m.h(x));
    P.noalias() -= K * PHt.transpose();
  }
};

}  // namespace kf_bench
