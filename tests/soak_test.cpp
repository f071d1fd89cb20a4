// SPDX-License-Identifier: MIT
// The soak (docs/soak.md): hours of foil-borne hydrofoil cruise (sim/cruise.hpp's racetrack) at
// 100 Hz, one IMU sample per predict and the 1 Hz GNSS fix, per filter. At every GNSS epoch P must
// factor by Cholesky, be symmetric to 1e-12 relative, keep every sigma under a physical ceiling
// and, after the first hour, inside an envelope derived from that hour; the estimate must stay
// within 10 sigma of the truth. Then the same in float (kf_model/ins_model_float.hpp) for kf::ekf,
// kf::sr_ekf and kf::sr_ukf against the double EKF, recording where and when float breaks down.
//
// Length: KF_SOAK_HOURS; by default 2 h in optimised builds (the CI soak) and 0.1 h under the
// sanitizers; scripts/soak runs 24 h. Every case prints its report; with KF_SOAK_REPORT=<dir> it
// also writes it to <dir>/<case>.txt.
//
// This unit runs the four filters in double; soak_float.cpp the float ones (support/soak.hpp
// holds what they share).
#include "support/soak.hpp"

using namespace soak;

// ---------------------------------------------------------------------------------------------
TEST_CASE("soak: kf::ekf (analytic F) keeps P SPD, symmetric and every sigma bounded") {
  soak_double<kf::ekf<ins_model_analytic>>("ekf", "kf::ekf<ins_model_analytic>",
                                           cruise_world(1).model());
}

TEST_CASE("soak: kf::sr_ekf (analytic F) keeps P SPD, symmetric and every sigma bounded") {
  soak_double<kf::sr_ekf<ins_model_analytic>>("sr_ekf", "kf::sr_ekf<ins_model_analytic>",
                                              cruise_world(1).model());
}

TEST_CASE("soak: kf::ukf keeps P SPD, symmetric and every sigma bounded") {
  const ins_model_analytic m = cruise_world(1).model();
  soak_double<kf::ukf<ins_model>>("ukf", "kf::ukf<ins_model>", static_cast<const ins_model&>(m));
}

TEST_CASE("soak: kf::sr_ukf keeps P SPD, symmetric and every sigma bounded") {
  const ins_model_analytic m = cruise_world(1).model();
  soak_double<kf::sr_ukf<ins_model>>("sr_ukf", "kf::sr_ukf<ins_model>",
                                     static_cast<const ins_model&>(m));
}
