// SPDX-License-Identifier: MIT
// The app's view of the error budget (runs/budget.hpp): budget.json and the table kf-hydrofoil
// --budget prints.
#pragma once

#include <algorithm>
#include <cstdio>
#include <nlohmann/json.hpp>
#include <vector>

#include "hydrofoil/runs/budget.hpp"

namespace hydrofoil {

/// {"t": …, "sum_vs_total": …, "outputs": [{"name", "unit", "sigma", "sources": [{"source",
/// "kind", "variance", "share"}…]}…]}, sources in the order the budget met them.
inline nlohmann::ordered_json budget_json(const budget_result& b) {
  nlohmann::ordered_json j;
  j["t"] = b.t;
  j["sum_vs_total"] = b.sum_vs_total;
  j["outputs"] = nlohmann::ordered_json::array();
  for (const budget_output& out : b.outputs) {
    nlohmann::ordered_json o;
    o["name"] = out.name;
    o["unit"] = out.unit;
    o["sigma"] = out.sigma;
    o["sources"] = nlohmann::ordered_json::array();
    for (const auto& s : out.sources)
      o["sources"].push_back(
          {{"source", s.source}, {"kind", s.kind}, {"variance", s.variance}, {"share", s.share}});
    j["outputs"].push_back(o);
  }
  return j;
}

/// One block per output: sigma, then each source's share of the variance, largest first.
inline void print_budget(const budget_result& b) {
  std::printf("error budget at t = %.0f s (shares of the variance; they sum to 1)\n", b.t);
  for (const budget_output& out : b.outputs) {
    std::printf("  %s: sigma %.4g %s\n", out.name.c_str(), out.sigma, out.unit.c_str());
    std::vector<budget_output::source_share> sorted = out.sources;
    std::sort(sorted.begin(), sorted.end(),
              [](const auto& a, const auto& c) { return a.share > c.share; });
    for (const auto& s : sorted)
      std::printf("    %6.2f %%  %s (%s)\n", 100.0 * s.share, s.source.c_str(), s.kind.c_str());
  }
}

}  // namespace hydrofoil
