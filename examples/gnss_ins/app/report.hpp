// SPDX-License-Identifier: MIT
// What kf-gnss-ins writes for each filter's pass: the entry of summary.json (the data card's
// scores, the updates made and refused, the times), the track CSV that plot.py reads, and the
// solution in RTKLIB's .pos format that RTKLIB's tools and GNSS engineers' scripts read.
#pragma once

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <numbers>
#include <stdexcept>
#include <string>
#include <vector>

#include "gnss_ins/data/recording.hpp"
#include "gnss_ins/runs/pass.hpp"
#include "gnss_ins/runs/score.hpp"

namespace gnss_ins::app {

inline nlohmann::json score_json(const runs::score& s) {
  nlohmann::json outages = nlohmann::json::array();
  for (const runs::outage_score& o : s.outages)
    outages.push_back({{"start_s", o.start_s},
                       {"end_s", o.end_s},
                       {"end_horizontal_m", o.end_horizontal_m},
                       {"end_vertical_m", o.end_vertical_m},
                       {"max_horizontal_m", o.max_horizontal_m},
                       {"max_vertical_m", o.max_vertical_m},
                       {"sigma3_horizontal_end_m", o.sigma3_horizontal_end_m},
                       {"inside_3sigma", o.inside_3sigma},
                       {"scored_epochs", o.epochs}});
  return {{"outages", outages},
          {"median_end_horizontal_m", s.median_end_horizontal_m},
          {"max_end_horizontal_m", s.max_end_horizontal_m},
          {"median_max_horizontal_m", s.median_max_horizontal_m},
          {"rms_horizontal_outside_m", s.rms_horizontal_outside_m},
          {"rms_vertical_outside_m", s.rms_vertical_outside_m},
          {"rms_horizontal_outside_before_fix_m", s.rms_horizontal_outside_prior_m},
          {"scored_epochs_outside", s.outside_epochs},
          {"inside_3sigma", s.inside_3sigma}};
}

/// The summary.json entry of one pass.
inline nlohmann::json result_json(const runs::pass_result& p, const data::recording& r,
                                  const std::vector<runs::outage>& outages) {
  nlohmann::json j = score_json(runs::score_track(p.causal, r, p.chart, outages));
  j["filter"] = p.filter;
  if (!p.smoothed.empty()) {
    nlohmann::json smoothed = score_json(runs::score_track(p.smoothed, r, p.chart, outages));
    smoothed.erase("rms_horizontal_outside_before_fix_m");  // a smoother has no "before"
    j["smoothed"] = smoothed;
  }
  j["smoother"] = p.smooth_status;
  int rejected = 0;
  nlohmann::json updates = nlohmann::json::object(), refused = nlohmann::json::object();
  for (const auto& [kind, c] : p.updates) {
    updates[kind] = {{"used", c.used}, {"rejected", c.rejected}};
    refused[kind] = c.rejected;
    rejected += c.rejected;
  }
  refused["total"] = rejected;
  j["rejected_updates"] = refused;
  j["updates"] = updates;
  j["course_resets"] = p.course_resets;
  double nis = 0;
  for (double v : p.gnss_nis) nis += v;
  j["gnss_position_nis_mean"] =
      p.gnss_nis.empty() ? 0.0 : nis / static_cast<double>(p.gnss_nis.size());
  if (!p.budgets.empty()) {
    nlohmann::json budgets = nlohmann::json::array();
    for (const runs::outage_budget& ob : p.budgets) {
      nlohmann::json sources = nlohmann::json::object();
      for (const auto& [name, sigma] : ob.sigma_m) sources[name] = sigma;
      budgets.push_back({{"start_s", ob.start_s},
                         {"end_s", ob.end_s},
                         {"horizontal_sigma_m", ob.total_sigma_m},
                         {"sources_sigma_m", sources}});
    }
    j["outage_error_budget"] = budgets;
  }
  j["predictions"] = p.steps;
  j["wall_time_s"] = p.wall_time_s;
  j["smoother_wall_time_s"] = p.smooth_wall_time_s;
  return j;
}

inline void check_written(std::ofstream& out, const std::filesystem::path& file) {
  out.flush();
  if (!out) throw std::runtime_error(file.string() + ": write failed");
}

/// track_<filter>.csv: one row per GNSS epoch (examples/gnss_ins/app/plot.py reads it).
inline void write_track(const std::filesystem::path& file,
                        const std::vector<runs::epoch_state>& track, const data::recording& r,
                        const earth::chart& chart) {
  std::ofstream out(file);
  out << "t_s,q,used,outage,rtk_n_m,rtk_e_m,rtk_u_m,n_m,e_m,u_m,sigma_n_m,sigma_e_m,sigma_u_m,"
         "err_h_m,err_v_m,roll_deg,pitch_deg,yaw_deg,ba_x,ba_y,ba_z,bg_x,bg_y,bg_z\n";
  constexpr double deg = 180 / std::numbers::pi;
  char line[512];
  for (const runs::epoch_state& s : track) {
    const data::gnss_epoch& e = r.gnss[s.index];
    const kf::vector<3> rtk = chart.to_local(e.lat_deg, e.lon_deg, e.height_m);
    const runs::position_error err = runs::error_of(s, e, chart);
    const kf::vector<3> sd = s.P_position.diagonal().cwiseSqrt();
    std::snprintf(line, sizeof line,
                  "%.3f,%d,%d,%d,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,%.4f,"
                  "%.4f,%.6g,%.6g,%.6g,%.6g,%.6g,%.6g\n",
                  s.t_s, e.q, s.used ? 1 : 0, s.outage ? 1 : 0, rtk[0], rtk[1], rtk[2],
                  s.antenna[0], s.antenna[1], s.antenna[2], sd[0], sd[1], sd[2], err.horizontal,
                  err.vertical, s.euler[0] * deg, s.euler[1] * deg, s.euler[2] * deg,
                  s.accel_bias[0], s.accel_bias[1], s.accel_bias[2], s.gyro_bias[0], s.gyro_bias[1],
                  s.gyro_bias[2]);
    out << line;
  }
  check_written(out, file);
}

/// RTKLIB's signed square root of a covariance entry (its sdne, sdeu, sdun columns).
inline double signed_sqrt(double c) { return c < 0 ? -std::sqrt(-c) : std::sqrt(c); }

/// solution_<filter>.pos in RTKLIB's solution format: the filter's antenna position and the IMU's
/// velocity (the 5 cm lever arm adds at most 5 cm/s at 1 rad/s) at every GNSS epoch, Q = 1 where
/// the fix was fused and Q = 2 where the filter coasted, the height on the input file's own datum.
inline void write_pos(const std::filesystem::path& file,
                      const std::vector<runs::epoch_state>& track, const data::recording& r,
                      const earth::chart& chart, const std::string& filter, bool smoothed) {
  std::ofstream out(file);
  out << "% program   : kf-gnss-ins (kf " << filter << (smoothed ? ", RTS smoothed" : ", causal")
      << ")\n"
      << "% inp file  : " << r.files.pos.filename().string() << ", "
      << r.files.imu.filename().string() << "\n"
      << "% Q         : 1 = the fix was fused, 2 = the filter coasted (outage or fix refused)\n"
      << "% height    : on the input file's datum\n"
      << "%  GPST                  latitude(deg) longitude(deg)  height(m)   Q  ns   sdn(m)   "
         "sde(m)   sdu(m)  sdne(m)  sdeu(m)  sdun(m) age(s)  ratio    vn(m/s)    ve(m/s)    "
         "vu(m/s)\n";
  char line[512];
  for (const runs::epoch_state& s : track) {
    const data::gnss_epoch& e = r.gnss[s.index];
    const kf::vector<3> geo = chart.to_geodetic_deg(s.antenna);
    const kf::matrix<3, 3>& P = s.P_position;
    std::snprintf(line, sizeof line,
                  "%s %s %14.9f %14.9f %10.4f %3d %3d %8.4f %8.4f %8.4f %8.4f %8.4f %8.4f %6.2f "
                  "%6.1f %10.5f %10.5f %10.5f\n",
                  e.date.c_str(), e.time.c_str(), geo[0], geo[1], geo[2], s.used ? 1 : 2, e.ns,
                  std::sqrt(P(0, 0)), std::sqrt(P(1, 1)), std::sqrt(P(2, 2)), signed_sqrt(P(0, 1)),
                  signed_sqrt(P(1, 2)), signed_sqrt(P(2, 0)), 0.0, 0.0, s.velocity[0],
                  s.velocity[1], -s.velocity[2]);
    out << line;
  }
  check_written(out, file);
}

}  // namespace gnss_ins::app
