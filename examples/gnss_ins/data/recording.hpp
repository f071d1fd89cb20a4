// SPDX-License-Identifier: MIT
// A recording as the filter consumes it: the GNSS epochs as read, and the IMU samples on the
// GNSS time scale (the data card's offset applied), in SI units and in the vehicle's body frame
// (forward-right-down, through the card's mounting matrix). The setup of each recording (its
// mounting, offset, lever arm, sensor noise and still detector) is the data card's
// (data/gnss-imu/README.md), written here once; docs/gnss-ins.md explains every figure.
#pragma once

#include <algorithm>
#include <cmath>
#include <filesystem>
#include <kf/types.hpp>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "gnss_ins/data/readers.hpp"
#include "gnss_ins/earth/wgs84.hpp"
#include "gnss_ins/model/strapdown.hpp"

namespace gnss_ins::data {

/// The still detector: the vehicle stands still at time t when, over the window (t − W, t], the
/// largest gyro rate norm stays below `max_rate` and the standard deviation of the specific
/// force's norm below `max_force_std` (docs/gnss-ins.md, "Stops").
struct still_detector {
  double window_s = 1.0;
  double max_rate = 0.025;      // rad/s
  double max_force_std = 0.08;  // m/s²
};

/// Everything about a recording that is not in its files.
struct setup {
  std::string name;
  kf::matrix<3, 3> mounting = kf::matrix<3, 3>::Identity();  // f_body = C f_imu, ω_body = C ω_imu
  double imu_time_offset_s = 0;  // added to the IMU's times to put them on the GNSS scale
  kf::vector<3> lever_arm = kf::vector<3>::Zero();  // antenna from the IMU, body frame (m)
  model::imu_noise noise;                           // the data card's densities
  /// The white noises' densities on the vehicle, as multiples of the card's: the engine's and the
  /// road's vibration (or the hand's tremor) that a lab figure does not have. Chosen on the run
  /// without outages so that the GNSS innovations are consistent (mean NIS ≈ their 3 degrees of
  /// freedom; docs/gnss-ins.md, "Tuning"), never from the outage scores.
  double white_noise_factor = 1;
  double accel_bias_sigma = 0.2;                          // initial 1σ (m/s²)
  double gyro_bias_sigma = 0.2 * std::numbers::pi / 180;  // initial 1σ (rad/s)
  double accel_scale_sigma = 0.01;  // initial 1σ of the scale factor errors (when estimated)
  double gyro_scale_sigma = 0.01;
  still_detector still;
  bool car = false;               // the non-holonomic constraint applies
  double outage_first_s = 40;     // the standard test's first outage (s after the first epoch)
  double outage_min_tail_s = 30;  // the last outage ends at least this long before the data
};

/// The IMU's noise of the data card: gyro angle random walk 0.0038 °/s/√Hz, accelerometer
/// velocity random walk 70 µg/√Hz, bias random walks 3.8e-5 °/s²/√Hz and 7 µg/√Hz; "g" taken as
/// standard gravity.
inline model::imu_noise card_noise() {
  constexpr double deg = std::numbers::pi / 180;
  constexpr double ug = 1e-6 * earth::standard_gravity;
  return {0.0038 * deg, 70 * ug, 3.8e-5 * deg, 7 * ug};
}

/// The car drive of 2025-07-08: roll 180°, pitch −6.79°, yaw 185.35° of mounting, the IMU's times
/// 0.125 s late, the antenna 5 cm to the right.
inline setup drive_setup() {
  setup s;
  s.name = "drive";
  s.mounting << -0.98866, -0.09259, 0.11823, -0.09324, 0.99564, 0, -0.11772, -0.01102, -0.99299;
  s.imu_time_offset_s = -0.125;
  s.lever_arm = {0, 0.05, 0};
  s.noise = card_noise();
  s.white_noise_factor = 20;
  s.still = {1.0, 0.025, 0.008 * earth::standard_gravity};
  s.car = true;
  s.outage_first_s = 40;
  s.outage_min_tail_s = 30;
  return s;
}

/// The walk of 2025-08-27: the IMU in the hand, roll 180°, yaw −90°, no time offset.
inline setup walk_setup() {
  setup s;
  s.name = "walk";
  s.mounting << 0, -1, 0, -1, 0, 0, 0, 0, -1;
  s.imu_time_offset_s = 0;
  s.lever_arm = {0, 0.05, 0};
  s.noise = card_noise();
  s.white_noise_factor = 30;
  s.still = {1.0, 0.05, 0.01 * earth::standard_gravity};
  s.car = false;
  s.outage_first_s = 25;
  s.outage_min_tail_s = 45;
  return s;
}

/// One IMU sample on the GNSS time scale, body frame, SI units.
struct imu_reading {
  double t = 0;                                 // s (GNSS scale, POSIX seconds of GPST)
  kf::vector<3> force = kf::vector<3>::Zero();  // specific force (m/s²)
  kf::vector<3> rate = kf::vector<3>::Zero();   // angular rate (rad/s)
};

struct recording {
  setup config;
  recording_files files;
  std::vector<gnss_epoch> gnss;
  std::vector<imu_reading> imu;
};

/// Reads the recording in `dir` with `config`; throws read_error (naming the file and line) on a
/// malformed file and when the IMU does not cover the GNSS epochs at all.
inline recording load(const std::filesystem::path& dir, const setup& config) {
  recording r;
  r.config = config;
  r.files = find_recording(dir);
  r.gnss = read_pos(r.files.pos);
  const std::vector<imu_sample> raw = read_imu(r.files.imu);
  r.imu.reserve(raw.size());
  for (const imu_sample& s : raw) {
    const kf::vector<3> f{s.accel_g[0], s.accel_g[1], s.accel_g[2]};
    const kf::vector<3> w{s.gyro_rad_s[0], s.gyro_rad_s[1], s.gyro_rad_s[2]};
    r.imu.push_back({s.t + config.imu_time_offset_s, config.mounting * f * earth::standard_gravity,
                     config.mounting * w});
  }
  if (r.imu.back().t <= r.gnss.front().t || r.imu.front().t >= r.gnss.back().t)
    throw read_error(r.files.imu.string() + ": the IMU's times do not overlap the GNSS epochs of " +
                     r.files.pos.string());
  return r;
}

/// The window (t − W, t] of IMU samples: whether it looks still (still_detector), and the
/// gyro's mean and standard deviation over it. `first` is where the previous window began (times
/// never go backwards); it is moved to this one's start.
struct still_window {
  bool still = false;
  kf::vector<3> mean_rate = kf::vector<3>::Zero();
  kf::vector<3> std_rate = kf::vector<3>::Zero();
  kf::vector<3> mean_force = kf::vector<3>::Zero();
};

inline still_window look_still(const std::vector<imu_reading>& imu, double t,
                               const still_detector& detector, std::size_t& first) {
  while (first < imu.size() && imu[first].t <= t - detector.window_s) ++first;
  still_window w;
  std::size_t n = 0;
  double max_rate = 0, sum_f = 0, sum_f2 = 0;
  kf::vector<3> sum_w2 = kf::vector<3>::Zero();
  for (std::size_t i = first; i < imu.size() && imu[i].t <= t; ++i, ++n) {
    max_rate = std::max(max_rate, imu[i].rate.norm());
    const double f = imu[i].force.norm();
    sum_f += f;
    sum_f2 += f * f;
    w.mean_rate += imu[i].rate;
    sum_w2 += imu[i].rate.cwiseAbs2();
    w.mean_force += imu[i].force;
  }
  if (n < 10) return w;  // too few samples to tell
  const double dn = static_cast<double>(n);
  w.mean_rate /= dn;
  w.mean_force /= dn;
  w.std_rate = (sum_w2 / dn - w.mean_rate.cwiseAbs2()).cwiseMax(0.0).cwiseSqrt();
  const double std_f = std::sqrt(std::max(0.0, sum_f2 / dn - (sum_f / dn) * (sum_f / dn)));
  w.still = max_rate < detector.max_rate && std_f < detector.max_force_std;
  return w;
}

/// The white noise the IMU shows while the vehicle stands still at the start of the recording
/// (its engine running, or the hand that holds it): the standard deviation of each axis over the
/// samples up to the first one whose window does not look still (look_still, checked at every
/// sample), as a density σ / √B for the recording's low-pass bandwidth B, root mean
/// square over the three axes. `span_s` says how long the still start lasted (0 if the recording
/// starts moving: then the densities are 0 and the card's stand).
struct still_noise {
  double gyro_white = 0;   // rad/s/√Hz
  double accel_white = 0;  // m/s²/√Hz
  double span_s = 0;
};
inline still_noise measure_still_noise(const std::vector<imu_reading>& imu,
                                       const still_detector& detector, double bandwidth_hz) {
  still_noise out;
  if (imu.empty()) return out;
  // The still start ends at the first window that does not look still.
  std::size_t end = 0;
  const double t0 = imu.front().t;
  for (std::size_t first = 0, i = 0; i < imu.size(); ++i) {
    if (imu[i].t - t0 < detector.window_s) continue;
    if (!look_still(imu, imu[i].t, detector, first).still) break;
    end = i + 1;
  }
  if (end < 10) return out;
  kf::vector<3> mw = kf::vector<3>::Zero(), mf = kf::vector<3>::Zero();
  for (std::size_t i = 0; i < end; ++i) {
    mw += imu[i].rate;
    mf += imu[i].force;
  }
  const double n = static_cast<double>(end);
  mw /= n;
  mf /= n;
  double vw = 0, vf = 0;  // summed over the axes
  for (std::size_t i = 0; i < end; ++i) {
    vw += (imu[i].rate - mw).squaredNorm();
    vf += (imu[i].force - mf).squaredNorm();
  }
  out.gyro_white = std::sqrt(vw / (3 * n) / bandwidth_hz);
  out.accel_white = std::sqrt(vf / (3 * n) / bandwidth_hz);
  out.span_s = imu[end - 1].t - t0;
  return out;
}

}  // namespace gnss_ins::data
