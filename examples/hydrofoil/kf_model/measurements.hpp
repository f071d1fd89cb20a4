// SPDX-License-Identifier: MIT
// The 1 Hz measurements of spec A§3 as kf measurement models over ins_model's total state: GNSS
// velocity, GNSS position, the height pseudo-measurement h = 0, their 5-component union (the
// article's update), and the speed log (C e_x)·v; their H come by AD.
#pragma once

#include <cmath>

#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/sim/sensors.hpp"
#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/sensor_table.hpp"
#include "kf/types.hpp"

namespace hydrofoil {

/// GNSS velocity z = [v_N, v_E] (the vertical is not used, A§5 item 4), R = 0.3² I.
struct gnss_velocity_measurement {
  using state = ins_model::state;
  using measurement = kf::vector<2>;
  sensor_table table = sensor_table::article();

  template <class T>
  kf::vector<2, T> h(const ins_model::state_t<T>& x) const {
    return {x[ins_model::vN], x[ins_model::vE]};
  }
  kf::matrix<2, 2> R(const state&) const {
    return table.gnss_velocity * table.gnss_velocity * kf::matrix<2, 2>::Identity();
  }
  static measurement from(const gnss_sample& z) { return {z.v_N, z.v_E}; }
};

/// GNSS position z = [phi, lambda] in radians, R = diag((50/R)², (50/(R cos phi))²) (A§5 item 14).
struct gnss_position_measurement {
  using state = ins_model::state;
  using measurement = kf::vector<2>;
  sensor_table table = sensor_table::article();

  template <class T>
  kf::vector<2, T> h(const ins_model::state_t<T>& x) const {
    return {x[ins_model::phi], x[ins_model::lambda]};
  }
  kf::matrix<2, 2> R(const state& x) const {
    const double sp = table.gnss_position / R_earth;
    const double sl = table.gnss_position / (R_earth * std::cos(x[ins_model::phi]));
    return kf::vector<2>{sp * sp, sl * sl}.asDiagonal();
  }
  static measurement from(const gnss_sample& z) { return {z.phi, z.lambda}; }
};

/// The height pseudo-measurement (A§5 item 3): z = 0, the CM at its nominal level, sigma_hm.
struct height_measurement {
  using state = ins_model::state;
  using measurement = kf::vector<1>;
  double sigma_hm = 0.2;

  template <class T>
  kf::vector<1, T> h(const ins_model::state_t<T>& x) const {
    return kf::vector<1, T>{x[ins_model::h]};
  }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>{{sigma_hm * sigma_hm}}; }
  static measurement zero() { return measurement::Zero(); }
};

/// The article's 1 Hz update (A§3): z = [v_N, v_E, phi, h, lambda] with h's value 0,
/// R = diag(0.3², 0.3², (50/R)², sigma_hm², (50/(R cos phi))²).
struct gnss_fix_measurement {
  using state = ins_model::state;
  using measurement = kf::vector<5>;
  sensor_table table = sensor_table::article();
  double sigma_hm = 0.2;

  template <class T>
  kf::vector<5, T> h(const ins_model::state_t<T>& x) const {
    using ix = ins_model::index;
    return {x[ix::vN], x[ix::vE], x[ix::phi], x[ix::h], x[ix::lambda]};
  }
  kf::matrix<5, 5> R(const state& x) const {
    error_model e;
    e.table = table;
    e.sigma_hm = sigma_hm;
    return e.R_gnss(x[ins_model::phi]);
  }
  static measurement from(const gnss_sample& z) { return {z.v_N, z.v_E, z.phi, 0.0, z.lambda}; }
};

/// The speed log (A§3): the body-x speed (C e_x)·v with C = C(K, psi, theta) at the sample m of
/// the measurement, K = K_m − dK_acc and theta by the roll formula. Its AD Jacobian is the spec's
/// H_log; the roll coupling H[3] kᵀ is there too, and zero (body x does not depend on roll,
/// E e_x = 0). R = 0.1².
struct speed_log_measurement {
  using state = ins_model::state;
  using measurement = kf::vector<1>;
  imu_sample sample;
  double sigma = 0.1;

  template <class T>
  kf::vector<1, T> h(const ins_model::state_t<T>& x) const {
    using ix = ins_model::index;
    const T K = sample.K_m - x[ix::dK_acc];
    const kf::vector<3, T> v = x.template segment<3>(ix::vN);
    const T theta = ins_model::roll_at(sample, K, v, x[ix::psi], x[ix::dth_acc]);
    const kf::matrix<3, 3, T> Cm = body_to_geographic(K, x[ix::psi], theta);
    return kf::vector<1, T>{Cm.col(0).dot(v)};
  }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>{{sigma * sigma}}; }
};

/// The outputs of the total state at a sample m: heading, roll (A§2 steps 1, 3) and the angle of
/// attack alpha = arcsin((C e_y)·v/|v|) (step 6), over any scalar so that their gradients come by
/// AD (the AoA coefficients a_1…a_6 of A§3 with the coupling, and the roll's k).
template <class T>
T ins_heading(const ins_model::state_t<T>& x, const imu_sample& m) {
  return m.K_m - x[ins_model::dK_acc];
}
template <class T>
T ins_roll(const ins_model::state_t<T>& x, const imu_sample& m) {
  using ix = ins_model::index;
  return ins_model::roll_at(m, ins_heading(x, m), kf::vector<3, T>(x.template segment<3>(ix::vN)),
                            x[ix::psi], x[ix::dth_acc]);
}
template <class T>
T ins_angle_of_attack(const ins_model::state_t<T>& x, const imu_sample& m) {
  using std::asin;
  using std::sqrt;
  using ix = ins_model::index;
  const kf::vector<3, T> v = x.template segment<3>(ix::vN);
  const kf::matrix<3, 3, T> Cm = body_to_geographic(ins_heading(x, m), x[ix::psi], ins_roll(x, m));
  return asin(Cm.col(1).dot(v) / sqrt(v.squaredNorm()));
}

}  // namespace hydrofoil
