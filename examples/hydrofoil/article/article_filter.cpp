// SPDX-License-Identifier: MIT
// The article filter's 10 Hz propagation and the error model's discretisation by Van Loan
// (article_filter.hpp), compiled once; the updates are article_updates.cpp.
#include "hydrofoil/article/article_filter.hpp"

#include "hydrofoil/article/error_model.hpp"
#include "kf/discretize.hpp"

namespace hydrofoil {

kf::discrete_model<error_model::size> discretize_error_model(
    const error_model::matrix& F, const error_model::noise_matrix& G,
    const kf::matrix<error_model::noise_size, error_model::noise_size>& Qc, double dt) {
  return kf::discretize_van_loan(F, G, Qc, dt);
}

void article_filter::propagate(linearization_point p, double block) {
  if (W_count_ > 0) p.W = W_sum_ / static_cast<double>(W_count_);
  W_sum_.setZero();
  W_count_ = 0;
  const kf::discrete_model<n> d =
      discretize_error_model(model_.F(p), model_.G(p), model_.Qc(), block);
  P_ = d.Phi * P_ * d.Phi.transpose() + d.Qd;
  symmetrize();
}

}  // namespace hydrofoil
