// SPDX-License-Identifier: MIT
// What kf-hydrofoil reports: one JSON object per case with every key of spec Part C (angles in
// degrees, gyro bias in °/h, accelerometer biases in mg) plus per-state consistency, the 360°
// turn and the tally of the 1 Hz updates (GNSS faults, NIS gate), the sweep.json entries, and the
// short tables printed against the article's requirements.
#pragma once

#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <ostream>
#include <stdexcept>
#include <string>
#include <vector>

#include "hydrofoil/app/units.hpp"
#include "hydrofoil/runs/filter_id.hpp"
#include "hydrofoil/runs/monte_carlo.hpp"
#include "hydrofoil/runs/names.hpp"
#include "hydrofoil/runs/run.hpp"
#include "hydrofoil/spec/constants.hpp"

namespace hydrofoil::app {

/// Which of the article's requirements a case meets (sigma at cruise below the requirement).
struct requirement_check {
  bool trim = false, aoa = false, height = false;
};

inline requirement_check check_requirements(const case_stats& s) {
  return {s.trim.sigma_cruise / deg < required_trim_deg,
          s.aoa.sigma_cruise / deg < required_aoa_deg, s.height.sigma_cruise < required_height_m};
}

/// A count of the Monte Carlo: its total over the runs and the mean per run.
inline nlohmann::ordered_json count_json(std::int64_t total, int runs) {
  return {{"total", total},
          {"per_run", runs > 0 ? static_cast<double>(total) / static_cast<double>(runs) : 0.0}};
}

inline nlohmann::ordered_json tally_json(const update_tally& t, int runs) {
  return {{"attempted", count_json(t.attempted, runs)},
          {"accepted", count_json(t.accepted, runs)},
          {"rejected_by_gate", count_json(t.rejected, runs)}};
}

/// The `updates` object of a result: what the 1 Hz updates of its runs did.
inline nlohmann::ordered_json updates_json(const update_counts& u, int runs) {
  nlohmann::ordered_json gnss = tally_json(u.gnss, runs);
  gnss["skipped_by_outage"] = count_json(u.gnss_outage, runs);
  gnss["jumped"] = count_json(u.gnss_jumped, runs);
  gnss["jumped_rejected_by_gate"] = count_json(u.gnss_jumped_rejected, runs);
  return {{"gnss", gnss},
          {"height_alone", tally_json(u.height, runs)},
          {"speed_log", tally_json(u.speed_log, runs)}};
}

/// One result object of summary.json (Part C keys first, then the extras).
inline nlohmann::ordered_json case_json(const case_outcome& c, bool with_timeseries) {
  using json = nlohmann::ordered_json;
  const case_stats& s = c.stats;
  const run_options& o = c.spec.options;
  json j;
  j["scenario"] = name(o.trajectory);
  j["filter"] = name(c.spec.filter);
  j["speed_log"] = o.speed_log;
  j["runs"] = s.runs;
  j["seed"] = o.seed;
  j["sigma_trim_deg_end"] = s.trim.sigma_end / deg;
  j["sigma_height_m_end"] = s.height.sigma_end;
  j["sigma_aoa_deg_end"] = s.aoa.sigma_end / deg;
  j["sigma_trim_deg_cruise"] = s.trim.sigma_cruise / deg;
  j["sigma_height_m_cruise"] = s.height.sigma_cruise;
  j["sigma_aoa_deg_cruise"] = s.aoa.sigma_cruise / deg;
  j["rms_trim_deg_cruise"] = s.trim.rms_cruise / deg;
  j["rms_height_m_cruise"] = s.height.rms_cruise;
  j["rms_aoa_deg_cruise"] = s.aoa.rms_cruise / deg;
  j["nees_trim_cruise"] = s.trim.nees_cruise;
  j["nees_height_cruise"] = s.height.nees_cruise;
  j["nees_aoa_cruise"] = s.aoa.nees_cruise;
  json be = json::object(), bs = json::object();
  for (int i = 0; i < 4; ++i) {
    const state_unit& b = bias_units()[static_cast<std::size_t>(i)];
    be[b.key] = s.bias_error_end[i] * b.scale;
    bs[b.key] = s.bias_sigma_end[i] * b.scale;
  }
  j["bias_error_end"] = be;
  j["bias_sigma_end"] = bs;
  json vr = json::object();
  for (int i = 0; i < error_model::size; ++i)
    vr[state_units()[static_cast<std::size_t>(i)].key] = s.var_ratio_end[i];
  j["var_ratio_end"] = vr;
  const requirement_check met = check_requirements(s);
  j["requirements_met"] = {{"trim", met.trim}, {"aoa", met.aoa}, {"height", met.height}};
  j["wall_time_s"] = s.wall_s_sum;

  // Extras: the options behind the numbers, and per-state consistency.
  j["F"] = name(o.F_variant);
  j["sigma_hm_m"] = o.sigma_hm;
  j["reading"] = name(o.reading);
  if (o.trajectory.kind == scenario::variant::constant_speed) j["speed_mps"] = o.trajectory.U;
  j["wall_time_per_run_s"] = s.runs > 0 ? s.wall_s_sum / s.runs : 0.0;
  j["sigma_aoa_diagformula_deg_cruise"] = s.sigma_aoa_diag_cruise / deg;
  json states = json::object();
  for (int i = 0; i < error_model::size; ++i) {
    const state_unit& u = state_units()[static_cast<std::size_t>(i)];
    states[u.key] = {{"unit", u.unit},
                     {"sigma_cruise", s.state_sigma_cruise[i] * u.scale},
                     {"rms_cruise", s.state_rms_cruise[i] * u.scale},
                     {"nees_cruise", s.state_nees_cruise[i]}};
  }
  j["states_cruise"] = states;
  j["turn_360"] = {{"t_begin_s", turn3_begin},
                   {"t_end_s", turn3_end},
                   {"sigma_trim_deg", s.turn3_sigma_trim / deg},
                   {"rms_trim_deg", s.turn3_rms_trim / deg},
                   {"max_abs_trim_error_deg", s.turn3_max_abs_trim / deg},
                   {"nees_trim", s.turn3_nees_trim}};
  j["updates"] = updates_json(s.updates, s.runs);
  if (with_timeseries) j["timeseries"] = timeseries_file(c.spec.filter);
  return j;
}

/// summary.json's "legend": what each key of a result is, in plain words, with its unit and frame
/// (the spec's Part C, and the article's letters spelled out).
inline nlohmann::ordered_json summary_legend() {
  using json = nlohmann::ordered_json;
  json states = json::object(), biases = json::object();
  for (const state_unit& u : state_units()) states[u.key] = {{"unit", u.unit}, {"is", u.meaning}};
  for (const state_unit& u : bias_units()) biases[u.key] = {{"unit", u.unit}, {"is", u.meaning}};
  return {
      {"scenario, filter, speed_log, runs, seed, F, sigma_hm_m, reading, speed_mps",
       "what ran: the options behind the numbers (speed_mps for a constant-speed scenario)"},
      {"timeseries", "the CSV of the first seed's 1 Hz time series, beside this file"},
      {"frames",
       "geographic N, h, E: north, up, east; body x, y, z: forward (to the bow), up (normal to "
       "the deck), starboard (docs/spec/hydrofoil-ahrs.md, A§1)"},
      {"trim", "pitch angle psi, bow up positive [deg]"},
      {"height", "vertical position h of the centre of mass, up [m]"},
      {"aoa",
       "angle of attack alpha = arcsin(v_y / |v|): the velocity over ground in body axes, "
       "positive when moving towards the body's +y (up) side; about -trim in level motion [deg]"},
      {"end", "at t = 1080 s, the end of cruise"},
      {"cruise", "over the 1 Hz epochs of 120 ... 1080 s"},
      {"sigma_<output>_<unit>_end, sigma_<output>_<unit>_cruise",
       "the filter's own 1 sigma of that output (sqrt(P); the angle of attack by a' P a), RMS "
       "over the runs (over epochs and runs for cruise)"},
      {"rms_<output>_<unit>_cruise", "the actual error's RMS over the cruise epochs and the runs"},
      {"nees_<output>_cruise",
       "mean of error^2 / sigma^2 over the cruise epochs and runs: 1 for a consistent filter"},
      {"bias_error_end, bias_sigma_end",
       "per bias (below): the estimate's RMS error over the runs and the filter's 1 sigma, at "
       "the end"},
      {"var_ratio_end", "per error state (below): P_ii at the end over P_ii at the start"},
      {"states_cruise", "per error state (below): sigma, RMS error and NEES over the cruise"},
      {"requirements_met", "trim, aoa, height: cruise sigma below the article's requirement"},
      {"sigma_aoa_diagformula_deg_cruise",
       "the article's formula sqrt(sum a_i^2 P_ii) for the angle of attack's sigma, which drops "
       "the covariances (A§5 item 12)"},
      {"turn_360", "the trim over the third turn (t_begin_s ... t_end_s): sigma, RMS, max error"},
      {"updates", "GNSS, height and speed-log updates: attempted, accepted, rejected (gate)"},
      {"wall_time_s", "seconds of computing, summed over the runs"},
      {"wall_time_per_run_s", "wall_time_s over the number of runs"},
      {"error states", states},
      {"biases", biases}};
}

/// The path ("results[2].nees_mean_state[4]") of the first number in j that is not finite, or
/// empty. nlohmann::json would write NaN and ±Inf as null, a statistic silently lost.
inline std::string first_non_finite_number(const nlohmann::ordered_json& j, const std::string& at) {
  if (j.is_number_float()) return std::isfinite(j.get<double>()) ? std::string() : at;
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (std::string f = first_non_finite_number(it.value(), at + "." + it.key()); !f.empty())
        return f;
  } else if (j.is_array()) {
    for (std::size_t k = 0; k < j.size(); ++k)
      if (std::string f = first_non_finite_number(j[k], at + "[" + std::to_string(k) + "]");
          !f.empty())
        return f;
  }
  return {};
}

/// A run whose statistics are not all finite has no result to write: a runtime_error (exit 1)
/// naming the first such statistic and its filter, and nothing is written.
inline void require_finite_statistics(const nlohmann::ordered_json& summary,
                                      const std::vector<case_outcome>& results) {
  const nlohmann::ordered_json& list = summary.at("results");
  for (std::size_t c = 0; c < list.size(); ++c)
    if (const std::string f =
            first_non_finite_number(list[c], "results[" + std::to_string(c) + "]");
        !f.empty())
      throw std::runtime_error("the statistic " + f + " of filter " + name(results[c].spec.filter) +
                               " is not finite (a run diverged or an option overflowed it); "
                               "nothing was written");
}

/// One entry of sweep.json.
inline nlohmann::ordered_json sweep_json(const case_outcome& c) {
  const case_stats& s = c.stats;
  const requirement_check met = check_requirements(s);
  return {{"speed_mps", c.spec.options.trajectory.U},
          {"speed_log", c.spec.options.speed_log},
          {"sigma_trim_deg_cruise", s.trim.sigma_cruise / deg},
          {"sigma_height_m_cruise", s.height.sigma_cruise},
          {"sigma_aoa_deg_cruise", s.aoa.sigma_cruise / deg},
          {"filter", name(c.spec.filter)},
          {"runs", s.runs},
          {"rms_trim_deg_cruise", s.trim.rms_cruise / deg},
          {"rms_height_m_cruise", s.height.rms_cruise},
          {"rms_aoa_deg_cruise", s.aoa.rms_cruise / deg},
          {"requirements_met", {{"trim", met.trim}, {"aoa", met.aoa}, {"height", met.height}}}};
}

inline std::string fixed(double v, int width, int precision) {
  char buf[64];
  std::snprintf(buf, sizeof buf, "%*.*f", width, precision, v);
  return buf;
}

/// A NEES in 7 characters: two decimals below 100, none above (the literal F reaches thousands).
inline std::string nees_cell(double v) { return fixed(v, 7, v < 100 ? 2 : 0); }

inline std::string padded(const std::string& s, std::size_t width) {
  return s.size() >= width ? s + " " : s + std::string(width - s.size(), ' ');
}

/// The cruise table of a scenario run, one row per filter.
/// Below this many runs a NEES is a rough figure, and the table says so.
inline constexpr int nees_runs_for_comparison = 20;

inline void print_cases(std::ostream& os, const std::vector<case_outcome>& cases) {
  int runs = 0;
  for (const case_outcome& c : cases) runs = std::max(runs, static_cast<int>(c.stats.runs));
  os << "Cruise 120-1080 s, " << runs << (runs == 1 ? " run" : " runs")
     << ": filter 1 sigma (RMS over runs), RMS of the actual error, NEES (mean e^2/sigma^2)\n";
  os << "           |      trim [deg]      |      height [m]      |      AoA [deg]       |\n";
  os << "filter     | sigma    RMS   NEES  | sigma    RMS   NEES  | sigma    RMS   NEES  | "
        "requirements\n";
  for (const case_outcome& c : cases) {
    const case_stats& s = c.stats;
    const requirement_check met = check_requirements(s);
    std::string verdict = met.trim && met.aoa && met.height ? "all met" : "missed:";
    if (!met.trim) verdict += " trim";
    if (!met.height) verdict += " height";
    if (!met.aoa) verdict += " aoa";
    // The requirements are on the filter's sigma; say so when the sigma cannot be trusted.
    if (s.trim.nees_cruise > 5 || s.aoa.nees_cruise > 5) verdict += " (sigma inconsistent)";
    os << padded(name(c.spec.filter), 11) << '|' << fixed(s.trim.sigma_cruise / deg, 6, 3)
       << fixed(s.trim.rms_cruise / deg, 7, 3) << nees_cell(s.trim.nees_cruise) << "  |"
       << fixed(s.height.sigma_cruise, 6, 3) << fixed(s.height.rms_cruise, 7, 3)
       << nees_cell(s.height.nees_cruise) << "  |" << fixed(s.aoa.sigma_cruise / deg, 6, 3)
       << fixed(s.aoa.rms_cruise / deg, 7, 3) << nees_cell(s.aoa.nees_cruise) << "  | " << verdict
       << '\n';
  }
  os << "required   |" << fixed(required_trim_deg, 6, 3) << "               |"
     << fixed(required_height_m, 6, 3) << "               |" << fixed(required_aoa_deg, 6, 3)
     << "               | (1 sigma)\n";
  if (runs < nees_runs_for_comparison)
    os << "note: the NEES is from " << runs << (runs == 1 ? " run" : " runs")
       << "; the errors are correlated over minutes, so a run gives few independent samples and "
          "below "
       << nees_runs_for_comparison << " runs the NEES varies widely from seed to seed: run --runs "
       << nees_runs_for_comparison << " or more before comparing it with docs/hydrofoil.md\n";
}

/// The 1 Hz updates per run (the mean over the runs), one row per case: printed when a fault or
/// the gate is on.
inline void print_updates(std::ostream& os, const std::vector<case_outcome>& cases) {
  os << "1 Hz updates per run (mean over the runs): GNSS fixes attempted, accepted, rejected by "
        "the gate (of them jumped), skipped by an outage; height pseudo-measurement alone\n";
  os << "filter     |  attempted  accepted  rejected  (jumped)   outage |  height  rejected\n";
  for (const case_outcome& c : cases) {
    const update_counts& u = c.stats.updates;
    const double n = c.stats.runs > 0 ? c.stats.runs : 1;
    auto cell = [&](std::int64_t v, int width) {
      return fixed(static_cast<double>(v) / n, width, 1);
    };
    os << padded(name(c.spec.filter), 11) << '|' << cell(u.gnss.attempted, 11)
       << cell(u.gnss.accepted, 10) << cell(u.gnss.rejected, 10) << "  ("
       << cell(u.gnss_jumped_rejected, 6) << ")" << cell(u.gnss_outage, 9) << " |"
       << cell(u.height.attempted, 8) << cell(u.height.rejected, 10) << '\n';
  }
}

/// The sweep table: sigma at cruise against speed, without and with the log, per filter.
inline void print_sweep(std::ostream& os, const std::vector<case_outcome>& cases) {
  os << "Speed sweep CONST(U): filter 1 sigma at cruise, without / with the speed log "
        "(* = requirement missed)\n";
  os << "filter     U [m/s] |   trim [deg]    |   height [m]    |    AoA [deg]\n";
  auto cell = [](double v, double req, int precision) {
    return fixed(v, 7, precision) + (v < req ? " " : "*");
  };
  for (std::size_t i = 0; i + 1 < cases.size(); i += 2) {
    const case_stats& a = cases[i].stats;      // without the log
    const case_stats& b = cases[i + 1].stats;  // with the log
    os << padded(name(cases[i].spec.filter), 10) << fixed(cases[i].spec.options.trajectory.U, 6, 1)
       << "   |" << cell(a.trim.sigma_cruise / deg, required_trim_deg, 3)
       << cell(b.trim.sigma_cruise / deg, required_trim_deg, 3) << "|"
       << cell(a.height.sigma_cruise, required_height_m, 3)
       << cell(b.height.sigma_cruise, required_height_m, 3) << "|"
       << cell(a.aoa.sigma_cruise / deg, required_aoa_deg, 3)
       << cell(b.aoa.sigma_cruise / deg, required_aoa_deg, 3) << '\n';
  }
}

}  // namespace hydrofoil::app
