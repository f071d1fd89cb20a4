// SPDX-License-Identifier: MIT
// On a random stable linear-Gaussian system with N = 6 states and M = 3 measurements every
// variant equals the exact Kalman filter over 100 steps (the sizes 1 and 2 are in
// filters_exact_test.cpp). Part of filters_exact_test, one size per translation unit: g++'s compile
// time grows faster than linearly with the Eigen types a unit instantiates (docs/building.md).
#include "support/filter_variants.hpp"

TEST_CASE_TEMPLATE(
    "on a random stable linear-Gaussian system with N = 6, M = 3 every variant equals the "
    "exact Kalman filter over 100 steps",
    Variant, KF_ALL_VARIANTS) {
  kf::testing::check_equals_exact_kalman_filter<6, 3, Variant>(13);
}
