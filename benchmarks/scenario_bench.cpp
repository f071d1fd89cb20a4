// SPDX-License-Identifier: MIT
// The hydrofoil's whole FAST scenario and its Monte Carlo:
//   scenario/<filter>: 1200 s of FAST at 100 Hz, 120 000 predicts (one IMU sample each) and 1200
//     GNSS + height updates, on sensor data recorded once (the filter's time only);
//   monte_carlo/threads:<n>: whole app runs (run_filter: truth, sensors and the EKF at the app's
//     10 Hz covariance steps) spread over n threads, in runs per second of wall time; the ratio of
//     the 2-thread to the 1-thread rate is the Monte Carlo's scaling.
#include <benchmark/benchmark.h>

#include <atomic>
#include <cstdio>
#include <cstdlib>
#include <thread>
#include <vector>

#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/kf_model/measurements.hpp"
#include "hydrofoil/runs/run.hpp"
#include "hydrofoil/runs/run_filter.hpp"
#include "kf/ekf.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/ukf.hpp"

namespace {

using hydrofoil::gnss_fix_measurement;
using hydrofoil::imu_block;
using hydrofoil::imu_sample;
using hydrofoil::ins_model;
using hydrofoil::ins_model_analytic;
using state = ins_model::state;
using covariance = ins_model::covariance;

/// FAST with seed 1, recorded: 120 000 one-sample IMU blocks and 1200 GNSS fixes.
struct recorded_fast {
  ins_model_analytic model;
  gnss_fix_measurement fix;
  state x0;
  covariance P0;
  std::vector<imu_block> blocks;
  std::vector<gnss_fix_measurement::measurement> fixes;

  recorded_fast() {
    hydrofoil::run_options o;
    o.seed = 1;
    hydrofoil::run_world world(o);
    model.table = world.instruments.table();
    fix.table = model.table;
    x0 = ins_model::initial_state(world.ic);
    P0 = model.P0(x0, world.m0);
    blocks.resize(static_cast<std::size_t>(hydrofoil::n_steps));
    fixes.reserve(static_cast<std::size_t>(hydrofoil::n_steps / hydrofoil::steps_per_epoch));
    imu_sample previous = world.m0;
    for (int k = 1; k <= hydrofoil::n_steps; ++k) {
      world.truth.advance();
      imu_block& b = blocks[static_cast<std::size_t>(k - 1)];
      b.previous = previous;
      b.push(world.instruments.measure(world.truth.sample()));
      previous = b.last();
      if (k % hydrofoil::steps_per_epoch == 0)
        fixes.push_back(gnss_fix_measurement::from(world.instruments.gnss(world.truth.sample())));
    }
  }
};

const recorded_fast& fast() {
  static const recorded_fast d;
  return d;
}

[[noreturn]] void fail(const char* what, std::size_t k) {
  std::fprintf(stderr, "scenario_bench: %s rejected at step %zu\n", what, k);
  std::abort();
}

template <class Filter>
void scenario(benchmark::State& st) {
  const recorded_fast& d = fast();
  using process = typename Filter::process_type;
  const process model{d.model};
  for (auto _ : st) {
    Filter f(model, d.x0, d.P0);
    std::size_t epoch = 0;
    for (std::size_t k = 0; k < d.blocks.size(); ++k) {
      if (!f.predict(d.blocks[k], hydrofoil::dt_imu)) fail("predict", k);
      if ((k + 1) % hydrofoil::steps_per_epoch == 0)
        if (!f.update(d.fix, d.fixes[epoch++])) fail("update", k);
    }
    benchmark::DoNotOptimize(f);
  }
  st.counters["predicts"] = static_cast<double>(d.blocks.size());
  st.counters["updates"] = static_cast<double>(d.fixes.size());
}

BENCHMARK(scenario<kf::ekf<ins_model_analytic>>)
    ->Name("scenario/kf_ekf")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(scenario<kf::ekf<ins_model>>)->Name("scenario/kf_ekf_ad")->Unit(benchmark::kMillisecond);
BENCHMARK(scenario<kf::ukf<ins_model>>)->Name("scenario/kf_ukf")->Unit(benchmark::kMillisecond);
BENCHMARK(scenario<kf::sr_ekf<ins_model_analytic>>)
    ->Name("scenario/kf_sr_ekf")
    ->Unit(benchmark::kMillisecond);
BENCHMARK(scenario<kf::sr_ukf<ins_model>>)
    ->Name("scenario/kf_sr_ukf")
    ->Unit(benchmark::kMillisecond);

/// `runs` whole app runs (FAST, EKF, seeds 1…runs) over `threads` threads, each thread taking
/// the next seed until none is left; runs/s of wall time.
void monte_carlo(benchmark::State& st) {
  const int threads = static_cast<int>(st.range(0));
  constexpr int runs = 4;
  for (auto _ : st) {
    std::atomic<int> next{0};
    std::vector<double> final_sigma(runs);  // one slot per run: the threads share nothing else
    auto worker = [&] {
      for (int r = next++; r < runs; r = next++) {
        hydrofoil::run_options o;
        o.seed = static_cast<std::uint64_t>(r + 1);
        const hydrofoil::run_result result = hydrofoil::run_filter(hydrofoil::filter_id::ekf, o);
        final_sigma[static_cast<std::size_t>(r)] = result.epochs.back().trim_sigma;
      }
    };
    std::vector<std::thread> pool;
    for (int t = 0; t < threads; ++t) pool.emplace_back(worker);
    for (std::thread& t : pool) t.join();
    benchmark::DoNotOptimize(final_sigma.data());
  }
  st.SetItemsProcessed(st.iterations() * runs);
}
BENCHMARK(monte_carlo)
    ->Name("monte_carlo/threads")
    ->Arg(1)
    ->Arg(2)
    ->UseRealTime()
    ->Unit(benchmark::kMillisecond);

}  // namespace
