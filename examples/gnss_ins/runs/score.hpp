// SPDX-License-Identifier: MIT
// The data card's score of a pass: at each simulated outage, the horizontal and vertical error of
// the filter's output against the withheld RTK fixed (Q = 1) positions, at the outage's end and
// the largest during it, with the filter's own 3σ horizontal bound at the end; and the RMS error
// at the Q = 1 epochs outside the outages.
#pragma once

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <vector>

#include "gnss_ins/data/recording.hpp"
#include "gnss_ins/earth/wgs84.hpp"
#include "gnss_ins/runs/pass.hpp"

namespace gnss_ins::runs {

struct outage_score {
  double start_s = 0, end_s = 0;
  double end_horizontal_m = 0, end_vertical_m = 0;
  double max_horizontal_m = 0, max_vertical_m = 0;
  double sigma3_horizontal_end_m = 0;  // 3 √λ_max of the horizontal position covariance
  bool inside_3sigma = false;          // end_horizontal_m ≤ sigma3_horizontal_end_m
  int epochs = 0;                      // Q = 1 fixes scored in the outage
};

struct score {
  std::vector<outage_score> outages;
  double median_end_horizontal_m = 0, max_end_horizontal_m = 0;
  double median_max_horizontal_m = 0;  // the median over the outages of the largest error in each
  double rms_horizontal_outside_m = 0, rms_vertical_outside_m = 0;  // after each epoch's fix
  double rms_horizontal_outside_prior_m = 0;  // before it, the epoch before fused too: the
                                              // prediction over one GNSS interval
  int prior_epochs = 0;
  int outside_epochs = 0;
  int inside_3sigma = 0;
};

/// The error of one output against its epoch's fix: horizontal distance and vertical difference.
struct position_error {
  double horizontal = 0, vertical = 0;
};
inline position_error error_of(const epoch_state& s, const data::gnss_epoch& e,
                               const earth::chart& chart) {
  const kf::vector<3> d = s.antenna - chart.to_local(e.lat_deg, e.lon_deg, e.height_m);
  return {std::hypot(d[0], d[1]), d[2]};
}

inline double median(std::vector<double> v) {
  if (v.empty()) return 0;
  std::sort(v.begin(), v.end());
  const std::size_t n = v.size();
  return n % 2 ? v[n / 2] : 0.5 * (v[n / 2 - 1] + v[n / 2]);
}

/// Scores the outputs `track` (causal or smoothed) of a pass over `r` with `outages`.
inline score score_track(const std::vector<epoch_state>& track, const data::recording& r,
                         const earth::chart& chart, const std::vector<outage>& outages) {
  score sc;
  for (const outage& o : outages) {
    outage_score os;
    os.start_s = o.start_s;
    os.end_s = o.end_s;
    const epoch_state* end = nullptr;
    for (const epoch_state& s : track) {
      if (s.t_s < o.start_s - 1e-6 || s.t_s > o.end_s + 1e-6) continue;
      const data::gnss_epoch& e = r.gnss[s.index];
      if (e.q != 1) continue;
      const position_error err = error_of(s, e, chart);
      os.max_horizontal_m = std::max(os.max_horizontal_m, err.horizontal);
      os.max_vertical_m = std::max(os.max_vertical_m, std::abs(err.vertical));
      os.end_horizontal_m = err.horizontal;
      os.end_vertical_m = err.vertical;
      ++os.epochs;
      end = &s;
    }
    if (end) {
      const Eigen::SelfAdjointEigenSolver<kf::matrix<2, 2>> eig(
          end->P_position.topLeftCorner<2, 2>());
      os.sigma3_horizontal_end_m = 3 * std::sqrt(std::max(0.0, eig.eigenvalues()[1]));
      os.inside_3sigma = os.end_horizontal_m <= os.sigma3_horizontal_end_m;
    }
    sc.inside_3sigma += os.inside_3sigma ? 1 : 0;
    sc.outages.push_back(os);
  }
  std::vector<double> ends, maxima;
  for (const outage_score& os : sc.outages) {
    if (os.epochs == 0) continue;  // no fixed epoch to score it by
    ends.push_back(os.end_horizontal_m);
    maxima.push_back(os.max_horizontal_m);
  }
  sc.median_max_horizontal_m = median(maxima);
  sc.median_end_horizontal_m = median(ends);
  sc.max_end_horizontal_m = ends.empty() ? 0 : *std::max_element(ends.begin(), ends.end());

  double sum_h = 0, sum_v = 0, sum_prior = 0;
  for (std::size_t i = 0; i < track.size(); ++i) {
    const epoch_state& s = track[i];
    const data::gnss_epoch& e = r.gnss[s.index];
    if (s.outage || e.q != 1) continue;
    const position_error err = error_of(s, e, chart);
    sum_h += err.horizontal * err.horizontal;
    sum_v += err.vertical * err.vertical;
    ++sc.outside_epochs;
    if (i > 0 && track[i - 1].used && s.used) {  // one GNSS interval since the last fix
      const kf::vector<3> d = s.antenna_prior - chart.to_local(e.lat_deg, e.lon_deg, e.height_m);
      sum_prior += d.head<2>().squaredNorm();
      ++sc.prior_epochs;
    }
  }
  if (sc.outside_epochs > 0) {
    sc.rms_horizontal_outside_m = std::sqrt(sum_h / sc.outside_epochs);
    sc.rms_vertical_outside_m = std::sqrt(sum_v / sc.outside_epochs);
  }
  if (sc.prior_epochs > 0)
    sc.rms_horizontal_outside_prior_m = std::sqrt(sum_prior / sc.prior_epochs);
  return sc;
}

}  // namespace gnss_ins::runs
