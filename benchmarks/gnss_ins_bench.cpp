// SPDX-License-Identifier: MIT
// kf-gnss-ins's whole car drive (549 s of real data: 54 858 IMU samples, 2 197 GNSS epochs, the
// standard 11 outages) through each of kf's filters, causal, and the EKF's pass with its RTS
// smoother: what one recording costs (docs/gnss-ins.md, "Speed"; docs/benchmarks.md). The files
// are read once, outside the timing. CPU time is the figure (Google Benchmark's "CPU" column);
// one pass of a filter is one iteration.
#include <benchmark/benchmark.h>

#include "gnss_ins/data/recording.hpp"
#include "gnss_ins/runs/pass.hpp"
#include "gnss_ins/runs/run_filter.hpp"

namespace {

using namespace gnss_ins;

const data::recording& drive() {
  static const data::recording r =
      data::load(std::filesystem::path(KF_GNSS_DATA_DIR) / "drive_0708", data::drive_setup());
  return r;
}

void whole_drive(benchmark::State& state, const char* filter, bool smooth) {
  const data::recording& r = drive();
  runs::pass_options o;
  o.outages = runs::standard_outages(r);
  o.smooth = smooth;
  std::size_t steps = 0;
  for (auto _ : state) {
    const runs::pass_result p = runs::run_filter(filter, r, o);
    steps = p.steps;
    benchmark::DoNotOptimize(p.causal.back().antenna);
  }
  state.counters["predictions"] = static_cast<double>(steps);
  state.counters["recording_s"] = r.gnss.back().t - r.gnss.front().t;
}

}  // namespace

BENCHMARK_CAPTURE(whole_drive, ekf, "ekf", false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(whole_drive, sr_ekf, "sr-ekf", false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(whole_drive, ukf, "ukf", false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(whole_drive, sr_ukf, "sr-ukf", false)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(whole_drive, ekf_and_rts, "ekf", true)->Unit(benchmark::kMillisecond);
BENCHMARK_CAPTURE(whole_drive, ukf_and_unscented_rts, "ukf", true)->Unit(benchmark::kMillisecond);
