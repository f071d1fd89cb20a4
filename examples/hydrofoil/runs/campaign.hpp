// SPDX-License-Identifier: MIT
// The case description of one invocation: which filters, which scenario (or the constant-speed
// sweep), how many seeds and the options that decide the numbers, and how it becomes the cases of
// the Monte Carlo (a filter and the options of its first run each). The command line
// (app/command_line.hpp) fills a campaign; everything after it reads only this.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/runs/filter_id.hpp"
#include "hydrofoil/runs/run.hpp"
#include "hydrofoil/sim/faults.hpp"
#include "hydrofoil/sim/scenario.hpp"
#include "hydrofoil/spec/sensor_table.hpp"

namespace hydrofoil {

/// The speeds of the constant-speed sweep (spec B§3), m/s.
inline constexpr double sweep_speeds[] = {0.2, 0.5, 1, 1.5, 2, 3, 5, 7, 10, 14, 18};

/// Everything that decides the numbers of a Monte Carlo.
struct campaign {
  scenario trajectory = scenario::fast();
  std::vector<filter_id> filters{filter_id::article};
  bool speed_log = false;
  int runs = 1;
  std::uint64_t seed = 1;
  bool sweep = false;  ///< every filter on CONST(U) for U in sweep_speeds, without and with the log
  error_model::variant F_variant = error_model::variant::coupled;
  double sigma_hm = 0.2;
  sensor_table::reading reading = sensor_table::reading::A;
  gnss_faults faults;           ///< GNSS outages and position jumps (in the order given)
  double gate_probability = 0;  ///< the NIS gate of every update (0: off)
};

/// One slice of a campaign split over machines: job j of the Monte Carlo (jobs numbered case by
/// case, run by run) belongs to shard j mod count. 0 <= index < count.
struct shard_spec {
  int index = 0;
  int count = 1;
};

/// "i/n" as given on the command line.
inline std::string name(const shard_spec& s) {
  return std::to_string(s.index) + "/" + std::to_string(s.count);
}

/// The options of the first run (seed c.seed) on `trajectory`, with or without the log: the one
/// place where a campaign's options become a run's.
inline run_options first_run(const campaign& c, const scenario& trajectory, bool speed_log) {
  run_options r;
  r.seed = c.seed;
  r.reading = c.reading;
  r.F_variant = c.F_variant;
  r.sigma_hm = c.sigma_hm;
  r.faults = c.faults;
  r.gate_probability = c.gate_probability;
  r.trajectory = trajectory;
  r.speed_log = speed_log;
  return r;
}

/// One case: a filter, the options of its first run, and how many seeds (seed, seed + 1, …).
struct case_spec {
  filter_id filter = filter_id::article;
  run_options options;
  int runs = 1;
};

/// The cases of a campaign: each filter on the scenario, or each filter × speed × log for the
/// sweep (without the log first, then with it).
inline std::vector<case_spec> build_cases(const campaign& c) {
  std::vector<case_spec> cases;
  for (filter_id f : c.filters) {
    if (!c.sweep) {
      cases.push_back({f, first_run(c, c.trajectory, c.speed_log), c.runs});
      continue;
    }
    for (double U : sweep_speeds)
      for (bool log : {false, true})
        cases.push_back({f, first_run(c, scenario::constant_speed(U), log), c.runs});
  }
  return cases;
}

}  // namespace hydrofoil
