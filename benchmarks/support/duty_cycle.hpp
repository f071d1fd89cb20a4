// SPDX-License-Identifier: MIT
// The harness of the duty-cycle benchmarks (hydrofoil_bench, light_bench): one GNSS second
// replayed from the same start, as 100 predicts and one update (duty_cycle/*), and the predict
// and the update alone, for kf's filters and for the baselines written the way users write them
// (support/minimal_ekf.hpp, support/minimal_ukf.hpp), all driven alike.
//
// A recording is a struct that holds what is replayed:
//   inputs        a range of process inputs, one per predict;
//   dt            the step;
//   make<Filter>() the filter at the start of the second;
//   update(filter) the second's measurement update (it aborts if a kf filter rejects it).
//   get()         static: the recording, made once on first use, outside every timing.
//
// duty_cycle/* reports the heap allocations per iteration as `heap_allocations` when the binary
// counts them (support/count_heap.hpp, included by one of its units).
#pragma once

#include <benchmark/benchmark.h>

#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <string>

namespace kf_bench {

/// The heap allocations of the process so far, and whether they are counted (by
/// support/count_heap.hpp, in a binary that includes it).
inline std::atomic<std::size_t> heap_allocations{0};
inline std::atomic<bool> heap_counted{false};

[[noreturn]] inline void rejected(const char* what) {
  std::fprintf(stderr, "benchmark: %s was rejected\n", what);
  std::abort();
}

/// One predict: a kf filter's status is checked (a rejected step would time nothing), a
/// baseline's predict returns nothing.
template <class Filter, class Input>
void predict_once(Filter& f, const Input& u, double dt) {
  if constexpr (requires { f.predict(u, dt).status; }) {
    if (!f.predict(u, dt)) rejected("predict");
  } else {
    f.predict(u, dt);
  }
}

/// 100 predicts and the update, from the same start every iteration (the copy of the starting
/// filter is inside the timing: ~1.5 kB at 13 states, under 1% of the cycle).
template <class Recording, class Filter>
void duty_cycle(benchmark::State& st) {
  const Recording& d = Recording::get();
  const Filter start = d.template make<Filter>();
  const std::size_t allocations_before = heap_allocations.load();
  for (auto _ : st) {
    Filter f = start;
    for (const auto& u : d.inputs) predict_once(f, u, d.dt);
    d.update(f);
    benchmark::DoNotOptimize(f);
  }
  if (heap_counted.load())
    st.counters["heap_allocations"] =
        static_cast<double>(heap_allocations.load() - allocations_before) /
        static_cast<double>(st.iterations());
}

/// One predict; the filter restarts at the end of the second (the restart's copy is 1% of the
/// calls).
template <class Recording, class Filter>
void predict(benchmark::State& st) {
  const Recording& d = Recording::get();
  const Filter start = d.template make<Filter>();
  Filter f = start;
  auto u = d.inputs.begin();
  for (auto _ : st) {
    predict_once(f, *u, d.dt);
    benchmark::DoNotOptimize(f);
    if (++u == d.inputs.end()) {
      u = d.inputs.begin();
      f = start;
    }
  }
}

/// The update of the filter after the second's predicts (a copy of that filter per call, inside
/// the timing).
template <class Recording, class Filter>
void update(benchmark::State& st) {
  const Recording& d = Recording::get();
  Filter prior = d.template make<Filter>();
  for (const auto& u : d.inputs) predict_once(prior, u, d.dt);
  for (auto _ : st) {
    Filter f = prior;
    d.update(f);
    benchmark::DoNotOptimize(f);
  }
}

/// Registers duty_cycle<suffix>/<name>, predict<suffix>/<name> and update<suffix>/<name> for
/// Filter on Recording; returns true (for the static initialiser of KF_DUTY_CYCLE_BENCH).
template <class Recording, class Filter>
bool register_duty_cycle(const std::string& suffix, const std::string& name) {
  benchmark::RegisterBenchmark(("duty_cycle" + suffix + "/" + name).c_str(),
                               &duty_cycle<Recording, Filter>);
  benchmark::RegisterBenchmark(("predict" + suffix + "/" + name).c_str(),
                               &predict<Recording, Filter>);
  benchmark::RegisterBenchmark(("update" + suffix + "/" + name).c_str(),
                               &update<Recording, Filter>);
  return true;
}

}  // namespace kf_bench

#define KF_BENCH_CONCAT_(a, b) a##b
#define KF_BENCH_CONCAT(a, b) KF_BENCH_CONCAT_(a, b)

/// Registers duty_cycle<suffix>/<name>, predict<suffix>/<name> and update<suffix>/<name> for the
/// filter type `name` on the recording type `recording`, at namespace scope.
#define KF_DUTY_CYCLE_BENCH(recording, suffix, name)                               \
  [[maybe_unused]] const bool KF_BENCH_CONCAT(kf_bench_registered_, __COUNTER__) = \
      kf_bench::register_duty_cycle<recording, name>(suffix, #name)
