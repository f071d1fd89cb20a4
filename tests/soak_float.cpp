// SPDX-License-Identifier: MIT
// The soak in float (docs/soak.md): kf::ekf, kf::sr_ekf and kf::sr_ukf on the float hydrofoil model
// (kf_model/ins_model_float.hpp) against their double twins and the double EKF over the soak's
// hours of cruise, recording where and when float breaks down, and why the float model keeps the
// position local and the states scaled. The double soak is soak_test.cpp; support/soak.hpp holds
// what they share.
#include "support/soak.hpp"

using namespace soak;

// ---------------------------------------------------------------------------------------------
TEST_CASE("soak in float: kf::ekf against the double EKF") {
  soak_float<kf::ekf<ins_model_float>, kf::ekf<ins_model_analytic>>(
      "float_ekf", "kf::ekf<ins_model_float>", "kf::ekf<ins_model_analytic>",
      cruise_world(1).model(), ekf_float_life);
}

TEST_CASE("soak in float: kf::sr_ekf against its double twin and the double EKF") {
  soak_float<kf::sr_ekf<ins_model_float>, kf::sr_ekf<ins_model_analytic>>(
      "float_sr_ekf", "kf::sr_ekf<ins_model_float>", "kf::sr_ekf<ins_model_analytic>",
      cruise_world(1).model(), sr_ekf_float_life);
}

TEST_CASE("soak in float: kf::sr_ukf against its double twin and the double EKF") {
  const ins_model_analytic m = cruise_world(1).model();
  soak_float<kf::sr_ukf<ins_model_float>, kf::sr_ukf<ins_model>>(
      "float_sr_ukf", "kf::sr_ukf<ins_model_float>", "kf::sr_ukf<ins_model>",
      static_cast<const ins_model&>(m), sr_ukf_float_life);
}

TEST_CASE("float frames: why the float model keeps the position local and the states scaled") {
  cruise_world w(1);
  const ins_model_analytic model = w.model();
  const state x0 = w.x0();
  const covariance P0 = w.P0();
  const imu_block b = w.step();
  std::string s = "== float frames: one 100 Hz step and one factor of Q in float\n";

  // One 100 Hz step moves the latitude by v_N dt / R, under half a float's spacing at 60°.
  const double step = std::abs(x0[ix::vN]) * dt_imu / R_earth;
  const float phi_f = static_cast<float>(phi0);
  const double spacing = static_cast<double>(std::nextafter(phi_f, 2.0f) - phi_f);
  CHECK(step < 0.5 * spacing);
  const ins_model_float absolute{model, float_frame::absolute()};
  const ins_model_float local{model, float_frame::local(x0)};
  const auto xa = absolute.frame.to_float(x0);
  const auto xl = local.frame.to_float(x0);
  const bool lost = absolute.f(xa, b, 0.01f)[ix::phi] == xa[ix::phi];
  const bool kept = local.f(xl, b, 0.01f)[ix::phi] != xl[ix::phi];
  CHECK(lost);
  CHECK(kept);
  s += format(
      "   latitude step %.3g rad, float spacing at 60 deg %.3g rad: absolute frame %s, local "
      "frame %s\n",
      step, spacing, lost ? "loses it" : "keeps it", kept ? "keeps it" : "loses it");

  // kf's PSD square root of Q in float. In SI units the bias random walks (3e-18 … 1e-13) lie 5 to
  // 10 decades under the velocity noise (4e-8); in the scaled frame every diagonal survives.
  auto factor_report = [&](const char* frame, const ins_model_float& m, bool require_all) {
    const kf::matrix<n, n, float> Q = m.Q(m.frame.to_float(x0), b, 0.01f);
    const auto L = kf::detail::psd_square_root(Q);
    REQUIRE(L.has_value());
    const kf::matrix<n, n, float> LLt = *L * L->transpose();
    s += format("   %-6s frame, float sqrt(Q) keeps Q_ii:", frame);
    for (int i = 0; i < n; ++i) {
      if (Q(i, i) == 0.0f) continue;
      const bool ok = std::abs(LLt(i, i) - Q(i, i)) <= 1e-3f * Q(i, i);
      s += format(" %s %s", state_names[i], ok ? "yes" : "NO");
      if (require_all) {
        CAPTURE(state_names[i]);
        CHECK(ok);
      }
    }
    s += "\n";
  };
  factor_report("local", local, false);
  factor_report("scaled", ins_model_float{model, float_frame::scaled(x0, P0)}, true);
  publish("float_frames", s);
}
