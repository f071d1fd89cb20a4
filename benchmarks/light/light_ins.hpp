// SPDX-License-Identifier: MIT
// A light 13-state INS, the benchmarks' second model (light_bench.cpp): cheap enough that the
// filter's own algebra, not the model, is what a duty cycle measures. Flat earth, NED, Euler
// angles with the small-roll kinematics, one Euler step per IMU sample at 100 Hz:
//   state  p (N, E, D) [m], v (N, E, D) [m/s], φ θ ψ [rad], gyro bias b_g (3) [rad/s],
//          forward accelerometer bias b_f [m/s²];
//   input  u = (ω_x, ω_y, ω_z, f_x, f_z): body rates [rad/s] and the forward and down specific
//          force [m/s²];
//   f      φ⁺ = φ + dt (ω_x − b_gx), θ⁺ = θ + dt (ω_y − b_gy), ψ⁺ = ψ + dt (ω_z − b_gz)/cos θ,
//          with a = f_x − b_f: v_N⁺ = v_N + dt a cos θ cos ψ, v_E⁺ = v_E + dt a cos θ sin ψ,
//          v_D⁺ = v_D + dt (f_z + g − a sin θ), p⁺ = p + dt v; the biases are random walks.
// Four sin/cos per step, the analytic F (I plus 15 entries, declared as its kf::sparsity), diagonal
// Q (white noise densities times dt, declared diagonal too), and the fix of a GNSS receiver:
// position and horizontal velocity, H a 5 × 13 selection, diagonal R. It is not the hydrofoil's
// physics, only its shape.
#pragma once

#include <cmath>

#include "kf/selection.hpp"
#include "kf/simd.hpp"
#include "kf/sparsity.hpp"
#include "kf/types.hpp"

namespace kf_bench {

struct light_ins {
  static constexpr int size = 13;
  using state = kf::vector<size>;
  using input = kf::vector<5>;
  using covariance = kf::matrix<size, size>;
  enum index : int { pN, pE, pD, vN, vE, vD, phi, theta, psi, bgx, bgy, bgz, bf };
  static constexpr double g = 9.81;

  // White-noise densities (a MEMS-grade IMU): angle random walk [rad/√s], velocity random walk
  // [m/s/√s], the biases' random walks [rad/s/√s, m/s²/√s], and a small position term that keeps
  // Q definite.
  double arw = 1e-3, vrw = 2e-2, gyro_bias_rw = 1e-5, accel_bias_rw = 1e-4, position_rw = 1e-3;

  // A template over the scalar, so that light_ins_batched runs it over SIMD lanes.
  template <class T>
  kf::vector<size, T> f(const kf::vector<size, T>& x, const input& u, double dt) const {
    using std::cos, std::sin;
    const T st = sin(x[theta]), ct = cos(x[theta]);
    const T sp = sin(x[psi]), cp = cos(x[psi]);
    const T a = u[3] - x[bf];
    kf::vector<size, T> next = x;
    next[phi] += dt * (u[0] - x[bgx]);
    next[theta] += dt * (u[1] - x[bgy]);
    next[psi] += dt * (u[2] - x[bgz]) / ct;
    next[vN] += dt * a * ct * cp;
    next[vE] += dt * a * ct * sp;
    next[vD] += dt * (u[4] + g - a * st);
    next[pN] += dt * x[vN];
    next[pE] += dt * x[vE];
    next[pD] += dt * x[vD];
    return next;
  }

  // F's nonzeros, as F below writes them (kf::ekf forms F P Fᵀ from these alone).
  static constexpr auto F_sparsity = kf::sparsity<size, size>::identity().with({{phi, bgx},
                                                                                {theta, bgy},
                                                                                {psi, theta},
                                                                                {psi, bgz},
                                                                                {vN, theta},
                                                                                {vN, psi},
                                                                                {vN, bf},
                                                                                {vE, theta},
                                                                                {vE, psi},
                                                                                {vE, bf},
                                                                                {vD, theta},
                                                                                {vD, bf},
                                                                                {pN, vN},
                                                                                {pE, vE},
                                                                                {pD, vD}});

  // Q is diagonal (Q below): kf::ekf and kf::ukf test its symmetry on no pair at all.
  static constexpr auto Q_sparsity = kf::sparsity<size, size>::identity();

  covariance F(const state& x, const input& u, double dt) const {
    const double st = std::sin(x[theta]), ct = std::cos(x[theta]);
    const double sp = std::sin(x[psi]), cp = std::cos(x[psi]);
    const double a = u[3] - x[bf];
    covariance F = covariance::Identity();
    F(phi, bgx) = -dt;
    F(theta, bgy) = -dt;
    F(psi, theta) = dt * (u[2] - x[bgz]) * st / (ct * ct);
    F(psi, bgz) = -dt / ct;
    F(vN, theta) = -dt * a * st * cp;
    F(vN, psi) = -dt * a * ct * sp;
    F(vN, bf) = -dt * ct * cp;
    F(vE, theta) = -dt * a * st * sp;
    F(vE, psi) = dt * a * ct * cp;
    F(vE, bf) = -dt * ct * sp;
    F(vD, theta) = -dt * a * ct;
    F(vD, bf) = dt * st;
    F(pN, vN) = dt;
    F(pE, vE) = dt;
    F(pD, vD) = dt;
    return F;
  }

  covariance Q(const state&, const input&, double dt) const {
    kf::vector<size> q;
    q << kf::vector<3>::Constant(position_rw * position_rw), kf::vector<3>::Constant(vrw * vrw),
        kf::vector<3>::Constant(arw * arw), kf::vector<3>::Constant(gyro_bias_rw * gyro_bias_rw),
        accel_bias_rw * accel_bias_rw;
    return covariance((dt * q).asDiagonal());
  }
};

/// The same model with f over all sigma points at once (kf/simd.hpp): kf::ukf and kf::sr_ukf
/// evaluate its 27 points four or eight at a time (AVX2, AVX-512) instead of one by one.
struct light_ins_batched : light_ins {
  template <int P>
  kf::matrix<size, P> f_batch(const kf::matrix<size, P>& points, const input& u, double dt) const {
    return kf::in_lanes(points, [&](const auto& x) { return f(x, u, dt); });
  }
};

/// The GNSS fix: position N, E, D and velocity N, E, with σ of 0.5 m and 0.1 m/s. Its H selects
/// the first five components, declared as the kf::selection it is (kf's filters gather instead of
/// multiplying); light_gnss_fix_dense writes it as the matrix a hand-written filter multiplies by.
struct light_gnss_fix {
  using state = light_ins::state;
  using measurement = kf::vector<5>;
  measurement h(const state& x) const { return x.head<5>(); }
  kf::selection<0, 1, 2, 3, 4> H(const state&) const { return {}; }
  kf::matrix<5, 5> R(const state&) const {
    return kf::vector<5>{0.25, 0.25, 0.25, 0.01, 0.01}.asDiagonal();
  }
};
struct light_gnss_fix_dense : light_gnss_fix {
  kf::matrix<5, light_ins::size> H(const state&) const {
    return kf::selection<0, 1, 2, 3, 4>::dense<light_ins::size>();
  }
};

}  // namespace kf_bench
