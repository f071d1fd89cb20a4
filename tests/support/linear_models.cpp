// SPDX-License-Identifier: MIT
// The linear test systems and exact Kalman filters of the sizes the tests share, compiled once
// for every test executable (support/linear_models.hpp declares them `extern template`).
#include "support/linear_models.hpp"

#include <Eigen/SVD>

namespace kf::testing {

double spectral_norm(const Eigen::MatrixXd& G) {
  return Eigen::JacobiSVD<Eigen::MatrixXd>(G).singularValues()(0);
}

// The sizes up to 4 here, 6 and 13 in linear_models_large.cpp: two units that compile in
// parallel, each with fewer Eigen types (g++'s time grows faster than linearly with them).
template struct random_linear_system<1, 1>;
template struct exact_kalman_filter<1, 1>;
template struct random_linear_system<2, 1>;
template struct exact_kalman_filter<2, 1>;
template struct random_linear_system<4, 2>;
template struct exact_kalman_filter<4, 2>;

}  // namespace kf::testing
