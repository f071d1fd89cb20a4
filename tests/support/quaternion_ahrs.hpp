// SPDX-License-Identifier: MIT
// The quaternion AHRS of kf's manifold tests and benchmarks (docs/writing-a-model.md, "States on
// manifolds"): attitude and gyro bias stored in 7 numbers with a 6-dimensional error, the gyro as
// the input, an accelerometer and a magnetometer as measurements, and a simulated rotating body
// that produces their readings from a known truth.
#pragma once

#include <cmath>
#include <kf/manifold.hpp>
#include <kf/random.hpp>
#include <kf/so3.hpp>
#include <kf/types.hpp>

namespace kf::testing {

using quaternion = kf::vector<4>;

// The model: attitude q (body to world, Hamilton, w first) and gyro bias b. The error is
// δ = (δθ, δb) with q = q̂ ⊗ exp(δθ) (a rotation in the body frame) and b = b̂ + δb. The gyro's
// rate ω̃ is the input: q' = q ⊗ exp((ω̃ − b) dt), b' = b.
struct quaternion_ahrs : kf::manifold<kf::unit_quaternion, kf::euclidean<3>> {
  // From kf::manifold: state = kf::vector<7> (q, then b in rad/s), tangent = kf::vector<6>
  // (δθ in rad, body frame; δb), and boxplus, boxminus piece by piece.
  using input = kf::vector<3>;  // the gyro's angular rate (rad/s)

  double gyro_noise = 2e-3;  // angle random walk, rad/s/√Hz
  double bias_walk = 1e-4;   // rate random walk of the bias, rad/s²/√Hz

  template <class T>
  kf::vector<7, T> f(const kf::vector<7, T>& x, const input& rate, double dt) const {
    const kf::vector<3, T> turn = (rate.cast<T>() - x.template tail<3>()) * dt;
    kf::vector<7, T> next;
    next.template head<4>() = kf::so3::normalized(
        kf::so3::multiply(kf::vector<4, T>(x.template head<4>()), kf::so3::exp(turn)));
    next.template tail<3>() = x.template tail<3>();
    return next;
  }
  // First-order discretisation of white rate noise and a bias random walk: the angle error gains
  // σ_g² dt per step, the bias σ_b² dt.
  kf::matrix<6, 6> Q(const state&, const input&, double dt) const {
    kf::matrix<6, 6> noise = kf::matrix<6, 6>::Zero();
    noise.diagonal() << kf::vector<3>::Constant(gyro_noise * gyro_noise * dt),
        kf::vector<3>::Constant(bias_walk * bias_walk * dt);
    return noise;
  }
};

// A known world vector seen in the body frame, z = R(q)ᵀ v + noise: the accelerometer at rest
// (the reaction to gravity, world z up) or the magnetometer (the local field).
struct body_vector {
  using state = kf::vector<7>;
  using measurement = kf::vector<3>;
  kf::vector<3> world;
  double sigma;
  template <class T>
  kf::vector<3, T> h(const kf::vector<7, T>& x) const {
    const kf::vector<4, T> q = x.template head<4>();
    return kf::so3::rotate(kf::so3::conjugate(q), kf::vector<3, T>(world.cast<T>()));
  }
  kf::matrix<3, 3> R(const state&) const { return sigma * sigma * kf::matrix<3, 3>::Identity(); }
};

const inline body_vector accelerometer{kf::vector<3>{0.0, 0.0, 9.81}, 0.05};
const inline body_vector magnetometer{kf::vector<3>{0.22, 0.0, -0.42}, 0.004};

// The simulated body: a rate that turns it about all three axes, the gyro's bias walking, and
// the sensors with the models' noise. One step is the filters' dt.
struct rotating_body {
  double dt = 0.01;
  quaternion q = quaternion{1, 0, 0, 0};
  kf::vector<3> bias{0.02, -0.01, 0.015};
  double t = 0;

  kf::vector<3> rate() const {
    return {0.6 * std::sin(0.5 * t), 0.4 * std::cos(0.3 * t), 0.3 + 0.2 * std::sin(0.11 * t)};
  }
  // Advances the truth one step and returns the gyro reading over it: the rate the discrete model
  // integrates, plus the bias, plus white noise of density σ_g (standard deviation σ_g/√dt).
  kf::vector<3> step(const quaternion_ahrs& model, kf::random_generator& rng) {
    const kf::vector<3> w = rate();
    const kf::vector<3> noise{rng.normal(), rng.normal(), rng.normal()};
    const kf::vector<3> reading = w + bias + noise * (model.gyro_noise / std::sqrt(dt));
    // The truth turns by exactly what the model integrates from the reading, less its noise.
    q = kf::so3::normalized(kf::so3::multiply(q, kf::so3::exp(kf::vector<3>(w * dt))));
    bias +=
        kf::vector<3>{rng.normal(), rng.normal(), rng.normal()} * (model.bias_walk * std::sqrt(dt));
    t += dt;
    return reading;
  }
  kf::vector<3> sense(const body_vector& sensor, kf::random_generator& rng) const {
    const kf::vector<3> noise{rng.normal(), rng.normal(), rng.normal()};
    return kf::so3::rotate(kf::so3::conjugate(q), sensor.world) + sensor.sigma * noise;
  }
  kf::vector<7> x() const {
    kf::vector<7> out;
    out << q, bias;
    return out;
  }
};

}  // namespace kf::testing
