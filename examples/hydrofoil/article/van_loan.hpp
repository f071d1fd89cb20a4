// SPDX-License-Identifier: MIT
// Exact discretisation of x' = F x + G w, E[w wᵀ] = Qc δ, over a step dt with F held constant:
// Phi = expm(F dt) and Qd = ∫ Phi(s) G Qc Gᵀ Phi(s)ᵀ ds by Van Loan's block exponential (1978).
// Written here because kf has no discretize header yet; fixed sizes only, no heap.
#pragma once

#include <Eigen/Core>
#include <algorithm>
#include <cmath>
#include <limits>

#include "kf/types.hpp"

namespace hydrofoil {

/// Matrix exponential of a fixed-size square matrix by scaling and squaring with a Taylor series:
/// A/2^s has 1-norm ≤ 1/2, the series is summed until a term is below ε of the sum (≤ 18 terms
/// for that norm), then squared s times.
template <int N>
kf::matrix<N, N> expm(const kf::matrix<N, N>& A) {
  using M = kf::matrix<N, N>;
  const double norm = A.cwiseAbs().colwise().sum().maxCoeff();
  int s = 0;
  if (norm > 0.5) s = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const M As = A * std::ldexp(1.0, -s);
  M term = M::Identity();
  M sum = M::Identity();
  constexpr double eps = std::numeric_limits<double>::epsilon();
  for (int k = 1; k <= 30; ++k) {
    term = (term * As) / static_cast<double>(k);
    sum += term;
    if (term.cwiseAbs().colwise().sum().maxCoeff() <=
        eps * sum.cwiseAbs().colwise().sum().maxCoeff())
      break;
  }
  for (int i = 0; i < s; ++i) sum = (sum * sum).eval();
  return sum;
}

/// The discrete transition and process-noise covariance of one step.
template <int N>
struct discrete_model {
  kf::matrix<N, N> Phi;
  kf::matrix<N, N> Qd;
};

/// Van Loan: expm([[−F, G Qc Gᵀ], [0, Fᵀ]] dt) = [[·, Phi⁻¹ Qd], [0, Phiᵀ]]. The exponential is
/// taken block by block (the augmented matrix stays block upper-triangular under products), by
/// the same scaling, Taylor series and squaring as expm: 4 products of N×N per term instead of
/// the 8 that one (2N)×(2N) product costs.
template <int N, int W>
discrete_model<N> discretize_van_loan(const kf::matrix<N, N>& F, const kf::matrix<N, W>& G,
                                      const kf::matrix<W, W>& Qc, double dt) {
  using M = kf::matrix<N, N>;
  auto norm1 = [](const M& X) { return X.cwiseAbs().colwise().sum().maxCoeff(); };
  // M = [[A, Q], [0, Bm]] with A = −F dt, Q = G Qc Gᵀ dt, Bm = Fᵀ dt.
  const M A0 = -F * dt;
  const M Q0 = G * Qc * G.transpose() * dt;
  // Upper bound of the block matrix's 1-norm, max(‖A‖, ‖Q‖ + ‖Bm‖): it only chooses s.
  const double norm = std::max(norm1(A0), norm1(Q0) + norm1(M(-A0.transpose())));
  int s = 0;
  if (norm > 0.5) s = static_cast<int>(std::ceil(std::log2(norm / 0.5)));
  const double scale = std::ldexp(1.0, -s);
  const M A = A0 * scale, Q = Q0 * scale, Bm = -A.transpose();
  M TA = M::Identity(), TX = M::Zero(), TB = M::Identity();  // the current term M^k/k!
  M EA = M::Identity(), EX = M::Zero(), EB = M::Identity();  // the partial sum
  constexpr double eps = std::numeric_limits<double>::epsilon();
  for (int k = 1; k <= 30; ++k) {
    const double inv_k = 1.0 / static_cast<double>(k);
    TX = ((TA * Q + TX * Bm) * inv_k).eval();  // [[TA, TX], [0, TB]] [[A, Q], [0, Bm]] / k
    TA = ((TA * A) * inv_k).eval();
    TB = ((TB * Bm) * inv_k).eval();
    EA += TA;
    EX += TX;
    EB += TB;
    const double term = std::max(norm1(TA), norm1(TX) + norm1(TB));
    if (term <= eps * std::max(norm1(EA), norm1(EX) + norm1(EB))) break;
  }
  for (int i = 0; i < s; ++i) {  // [[EA, EX], [0, EB]]² = [[EA², EA EX + EX EB], [0, EB²]]
    EX = (EA * EX + EX * EB).eval();
    EA = (EA * EA).eval();
    EB = (EB * EB).eval();
  }
  discrete_model<N> d;
  d.Phi = EB.transpose();
  d.Qd = d.Phi * EX;
  d.Qd = (0.5 * (d.Qd + d.Qd.transpose())).eval();  // symmetric to rounding
  return d;
}

}  // namespace hydrofoil
