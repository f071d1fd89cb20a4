// SPDX-License-Identifier: MIT
// From a continuous-time linear(ised) model dx = A x dt + G dw, E[dw dwᵀ] = Qc dt, to the discrete
// transition Φ and process noise Qd over a step dt, so that users can state Q the way physics
// gives it (a spectral density) and get the Q a filter needs.
#pragma once

#include <Eigen/Core>
#include <type_traits>

#include "kf/detail/expm.hpp"
#include "kf/types.hpp"

namespace kf {

namespace detail {
/// Checks the shapes of (A, G, Qc) once for both discretisations: A is N × N, G is N × W, Qc is
/// W × W, all fixed-size and of one scalar. Matrices or Eigen expressions are accepted.
template <class DA, class DG, class DQ>
struct continuous_model_shape {
  static constexpr int n = DA::RowsAtCompileTime;
  static constexpr int w = DG::ColsAtCompileTime;
  using scalar = typename DA::Scalar;
  static_assert(n > 0 && DA::ColsAtCompileTime == n,
                "kf::discretize: A must be a fixed-size square N × N matrix");
  static_assert(DG::RowsAtCompileTime == n && w > 0,
                "kf::discretize: G must be a fixed-size N × W matrix (N the rows of A)");
  static_assert(DQ::RowsAtCompileTime == w && DQ::ColsAtCompileTime == w,
                "kf::discretize: Qc must be a fixed-size W × W matrix (W the columns of G)");
  static_assert(std::is_same_v<typename DG::Scalar, scalar> &&
                    std::is_same_v<typename DQ::Scalar, scalar>,
                "kf::discretize: A, G and Qc must have the same scalar type");
};
}  // namespace detail

/// The discrete model x_{k+1} = Φ x_k + w_k, w_k ~ N(0, Qd).
template <int N, class Scalar = double>
struct discrete_model {
  matrix<N, N, Scalar> Phi;  ///< Φ, the state transition over dt
  matrix<N, N, Scalar> Qd;   ///< Qd, the covariance of the discrete process noise w_k
};

/// First order in dt (returns a kf::discrete_model<N, Scalar>): Φ = I + A dt, Qd = G Qc Gᵀ dt.
/// Cheap, and good when ‖A‖ dt ≪ 1; both are the exact results truncated after the O(dt) term, so
/// their error is O(dt²).
template <class DA, class DG, class DQ>
auto discretize_first_order(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DG>& G,
                            const Eigen::MatrixBase<DQ>& Qc, typename DA::Scalar dt) {
  using shape = detail::continuous_model_shape<DA, DG, DQ>;
  using Scalar = typename shape::scalar;
  constexpr int N = shape::n;
  discrete_model<N, Scalar> d;
  d.Phi = matrix<N, N, Scalar>::Identity() + A * dt;
  d.Qd = G * Qc * G.transpose() * dt;
  return d;
}

/// Exact for constant A, G, Qc over the step (returns a kf::discrete_model<N, Scalar>). The method
/// is C. F. Van Loan's ("Computing integrals involving the matrix exponential", IEEE Trans.
/// Automatic Control 23(3), 1978):
///
///     C = exp([[−A, G Qc Gᵀ], [0, Aᵀ]] dt) = [[·, C₁₂], [0, C₂₂]],
///     Φ = C₂₂ᵀ = e^{A dt},   Qd = Φ C₁₂ = ∫₀^dt e^{A s} G Qc Gᵀ e^{Aᵀ s} ds.
///
/// Qd is symmetrised, (Qd + Qdᵀ)/2, since rounding leaves it slightly asymmetric and a filter
/// needs an exactly symmetric covariance. The 2N × 2N exponential is fixed-size: no heap.
template <class DA, class DG, class DQ>
auto discretize_van_loan(const Eigen::MatrixBase<DA>& A, const Eigen::MatrixBase<DG>& G,
                         const Eigen::MatrixBase<DQ>& Qc, typename DA::Scalar dt) {
  using shape = detail::continuous_model_shape<DA, DG, DQ>;
  using Scalar = typename shape::scalar;
  constexpr int N = shape::n;
  matrix<2 * N, 2 * N, Scalar> M;
  M.template topLeftCorner<N, N>() = -A * dt;
  M.template topRightCorner<N, N>() = G * Qc * G.transpose() * dt;
  M.template bottomLeftCorner<N, N>().setZero();
  M.template bottomRightCorner<N, N>() = A.transpose() * dt;
  const matrix<2 * N, 2 * N, Scalar> C = detail::expm(M);

  discrete_model<N, Scalar> d;
  d.Phi = C.template bottomRightCorner<N, N>().transpose();
  const matrix<N, N, Scalar> Qd = d.Phi * C.template topRightCorner<N, N>();
  d.Qd = Scalar(0.5) * (Qd + Qd.transpose());
  return d;
}

}  // namespace kf
