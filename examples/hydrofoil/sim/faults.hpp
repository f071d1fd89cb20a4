// SPDX-License-Identifier: MIT
// GNSS faults injected into a run (--gnss-outage, --gnss-jump) and the tally of the 1 Hz updates
// each filter made of them (attempted, accepted, rejected by the NIS gate, skipped by an outage).
// The faults act on the fix the receiver delivers, after the sensor noise is drawn, so that a run
// with faults sees the same noise as the run without them wherever a fix is delivered.
#pragma once

#include <cstdint>
#include <optional>
#include <vector>

#include "hydrofoil/sim/sensors.hpp"
#include "hydrofoil/spec/constants.hpp"

namespace hydrofoil {

/// A window of epochs [start, start + duration) in seconds: the 1 Hz epochs t it holds are those
/// with start <= t < start + duration.
struct fault_window {
  double start = 0;
  double duration = 0;
  bool covers(double t) const { return t >= start && t < start + duration; }
};

/// No GNSS fix inside the window.
struct gnss_outage {
  fault_window window;
};

/// The position fixes inside the window offset by north_m metres to the north (latitude +
/// north_m / R); the velocity is untouched.
struct gnss_jump {
  fault_window window;
  double north_m = 0;
};

/// The faults of one run; empty = the fault-free run.
struct gnss_faults {
  std::vector<gnss_outage> outages;
  std::vector<gnss_jump> jumps;

  bool empty() const { return outages.empty() && jumps.empty(); }

  bool in_outage(double t) const {
    for (const gnss_outage& o : outages)
      if (o.window.covers(t)) return true;
    return false;
  }

  bool jumped(double t) const {
    for (const gnss_jump& j : jumps)
      if (j.window.covers(t)) return true;
    return false;
  }

  /// The fix delivered at epoch t from the simulated fix z: none inside an outage, else z with
  /// the offsets of every jump covering t added to its latitude.
  std::optional<gnss_sample> deliver(double t, gnss_sample z) const {
    if (in_outage(t)) return std::nullopt;
    for (const gnss_jump& j : jumps)
      if (j.window.covers(t)) z.phi += j.north_m / R_earth;
    return z;
  }
};

/// The updates of one kind: every attempt is accepted or rejected by the NIS gate (any other
/// failure of an update is an error, not a count).
struct update_tally {
  std::int64_t attempted = 0;
  std::int64_t accepted = 0;
  std::int64_t rejected = 0;  ///< by the NIS gate: x and P left as they were

  /// Records one attempt.
  void add(bool was_accepted) {
    ++attempted;
    ++(was_accepted ? accepted : rejected);
  }

  update_tally& operator+=(const update_tally& o) {
    attempted += o.attempted;
    accepted += o.accepted;
    rejected += o.rejected;
    return *this;
  }
  friend bool operator==(const update_tally&, const update_tally&) = default;
};

/// What the 1 Hz updates of one run (or the sum of several) did.
struct update_counts {
  /// The updates carrying a GNSS fix: the article's 5-component update (with the speed log for
  /// the article filter with --speed-log), one per epoch with a fix.
  update_tally gnss;
  std::int64_t gnss_outage = 0;           ///< epochs without a fix (inside an outage)
  std::int64_t gnss_jumped = 0;           ///< attempts whose fix was offset by a jump
  std::int64_t gnss_jumped_rejected = 0;  ///< of those, rejected by the gate
  /// The height pseudo-measurement h = 0 on its own (with the speed log for the article filter),
  /// at the epochs where no fix was applied: in an outage or after the gate rejected the fix.
  update_tally height;
  /// kf's filters' separate speed-log update (--speed-log); the article filter folds the log into
  /// the GNSS or height update and leaves this at zero.
  update_tally speed_log;

  /// Records the attempt of the GNSS update at epoch t.
  void add_gnss(bool was_accepted, bool was_jumped) {
    gnss.add(was_accepted);
    if (!was_jumped) return;
    ++gnss_jumped;
    if (!was_accepted) ++gnss_jumped_rejected;
  }

  update_counts& operator+=(const update_counts& o) {
    gnss += o.gnss;
    gnss_outage += o.gnss_outage;
    gnss_jumped += o.gnss_jumped;
    gnss_jumped_rejected += o.gnss_jumped_rejected;
    height += o.height;
    speed_log += o.speed_log;
    return *this;
  }
  friend bool operator==(const update_counts&, const update_counts&) = default;
};

}  // namespace hydrofoil
