// SPDX-License-Identifier: MIT
// minimal_ukf: the fastest plain fixed-size UKF a user would write by hand, the baseline kf::ukf is
// measured against (docs/benchmarks.md). Additive noise, the scaled sigma points of kf's default
// scheme (merwe_scaled, α = 1, β = 2, κ = 0: 2N + 1 points at x ± √N Lᵢ, Wm₀ = 0, Wc₀ = 2,
// Wᵢ = 1/(2N)), fresh sigma points in the update, Eigen's LLT for the square root and the gain,
// P −= K S Kᵀ, and nothing else: no check of any input or output, no symmetrisation, states as
// plain vectors.
#pragma once

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <cmath>

namespace kf_bench {

template <class Process>
struct minimal_ukf {
  using state = typename Process::state;
  static constexpr int N = state::RowsAtCompileTime;
  static constexpr int points = 2 * N + 1;
  using covariance = Eigen::Matrix<double, N, N>;

  Process model;
  state x;
  covariance P;

  /// The sigma points of (x, P) as columns.
  Eigen::Matrix<double, N, points> sigma_points() const {
    const covariance L = P.llt().matrixL();
    const double c = std::sqrt(double(N));
    Eigen::Matrix<double, N, points> chi;
    chi.col(0) = x;
    for (int i = 0; i < N; ++i) {
      chi.col(1 + i) = x + c * L.col(i);
      chi.col(1 + N + i) = x - c * L.col(i);
    }
    return chi;
  }

  /// Σ Wᵢ vᵢ over the columns, with Wm₀ = 0 and Wᵢ = 1/(2N).
  template <int R>
  static Eigen::Matrix<double, R, 1> mean(const Eigen::Matrix<double, R, points>& X) {
    return X.template rightCols<2 * N>().rowwise().sum() / (2.0 * N);
  }

  /// Σ Wcᵢ aᵢ bᵢᵀ over the deviations, with Wc₀ = 2 and Wcᵢ = 1/(2N).
  template <int R, int C>
  static Eigen::Matrix<double, R, C> cross(const Eigen::Matrix<double, R, points>& A,
                                           const Eigen::Matrix<double, C, points>& B) {
    Eigen::Matrix<double, R, C> sum;
    sum.noalias() = A.template rightCols<2 * N>() * B.template rightCols<2 * N>().transpose();
    sum *= 1.0 / (2.0 * N);
    sum.noalias() += 2.0 * A.col(0) * B.col(0).transpose();
    return sum;
  }

  template <class Input>
  void predict(const Input& u, double dt) {
    const Eigen::Matrix<double, N, points> chi = sigma_points();
    Eigen::Matrix<double, N, points> X;
    for (int i = 0; i < points; ++i) X.col(i) = model.f(state(chi.col(i)), u, dt);
    const covariance Q = model.Q(x, u, dt);
    x = mean<N>(X);
    X.colwise() -= x;
    P = cross<N, N>(X, X) + Q;
  }

  template <class Measurement>
  void update(const Measurement& m, const typename Measurement::measurement& z) {
    constexpr int M = Measurement::measurement::RowsAtCompileTime;
    Eigen::Matrix<double, N, points> dX = sigma_points();
    Eigen::Matrix<double, M, points> dZ;
    for (int i = 0; i < points; ++i) dZ.col(i) = m.h(state(dX.col(i)));
    const Eigen::Matrix<double, M, 1> zhat = mean<M>(dZ);
    dZ.colwise() -= zhat;
    dX.colwise() -= x;
    const Eigen::Matrix<double, M, M> S = cross<M, M>(dZ, dZ) + m.R(x);
    const Eigen::Matrix<double, N, M> Pxz = cross<N, M>(dX, dZ);
    const Eigen::Matrix<double, N, M> K = S.llt().solve(Pxz.transpose()).transpose();
    x.noalias() += K * (z - zhat);
    P.noalias() -= K * S * K.transpose();
  }
};

}  // namespace kf_bench
