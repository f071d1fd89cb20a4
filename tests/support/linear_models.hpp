// SPDX-License-Identifier: MIT
// Linear-Gaussian test systems and the exact Kalman filter written the textbook way (standard
// form, explicit inverse), as the independent reference every kf variant must reproduce.
#pragma once

#include <Eigen/Dense>
#include <kf/random.hpp>
#include <kf/types.hpp>

namespace kf::testing {

/// x_{k+1} = A x_k + w, w ~ N(0, Qd): a process model with an analytic Jacobian.
template <int N, class Scalar = double>
struct linear_process {
  using state = vector<N, Scalar>;
  matrix<N, N, Scalar> A = matrix<N, N, Scalar>::Identity();
  matrix<N, N, Scalar> Qd = matrix<N, N, Scalar>::Identity();

  state f(const state& x, Scalar) const { return A * x; }
  matrix<N, N, Scalar> F(const state&, Scalar) const { return A; }
  matrix<N, N, Scalar> Q(const state&, Scalar) const { return Qd; }
};

/// z = H x + v, v ~ N(0, Rm).
template <int N, int M, class Scalar = double>
struct linear_measurement {
  using state = vector<N, Scalar>;
  using measurement = vector<M, Scalar>;
  matrix<M, N, Scalar> Hm = matrix<M, N, Scalar>::Zero();
  matrix<M, M, Scalar> Rm = matrix<M, M, Scalar>::Identity();

  measurement h(const state& x) const { return Hm * x; }
  matrix<M, N, Scalar> H(const state&) const { return Hm; }
  matrix<M, M, Scalar> R(const state&) const { return Rm; }
};

template <int Rows, int Cols>
matrix<Rows, Cols> random_matrix(random_generator& rng) {
  matrix<Rows, Cols> m;
  for (int j = 0; j < Cols; ++j)
    for (int i = 0; i < Rows; ++i) m(i, j) = rng.normal();
  return m;
}

/// A random symmetric positive definite matrix, B Bᵀ / N + I with B standard normal: its
/// eigenvalues lie in [1, ~5], so it is well-conditioned at every size.
template <int N>
matrix<N, N> random_spd(random_generator& rng) {
  const matrix<N, N> B = random_matrix<N, N>(rng);
  return B * B.transpose() / N + matrix<N, N>::Identity();
}

/// A random stable system: A with spectral norm 0.95 (so the covariance stays bounded over the
/// run), Q and R well-conditioned SPD, H dense; with the lower Cholesky factors of Q and R that
/// simulate its noise.
template <int N, int M>
struct random_linear_system {
  linear_process<N> process;
  linear_measurement<N, M> measurement;
  vector<N> x0;
  matrix<N, N> P0;
  matrix<N, N> sqrt_Qd;  ///< lower, Qd = sqrt_Qd sqrt_Qdᵀ
  matrix<M, M> sqrt_Rm;  ///< lower, Rm = sqrt_Rm sqrt_Rmᵀ

  explicit random_linear_system(std::uint64_t seed);
};

/// The exact Kalman filter: x⁻ = A x, P⁻ = A P Aᵀ + Q; K = P⁻Hᵀ(H P⁻ Hᵀ + R)⁻¹,
/// x = x⁻ + K(z − H x⁻), P = (I − K H) P⁻ (standard form, explicit inverse: a computation
/// independent of kf's).
template <int N, int M>
struct exact_kalman_filter {
  vector<N> x;
  matrix<N, N> P;

  void predict(const linear_process<N>& p);
  void update(const linear_measurement<N, M>& m, const vector<M>& z);
};

// The members are defined out of the classes, so that `extern template` below keeps every test
// file from compiling them again: Eigen's SVD, LU and Cholesky are among the slowest templates a
// compiler meets, and the sizes the tests share are compiled once, in support/linear_models.cpp and
// linear_models_large.cpp.

#ifndef KF_TESTING_HEAP_ACCOUNTING
/// The largest singular value of a square matrix (compiled once, in support/linear_models.cpp).
double spectral_norm(const Eigen::MatrixXd& G);
#else
namespace {
// A heap-accounting test computes it itself, so that it never needs the library's object.
inline double spectral_norm(const Eigen::MatrixXd& G) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(G).singularValues()(0);
}
}  // namespace
#endif

template <int N, int M>
random_linear_system<N, M>::random_linear_system(std::uint64_t seed) {
  random_generator rng(seed);
  const matrix<N, N> G = random_matrix<N, N>(rng);
  process.A = 0.95 / spectral_norm(G) * G;
  const matrix<N, N> B = random_matrix<N, N>(rng);
  process.Qd = 0.1 * B * B.transpose() / N + 0.01 * matrix<N, N>::Identity();
  measurement.Hm = random_matrix<M, N>(rng);
  const matrix<M, M> C = random_matrix<M, M>(rng);
  measurement.Rm = 0.5 * C * C.transpose() / M + 0.1 * matrix<M, M>::Identity();
  x0 = random_matrix<N, 1>(rng);
  const matrix<N, N> D = random_matrix<N, N>(rng);
  P0 = D * D.transpose() / N + matrix<N, N>::Identity();
  sqrt_Qd = process.Qd.llt().matrixL();
  sqrt_Rm = measurement.Rm.llt().matrixL();
}

template <int N, int M>
void exact_kalman_filter<N, M>::predict(const linear_process<N>& p) {
  x = p.A * x;
  P = p.A * P * p.A.transpose() + p.Qd;
}

template <int N, int M>
void exact_kalman_filter<N, M>::update(const linear_measurement<N, M>& m, const vector<M>& z) {
  const matrix<M, M> S = m.Hm * P * m.Hm.transpose() + m.Rm;
  const matrix<N, M> K = P * m.Hm.transpose() * S.inverse();
  x = x + K * (z - m.Hm * x);
  P = (matrix<N, N>::Identity() - K * m.Hm) * P;
  P = (0.5 * (P + P.transpose())).eval();
}

#define KF_TESTING_LINEAR_SIZES(X) X(1, 1) X(2, 1) X(4, 2) X(6, 3) X(13, 5)
// A heap-accounting test (support/heap_accounting.hpp) compiles its own: it must not link the
// library's object, whose Eigen has no allocation check (see tests/CMakeLists.txt), so nothing
// in it may refer to the library.
#ifndef KF_TESTING_HEAP_ACCOUNTING
#define KF_TESTING_EXTERN(N, M)                      \
  extern template struct random_linear_system<N, M>; \
  extern template struct exact_kalman_filter<N, M>;
KF_TESTING_LINEAR_SIZES(KF_TESTING_EXTERN)
#undef KF_TESTING_EXTERN
#endif

}  // namespace kf::testing
