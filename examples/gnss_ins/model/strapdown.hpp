// SPDX-License-Identifier: MIT
// The strapdown INS as one kf manifold model: a unit-quaternion attitude with its error in the
// tangent space, NED velocity, position on the local chart, and the accelerometer and gyro biases.
// The IMU sample is the process input. kf::ekf, kf::ukf, kf::sr_ekf and kf::sr_ukf run it
// unchanged; the EKFs get F by automatic differentiation through f and the model's ⊞, ⊟.
//
// State (16 numbers) and error (15), docs/gnss-ins.md, "The model":
//   q     attitude, body (forward-right-down) to NED, Hamilton (w, x, y, z); error δθ, a
//         rotation in the body frame: q = q̂ ⊗ exp(δθ)
//   v     velocity of the IMU over the Earth, NED (m/s)
//   p     position of the IMU on the local chart: metres north, east, up (earth/wgs84.hpp)
//   b_a   accelerometer bias, body frame (m/s²)
//   b_g   gyro bias, body frame (rad/s)
// and with scale factors (strapdown_model<true>: 22 numbers, error 21)
//   s_a   accelerometer scale factor errors, per axis (the sensor reads (1 + s_a) f + b_a)
//   s_g   gyro scale factor errors, per axis (the sensor reads (1 + s_g) ω + b_g)
//
// One step over dt with the IMU's mean specific force f̃ and rate ω̃ over the interval
// (Groves 5.3, first order in dt, the specific force rotated to the middle of the interval):
//   ω = (ω̃ − b_g) / (1 + s_g),  f = (f̃ − b_a) / (1 + s_a)   (s = 0 without scale factors),  ω_nb =
//   ω − C(q)ᵀ ω_in,  ω_in = ω_ie + ω_en (the NED frame's rate) q⁺ = exp(−ω_in dt) ⊗ q ⊗ exp(ω dt)
//   v⁺ = v + (C(q) (f + ½ dt ω_nb × f) + g(L, h) − (2 ω_ie + ω_en) × v) dt
//   p⁺ = p + ṗ((v + v⁺) / 2) dt                     (the chart's rate, earth/wgs84.hpp)
//   b_a⁺ = b_a,  b_g⁺ = b_g  (and s⁺ = s)
#pragma once

#include <algorithm>
#include <cmath>
#include <kf/manifold.hpp>
#include <kf/so3.hpp>
#include <kf/types.hpp>
#include <type_traits>

#include "gnss_ins/earth/wgs84.hpp"

namespace gnss_ins::model {

/// Where each piece sits in the state's storage and in the error (tangent).
namespace layout {
// storage
inline constexpr int q = 0, v = 4, p = 7, accel_bias = 10, gyro_bias = 13, accel_scale = 16,
                     gyro_scale = 19;
// tangent
inline constexpr int d_theta = 0, d_v = 3, d_p = 6, d_accel_bias = 9, d_gyro_bias = 12,
                     d_accel_scale = 15, d_gyro_scale = 18;
}  // namespace layout

/// a × b, written out so that it runs on any scalar (kf's dual numbers among them).
template <class T>
kf::vector<3, T> cross(const kf::vector<3, T>& a, const kf::vector<3, T>& b) {
  return {a[1] * b[2] - a[2] * b[1], a[2] * b[0] - a[0] * b[2], a[0] * b[1] - a[1] * b[0]};
}

/// The IMU's noise as densities (the data card's figures, converted to SI units in
/// data/recording.hpp): white noise on the rate and the specific force, and random walks of the
/// two biases.
struct imu_noise {
  double gyro_white = 0;       // angle random walk, rad/s/√Hz (= rad/√s)
  double accel_white = 0;      // velocity random walk, m/s²/√Hz (= m/s/√s)
  double gyro_bias_walk = 0;   // rad/s²/√Hz (= rad/s/√s)
  double accel_bias_walk = 0;  // m/s³/√Hz (= m/s²/√s)
};

/// The pieces of the state: attitude, velocity, position, the two biases, and the two scale
/// factors when the model carries them.
template <bool ScaleFactors>
using strapdown_pieces = std::conditional_t<
    ScaleFactors,
    kf::manifold<kf::unit_quaternion, kf::euclidean<3>, kf::euclidean<3>, kf::euclidean<3>,
                 kf::euclidean<3>, kf::euclidean<3>, kf::euclidean<3>>,
    kf::manifold<kf::unit_quaternion, kf::euclidean<3>, kf::euclidean<3>, kf::euclidean<3>,
                 kf::euclidean<3>>>;

/// The strapdown model, with (ScaleFactors = true: 21 errors) or without (15) the sensors' scale
/// factor errors.
template <bool ScaleFactors>
struct strapdown_model : strapdown_pieces<ScaleFactors> {
  // From kf::manifold: state = kf::vector<16> (22), tangent = kf::vector<15> (21), and ⊞, ⊟
  // piece by piece.
  using base = strapdown_pieces<ScaleFactors>;
  using typename base::state;
  static constexpr int N = base::storage_size, K = base::tangent_size;
  static constexpr bool scale_factors = ScaleFactors;
  /// The IMU's mean specific force (m/s², body) and rate (rad/s, body) over the step.
  using input = kf::vector<6>;

  earth::chart chart;
  imu_noise noise;
  double scale_walk = 0;  // random walk of the scale factors (1/√s), 0: constants

  template <class T>
  kf::vector<N, T> f(const kf::vector<N, T>& x, const input& imu, double dt) const {
    using V3 = kf::vector<3, T>;
    const kf::vector<4, T> q = x.template segment<4>(layout::q);
    const V3 v = x.template segment<3>(layout::v);
    const V3 p = x.template segment<3>(layout::p);
    V3 w = imu.tail<3>().cast<T>() - x.template segment<3>(layout::gyro_bias);
    V3 a = imu.head<3>().cast<T>() - x.template segment<3>(layout::accel_bias);
    if constexpr (ScaleFactors) {
      w = w.cwiseQuotient(V3(V3::Constant(T(1)) + x.template segment<3>(layout::gyro_scale)));
      a = a.cwiseQuotient(V3(V3::Constant(T(1)) + x.template segment<3>(layout::accel_scale)));
    }

    const T latitude = chart.latitude(p[0]);
    const T height = T(chart.height0) + p[2];
    const earth::radii<T> r = earth::radii_at(latitude);
    const V3 w_ie = earth::earth_rate(latitude);
    const V3 w_en = earth::transport_rate(v, latitude, height, r);

    const kf::vector<4, T> q_next = kf::so3::normalized(kf::so3::multiply(
        kf::so3::exp(V3(-(w_ie + w_en) * dt)), kf::so3::multiply(q, kf::so3::exp(V3(w * dt)))));
    // The body turns against the NED frame at ω_nb = ω − C(q)ᵀ ω_in over the step: f at its
    // middle, in the frame of its start, is f + ½ dt ω_nb × f.
    const V3 w_nb = w - kf::so3::rotate(kf::so3::conjugate(q), V3(w_ie + w_en));
    const V3 a_mid = a + T(0.5 * dt) * cross(w_nb, a);
    const V3 f_n = kf::so3::rotate(q, a_mid);
    const V3 g{T(0), T(0), earth::gravity(latitude, height)};
    const V3 v_next = v + (f_n + g - cross(V3(T(2) * w_ie + w_en), v)) * dt;
    const V3 p_next = p + chart.rate(V3((v + v_next) * T(0.5)), p, r) * dt;

    kf::vector<N, T> next = x;
    next.template segment<4>(layout::q) = q_next;
    next.template segment<3>(layout::v) = v_next;
    next.template segment<3>(layout::p) = p_next;
    return next;
  }

  /// The process noise over dt, in the error space: white rate and specific-force noise and the
  /// biases' random walks, each integrated over the step (Van Loan's result for this block
  /// structure, to the terms that matter at dt ≪ 1 s): the attitude error gains σ_g² dt, the
  /// velocity σ_a² dt, the position σ_a² dt³/3 with the velocity cross term σ_a² dt²/2 (the up
  /// axis counts against down), the biases their walks' σ² dt. Q grows linearly with dt, so a
  /// step split at a GNSS epoch adds up to the same Q as the whole step.
  kf::matrix<K, K> Q(const state&, const input&, double dt) const {
    using namespace layout;
    kf::matrix<K, K> Qd = kf::matrix<K, K>::Zero();
    const double ga = noise.gyro_white * noise.gyro_white;
    const double aa = noise.accel_white * noise.accel_white;
    const auto I = kf::matrix<3, 3>::Identity();
    const kf::matrix<3, 3> up_down = kf::vector<3>(1, 1, -1).asDiagonal();  // p is n, e, up
    Qd.template block<3, 3>(d_theta, d_theta) = ga * dt * I;
    Qd.template block<3, 3>(d_v, d_v) = aa * dt * I;
    Qd.template block<3, 3>(d_p, d_p) = aa * dt * dt * dt / 3 * I;
    Qd.template block<3, 3>(d_p, d_v) = aa * dt * dt / 2 * up_down;
    Qd.template block<3, 3>(d_v, d_p) = aa * dt * dt / 2 * up_down;
    Qd.template block<3, 3>(d_accel_bias, d_accel_bias) =
        noise.accel_bias_walk * noise.accel_bias_walk * dt * I;
    Qd.template block<3, 3>(d_gyro_bias, d_gyro_bias) =
        noise.gyro_bias_walk * noise.gyro_bias_walk * dt * I;
    if constexpr (ScaleFactors) {
      Qd.template block<6, 6>(d_accel_scale, d_accel_scale)
          .diagonal()
          .setConstant(scale_walk * scale_walk * dt);
    }
    return Qd;
  }
};

/// The 15-error model and the 21-error one with scale factors.
using strapdown = strapdown_model<false>;
using strapdown_with_scale_factors = strapdown_model<true>;

/// The state's pieces, read out.
template <int N>
kf::vector<4> attitude(const kf::vector<N>& x) {
  return x.template segment<4>(layout::q);
}
template <int N>
kf::vector<3> velocity(const kf::vector<N>& x) {
  return x.template segment<3>(layout::v);
}
template <int N>
kf::vector<3> position(const kf::vector<N>& x) {
  return x.template segment<3>(layout::p);
}

/// Roll, pitch, yaw (rad, Z-Y-X) of an attitude quaternion body → NED.
inline kf::vector<3> euler_angles(const kf::vector<4>& q) {
  const kf::matrix<3, 3> C = kf::so3::to_rotation_matrix(q);
  return {std::atan2(C(2, 1), C(2, 2)), -std::asin(std::clamp(C(2, 0), -1.0, 1.0)),
          std::atan2(C(1, 0), C(0, 0))};
}

/// The attitude quaternion (body → NED) of roll φ, pitch θ, yaw ψ (Z-Y-X).
inline kf::vector<4> from_euler(double roll, double pitch, double yaw) {
  const kf::vector<4> qz{std::cos(yaw / 2), 0, 0, std::sin(yaw / 2)};
  const kf::vector<4> qy{std::cos(pitch / 2), 0, std::sin(pitch / 2), 0};
  const kf::vector<4> qx{std::cos(roll / 2), std::sin(roll / 2), 0, 0};
  return kf::so3::multiply(qz, kf::so3::multiply(qy, qx));
}

}  // namespace gnss_ins::model
