// SPDX-License-Identifier: MIT
// The article filter's 1 Hz Joseph updates (article_filter.hpp), compiled once: four measurement
// dimensions (GNSS + height, + log; height alone, + log), each a fixed-size instance, make this
// the costliest unit of the app to compile, so it is one of its own.
#include <Eigen/Cholesky>
#include <cstddef>

#include "hydrofoil/article/article_filter.hpp"
#include "hydrofoil/article/error_model.hpp"

namespace hydrofoil {

template <int M>
article_filter::correction article_filter::joseph(const kf::vector<M>& z, const kf::matrix<M, n>& H,
                                                  const kf::matrix<M, M>& R) {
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

article_filter::estimate article_filter::finish(const correction& c,
                                                const linearization_point& p) const {
  return {c.x, c.x[error_model::dtheta] + model_.k(p).dot(c.x), c.accepted, c.nis};
}

article_filter::estimate article_filter::update(const kf::vector<5>& z,
                                                const linearization_point& p) {
  return finish(joseph<5>(z, error_model::H_gnss(), model_.R_gnss(p.phi)), p);
}

article_filter::estimate article_filter::update(const kf::vector<5>& z, double z_log,
                                                const linearization_point& p) {
  kf::vector<6> zz;
  zz << z, z_log;
  kf::matrix<6, n> H;
  H << error_model::H_gnss(), model_.H_log(p);
  kf::matrix<6, 6> R = kf::matrix<6, 6>::Zero();
  R.topLeftCorner<5, 5>() = model_.R_gnss(p.phi);
  R(5, 5) = model_.R_log();
  return finish(joseph<6>(zz, H, R), p);
}

article_filter::estimate article_filter::update_height(double z_h, const linearization_point& p) {
  return finish(joseph<1>(kf::vector<1>{z_h}, error_model::H_height(), R_height()), p);
}

article_filter::estimate article_filter::update_height(double z_h, double z_log,
                                                       const linearization_point& p) {
  kf::matrix<2, n> H;
  H << error_model::H_height(), model_.H_log(p);
  const kf::matrix<2, 2> R = kf::vector<2>{R_height()(0, 0), model_.R_log()}.asDiagonal();
  return finish(joseph<2>(kf::vector<2>{z_h, z_log}, H, R), p);
}

}  // namespace hydrofoil
