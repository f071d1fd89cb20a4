// SPDX-License-Identifier: MIT
// What aids the strapdown INS (model/strapdown.hpp), each a kf measurement model over its state:
// the GNSS fix (the antenna's position and velocity, with the lever arm), the zero-velocity and
// zero-rate updates of a stationary vehicle, and the non-holonomic constraint of a car. Each h is
// a template over the scalar, so that the EKFs differentiate it on the manifold (H = ∂h(x ⊞ δ)/∂δ),
// and over the state's size N (16, or 22 with scale factors).
#pragma once

#include <kf/so3.hpp>
#include <kf/types.hpp>

#include "gnss_ins/earth/wgs84.hpp"
#include "gnss_ins/model/strapdown.hpp"

namespace gnss_ins::model {

/// R of M independent components with standard deviations σ.
template <int M>
kf::matrix<M, M> independent_noise(const kf::vector<M>& sigma) {
  return kf::vector<M>(sigma.array().square()).asDiagonal();
}

/// R of M independent components with the same standard deviation σ.
template <int M>
kf::matrix<M, M> isotropic_noise(double sigma) {
  return sigma * sigma * kf::matrix<M, M>::Identity();
}

/// A GNSS fix's position: the antenna on the chart (n, e, u in m). The antenna sits at the lever
/// arm l (body frame) from the IMU: p_ant = p + chart(C(q) l).
template <int N = strapdown::N>
struct gnss_position {
  using state = kf::vector<N>;
  using measurement = kf::vector<3>;

  earth::chart chart;
  kf::vector<3> lever_arm = kf::vector<3>::Zero();  // m, body frame (forward-right-down)
  kf::vector<3> sigma = kf::vector<3>::Ones();      // 1σ of n, e, u (m)

  template <class T>
  kf::vector<3, T> h(const kf::vector<N, T>& x) const {
    const kf::vector<4, T> q = x.template segment<4>(layout::q);
    const kf::vector<3, T> p = x.template segment<3>(layout::p);
    const earth::radii<T> r = earth::radii_at(chart.latitude(p[0]));
    return p + chart.displacement(kf::so3::rotate(q, kf::vector<3, T>(lever_arm.cast<T>())), p, r);
  }
  kf::matrix<3, 3> R(const state&) const { return independent_noise(sigma); }
};

/// A GNSS velocity (NED, m/s) of the antenna: v_ant = v + C(q) (ω × l), ω = ω̃ − b_g, with ω̃ the
/// gyro's rate at the time the velocity refers to (the run sets it). The term −ω_in × C(q) l of
/// the NED frame's own rotation is 7e-5 rad/s × 5 cm: left out.
template <int N = strapdown::N>
struct gnss_velocity {
  using state = kf::vector<N>;
  using measurement = kf::vector<3>;

  kf::vector<3> lever_arm = kf::vector<3>::Zero();  // m, body frame
  kf::vector<3> rate = kf::vector<3>::Zero();       // the gyro's ω̃ (rad/s, body)
  kf::vector<3> sigma = kf::vector<3>::Ones();      // 1σ of v_N, v_E, v_D (m/s)

  template <class T>
  kf::vector<3, T> h(const kf::vector<N, T>& x) const {
    using V3 = kf::vector<3, T>;
    const kf::vector<4, T> q = x.template segment<4>(layout::q);
    const V3 w = rate.cast<T>() - x.template segment<3>(layout::gyro_bias);
    return x.template segment<3>(layout::v) + kf::so3::rotate(q, cross(w, V3(lever_arm.cast<T>())));
  }
  kf::matrix<3, 3> R(const state&) const { return independent_noise(sigma); }
};

/// The vehicle stands still: its velocity is zero, to σ (m/s) per axis.
template <int N = strapdown::N>
struct zero_velocity {
  using state = kf::vector<N>;
  using measurement = kf::vector<3>;
  double sigma = 0.01;

  template <class T>
  kf::vector<3, T> h(const kf::vector<N, T>& x) const {
    return x.template segment<3>(layout::v);
  }
  kf::matrix<3, 3> R(const state&) const { return isotropic_noise<3>(sigma); }
};

/// The vehicle stands still: the gyro's mean rate over the still window z measures its bias plus
/// the Earth's rate seen in the body frame, h = b_g + C(q)ᵀ ω_ie, to σ (rad/s) per axis.
template <int N = strapdown::N>
struct zero_rate {
  using state = kf::vector<N>;
  using measurement = kf::vector<3>;
  earth::chart chart;
  double sigma = 1e-4;

  template <class T>
  kf::vector<3, T> h(const kf::vector<N, T>& x) const {
    const kf::vector<4, T> q = x.template segment<4>(layout::q);
    const kf::vector<3, T> w_ie = earth::earth_rate(chart.latitude(T(x[layout::p])));
    return x.template segment<3>(layout::gyro_bias) + kf::so3::rotate(kf::so3::conjugate(q), w_ie);
  }
  kf::matrix<3, 3> R(const state&) const { return isotropic_noise<3>(sigma); }
};

/// A car does not slip sideways nor leave the road: its body-frame velocity C(q)ᵀ v has no right
/// and no down component, to σ (m/s). The IMU is not on the rear axle, so in a turn it does move
/// sideways (the yaw rate times its distance from the axle): the run widens σ with the yaw rate.
template <int N = strapdown::N>
struct non_holonomic {
  using state = kf::vector<N>;
  using measurement = kf::vector<2>;
  double sigma = 0.1;

  template <class T>
  kf::vector<2, T> h(const kf::vector<N, T>& x) const {
    const kf::vector<4, T> q = x.template segment<4>(layout::q);
    const kf::vector<3, T> body =
        kf::so3::rotate(kf::so3::conjugate(q), kf::vector<3, T>(x.template segment<3>(layout::v)));
    return body.template tail<2>();
  }
  kf::matrix<2, 2> R(const state&) const { return isotropic_noise<2>(sigma); }
};

}  // namespace gnss_ins::model
