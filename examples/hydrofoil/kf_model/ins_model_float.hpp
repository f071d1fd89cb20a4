// SPDX-License-Identifier: MIT
// The hydrofoil AHRS/INS in single precision, for kf's filters over float. ins_model's state is
// kf::vector<13> of double and its f is written for double inputs (Eigen does not mix double and
// float in one expression), so this is a float model around ins_model_analytic: its state, F, Q,
// R, h and every operation of the filter are float; f, F and Q are evaluated by
// ins_model_analytic in double from the float state and rounded to float, as a model that rounds
// only its outputs would give them.
//
// A float state x_f stands for the double state x = origin + scale ∘ x_f (float_frame):
//  - absolute (origin 0, scale 1): ins_model's own states. At phi = 60° a float's spacing is
//    1.2e-7 rad (0.76 m) while one 100 Hz step at 18 m/s moves the latitude by at most 2.8e-8 rad,
//    so f(x) rounds back to x and the position stops between fixes.
//  - local (the position relative to the start): on sim/cruise.hpp's racetrack the offsets stay
//  below
//    3e-3 rad, where a float resolves 2.3e-10 rad (1.5 mm).
//  - scaled (local, and every state in units of its initial sigma): Q's entries then span 4
//    decades instead of 10, which a float factorisation of Q keeps (docs/soak.md: kf's PSD square
//    root drops pivots below 4N·ε times Q's largest diagonal, in float the bias random walks).
#pragma once

#include <cmath>

#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/kf_model/measurements.hpp"
#include "hydrofoil/sim/sensors.hpp"
#include "kf/types.hpp"

namespace hydrofoil {

/// The map between a float state and ins_model's double state: x = origin + scale ∘ x_f.
struct float_frame {
  static constexpr int size = ins_model::size;
  using state_f = kf::vector<size, float>;
  using covariance_f = kf::matrix<size, size, float>;

  ins_model::state origin = ins_model::state::Zero();
  ins_model::state scale = ins_model::state::Ones();

  /// ins_model's own states, rounded to float.
  static float_frame absolute() { return {}; }
  /// Latitude and longitude relative to those of x0.
  static float_frame local(const ins_model::state& x0) {
    float_frame fr;
    fr.origin[ins_model::phi] = x0[ins_model::phi];
    fr.origin[ins_model::lambda] = x0[ins_model::lambda];
    return fr;
  }
  /// local, with every state in units of its initial sigma sqrt(P0_ii).
  static float_frame scaled(const ins_model::state& x0, const ins_model::covariance& P0) {
    float_frame fr = local(x0);
    fr.scale = P0.diagonal().cwiseSqrt();
    return fr;
  }

  ins_model::state to_double(const state_f& x) const {
    return origin + scale.cwiseProduct(x.cast<double>());
  }
  state_f to_float(const ins_model::state& x) const {
    return (x - origin).cwiseQuotient(scale).cast<float>();
  }
  /// P_f = D⁻¹ P D⁻¹ with D = diag(scale), rounded to float (also F's D⁻¹ F D, see below).
  covariance_f covariance_to_float(const ins_model::covariance& P) const {
    const ins_model::state s = scale.cwiseInverse();
    return (s.asDiagonal() * P * s.asDiagonal()).cast<float>();
  }
  ins_model::covariance covariance_to_double(const covariance_f& P) const {
    return scale.asDiagonal() * P.cast<double>() * scale.asDiagonal();
  }
  /// The Jacobian of the float f: D⁻¹ F D.
  covariance_f jacobian_to_float(const ins_model::covariance& F) const {
    return (scale.cwiseInverse().asDiagonal() * F * scale.asDiagonal()).cast<float>();
  }
};

/// ins_model_analytic over float in a float_frame.
struct ins_model_float {
  static constexpr int size = ins_model::size;
  using state = float_frame::state_f;
  using covariance = float_frame::covariance_f;
  using input = imu_block;

  ins_model_analytic model;
  float_frame frame;

  state f(const state& x, const imu_block& u, float dt) const {
    return frame.to_float(model.f(frame.to_double(x), u, static_cast<double>(dt)));
  }
  covariance F(const state& x, const imu_block& u, float dt) const {
    return frame.jacobian_to_float(model.F(frame.to_double(x), u, static_cast<double>(dt)));
  }
  covariance Q(const state& x, const imu_block& u, float dt) const {
    return frame.covariance_to_float(model.Q(frame.to_double(x), u, static_cast<double>(dt)));
  }
  /// f, F and Q from one block start (ins_model_analytic::linearize), each rounded to float.
  kf::transition<size, float> linearize(const state& x, const imu_block& u, float dt) const {
    const kf::transition<size> t = model.linearize(frame.to_double(x), u, static_cast<double>(dt));
    return {frame.to_float(t.x), frame.jacobian_to_float(t.F), frame.covariance_to_float(t.Q)};
  }
};

/// gnss_fix_measurement in a float_frame: z_f = (z − origin) / scale componentwise at the
/// measured states [v_N, v_E, phi, h, lambda], h the selection of those float states, R_f = D⁻¹ R
/// D⁻¹ of the double model.
struct gnss_fix_measurement_float {
  using state = float_frame::state_f;
  using measurement = kf::vector<5, float>;
  static constexpr int measured[5] = {ins_model::vN, ins_model::vE, ins_model::phi, ins_model::h,
                                      ins_model::lambda};

  gnss_fix_measurement fix;
  float_frame frame;

  measurement h(const state& x) const {
    measurement z;
    for (int i = 0; i < 5; ++i) z[i] = x[measured[i]];
    return z;
  }
  kf::matrix<5, ins_model::size, float> H(const state&) const {
    kf::matrix<5, ins_model::size, float> m = kf::matrix<5, ins_model::size, float>::Zero();
    for (int i = 0; i < 5; ++i) m(i, measured[i]) = 1.0f;
    return m;
  }
  kf::matrix<5, 5, float> R(const state& x) const {
    const kf::matrix<5, 5> R = fix.R(frame.to_double(x));
    kf::matrix<5, 5, float> out;
    for (int i = 0; i < 5; ++i)
      for (int j = 0; j < 5; ++j)
        out(i, j) =
            static_cast<float>(R(i, j) / (frame.scale[measured[i]] * frame.scale[measured[j]]));
    return out;
  }
  /// The fix as this model measures it.
  measurement from(const gnss_sample& z) const {
    const gnss_fix_measurement::measurement d = gnss_fix_measurement::from(z);
    measurement out;
    for (int i = 0; i < 5; ++i)
      out[i] = static_cast<float>((d[i] - frame.origin[measured[i]]) / frame.scale[measured[i]]);
    return out;
  }
};

}  // namespace hydrofoil
