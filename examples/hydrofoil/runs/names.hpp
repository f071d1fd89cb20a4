// SPDX-License-Identifier: MIT
// The names of a run's options as the command line spells them and summary.json, shard.json and
// the app's messages write them: the scenario, the F variant, the sensor-table reading and the
// GNSS faults. One spelling for reading and writing, so that a campaign's canonical command line
// (app/command_line.hpp) parses back to the same options.
#pragma once

#include <charconv>
#include <string>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/sim/faults.hpp"
#include "hydrofoil/sim/scenario.hpp"
#include "hydrofoil/spec/sensor_table.hpp"

namespace hydrofoil {

/// The shortest text that reads back as v (0.2, 18, 1.5).
inline std::string shortest(double v) {
  char buf[32];
  const auto r = std::to_chars(buf, buf + sizeof buf, v);
  return std::string(buf, r.ptr);
}

/// "fast", "slow" or "const:U" (U in m/s, as given).
inline std::string name(const scenario& s) {
  switch (s.kind) {
    case scenario::variant::fast:
      return "fast";
    case scenario::variant::slow:
      return "slow";
    case scenario::variant::constant_speed:
      return "const:" + shortest(s.U);
  }
  return "unknown";
}

inline std::string name(error_model::variant v) {
  return v == error_model::variant::coupled ? "coupled" : "literal";
}

inline std::string name(sensor_table::reading r) {
  return r == sensor_table::reading::A ? "A" : "B";
}

/// "START:DURATION" of --gnss-outage, in seconds as given.
inline std::string name(const gnss_outage& o) {
  return shortest(o.window.start) + ":" + shortest(o.window.duration);
}

/// "START:DURATION:METERS" of --gnss-jump.
inline std::string name(const gnss_jump& j) {
  return shortest(j.window.start) + ":" + shortest(j.window.duration) + ":" + shortest(j.north_m);
}

}  // namespace hydrofoil
