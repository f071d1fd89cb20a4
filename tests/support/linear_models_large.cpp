// SPDX-License-Identifier: MIT
// The larger linear test systems and exact Kalman filters the tests share (N = 6 and 13), compiled
// once for every test executable; the smaller ones are in linear_models.cpp.
#include "support/linear_models.hpp"

namespace kf::testing {

template struct random_linear_system<6, 3>;
template struct exact_kalman_filter<6, 3>;
template struct random_linear_system<13, 5>;
template struct exact_kalman_filter<13, 5>;

}  // namespace kf::testing
