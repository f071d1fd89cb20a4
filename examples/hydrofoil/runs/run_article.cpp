// SPDX-License-Identifier: MIT
// The article filter's run, compiled on its own (run_filter.hpp says why).
#include "hydrofoil/runs/article_run.hpp"
#include "hydrofoil/runs/run_filter.hpp"

namespace hydrofoil {

run_result run_article(const run_options& o) { return simulate(o); }

}  // namespace hydrofoil
