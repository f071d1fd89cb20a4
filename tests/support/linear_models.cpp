// SPDX-License-Identifier: MIT
// The linear test systems and exact Kalman filters of the sizes the tests share, compiled once
// for every test executable (support/linear_models.hpp declares them `extern template`).
#include "support/linear_models.hpp"

#include <Eigen/SVD>

namespace kf::testing {

double spectral_norm(const Eigen::MatrixXd& G) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(G).singularValues()(0);
}

#define KF_TESTING_INSTANTIATE(N, M)          \
  template struct random_linear_system<N, M>; \
  template struct exact_kalman_filter<N, M>;
KF_TESTING_LINEAR_SIZES(KF_TESTING_INSTANTIATE)
#undef KF_TESTING_INSTANTIATE

}  // namespace kf::testing
