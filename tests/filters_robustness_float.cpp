// SPDX-License-Identifier: MIT
// The bad-input matrix in float (support/bad_input_matrix.hpp, docs/robustness.md): every case
// gets a typed status or std::invalid_argument in float too, with the guards' float defaults, and
// a model that throws leaves a float filter bitwise unchanged. Part of filters_robustness_test,
// in a translation unit of its own so that the float filters compile beside the double ones.
#include <string>

#include "support/bad_input_matrix.hpp"

using namespace kf::testing;

TEST_CASE(
    "in float, a model that throws in f, Q, h or R: every filter passes the exception on with x "
    "and P bitwise unchanged, and goes on as if it had not happened") {
  check_throwing_model<kf::ekf<faulty_process<float>>>(false);
  check_throwing_model<kf::ukf<faulty_process<float>>>(false);
  check_throwing_model<kf::sr_ekf<faulty_process<float>>>(false);
  check_throwing_model<kf::sr_ukf<faulty_process<float>>>(false);
  check_throwing_model<kf::sr_ukf<faulty_process<float>>>(true);
}

TEST_CASE(
    "in float, the bad-input matrix: every case gets a typed status or std::invalid_argument, "
    "leaves the filter bitwise unchanged, and matches the float table of docs/robustness.md") {
  const std::string table = render_bad_input_table<float>();
  check_filter_independent_rows(table);
  const std::string documented = documented_bad_input_table<float>();
  if (documented != table)
    MESSAGE("the float table as measured, for docs/robustness.md:\n" << table);
  CHECK(documented == table);
}
