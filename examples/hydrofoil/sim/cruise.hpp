// SPDX-License-Identifier: MIT
// A foil-borne cruise of any length, for soak runs: FAST's trajectory (scenario.hpp) is 1200 s
// long, so this is a racetrack patrol defined for every t ≥ 0 by periodic formulas — 18 m/s,
// foil-borne (Fo = 1) with B§2's foil-borne waves, straight legs joined by coordinated 180° turns —
// and its truth on the 100 Hz grid, walked by the same truth_walk as FAST's (scenario.hpp).
#pragma once

#include <cmath>

#include "hydrofoil/sim/scenario.hpp"
#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/shapes.hpp"

namespace hydrofoil {

/// The racetrack: every `period` seconds a straight leg of `leg` seconds at heading K0, a 180°
/// starboard turn of `turn` seconds (shape::P, the turns of FAST), the leg back and a second turn.
/// The two legs cancel and so do the two turns, so the track closes every lap and stays within a
/// 10 km of its start for any duration.
struct cruise_track {
  double U = 18.0;               ///< speed over ground [m/s], constant
  double K0 = 60.0 * deg;        ///< heading of the first leg [rad]
  double leg = 480.0;            ///< straight leg [s]
  double turn = 120.0;           ///< 180° turn [s]: peak rate 3°/s, bank 5.5° at 18 m/s
  double mean_trim = 0.5 * deg;  ///< foil-borne trim without the hump (B§2 at u ≫ 7 m/s)

  double period() const { return 2 * (leg + turn); }

  /// Heading and its rate at time t, in [0, 2 pi) (a compass heading: the model uses only its
  /// sine and cosine, and a heading that wraps keeps its rounding independent of the lap count).
  double K(double t) const {
    const double tau = t - period() * std::floor(t / period());
    const double turns = shape::P((tau - leg) / turn) + shape::P((tau - 2 * leg - turn) / turn);
    const double k = K0 + pi * turns;
    return k - 2 * pi * std::floor(k / (2 * pi));
  }
  double K_dot(double t) const {
    const double tau = t - period() * std::floor(t / period());
    return pi / turn *
           (shape::P_prime((tau - leg) / turn) + shape::P_prime((tau - 2 * leg - turn) / turn));
  }

  /// B§2's kinematics at time t, foil-borne: Fo = 1, so the waves are their foil-borne components.
  kinematics at(double t) const {
    kinematics k;
    k.t = t;
    k.u = U;
    k.u_dot = 0;
    k.Fo = jet{1.0, 0.0, 0.0};
    k.K = K(t);
    k.K_dot = K_dot(t);
    const jet pitch = pitch_wave.at(t, k.Fo);
    const jet roll = roll_wave.at(t, k.Fo);
    k.h = heave_wave.at(t, k.Fo);
    k.psi = mean_trim + pitch.x;
    k.psi_dot = pitch.x_dot;
    k.theta = std::atan(k.u * k.K_dot / g) + roll.x;  // the coordinated bank, as FAST's
    const double cK = std::cos(k.K), sK = std::sin(k.K);
    k.v = vec3{k.u * cK, k.h.x_dot, k.u * sK};
    k.v_dot = vec3{-k.u * k.K_dot * sK, k.h.x_ddot, k.u * k.K_dot * cK};
    return k;
  }
};

/// The truth of a cruise on the 100 Hz grid t_k = k dt_imu, by scenario.hpp's walk (as FAST's).
using cruise_truth = truth_walk<cruise_track>;

}  // namespace hydrofoil
