// SPDX-License-Identifier: MIT
// The linear systems of linear_bench (x_{k+1} = A x_k + w, z = H x + v, sizes N = 2, 6, 13 and 30
// with M = 1, 3, 5 and 10) and its predict and update benchmarks, shared by its translation units:
// one per filter (linear/<filter>.cpp), so that the four filters' instantiations, the N = 30 ones
// above all, compile in parallel, and linear_bench.cpp with the products and checks.
#pragma once

#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

#include "kf/random.hpp"
#include "kf/types.hpp"

namespace kf_linear_bench {

/// x_{k+1} = A x_k + w with an analytic F.
template <int N>
struct linear_process {
  using state = kf::vector<N>;
  kf::matrix<N, N> A;
  kf::matrix<N, N> Qd;
  state f(const state& x, double) const { return A * x; }
  kf::matrix<N, N> F(const state&, double) const { return A; }
  kf::matrix<N, N> Q(const state&, double) const { return Qd; }
};

/// z = H x + v with a dense H.
template <int N, int M>
struct linear_measurement {
  using state = kf::vector<N>;
  using measurement = kf::vector<M>;
  kf::matrix<M, N> Hm;
  kf::matrix<M, M> Rm;
  measurement h(const state& x) const { return Hm * x; }
  kf::matrix<M, N> H(const state&) const { return Hm; }
  kf::matrix<M, M> R(const state&) const { return Rm; }
};

template <int R, int C>
kf::matrix<R, C> random_matrix(kf::random_generator& rng) {
  kf::matrix<R, C> m;
  for (int j = 0; j < C; ++j)
    for (int i = 0; i < R; ++i) m(i, j) = rng.normal();
  return m;
}

/// A random system near the identity (stable enough over the 100 steps between restarts), SPD
/// Q, R and P0.
template <int N, int M>
struct linear_system {
  linear_process<N> process;
  linear_measurement<N, M> sensor;
  kf::vector<N> x0;
  kf::matrix<N, N> P0;
  kf::vector<M> z;

  linear_system() {
    kf::random_generator rng(N * 100 + M);
    process.A = kf::matrix<N, N>::Identity() + 0.05 / N * random_matrix<N, N>(rng);
    const kf::matrix<N, N> B = random_matrix<N, N>(rng);
    process.Qd = 0.01 * B * B.transpose() / N + 0.001 * kf::matrix<N, N>::Identity();
    sensor.Hm = random_matrix<M, N>(rng);
    const kf::matrix<M, M> C = random_matrix<M, M>(rng);
    sensor.Rm = 0.5 * C * C.transpose() / M + 0.1 * kf::matrix<M, M>::Identity();
    x0 = random_matrix<N, 1>(rng);
    const kf::matrix<N, N> D = random_matrix<N, N>(rng);
    P0 = D * D.transpose() / N + kf::matrix<N, N>::Identity();
    z = random_matrix<M, 1>(rng);
  }
};

template <int N>
constexpr int measurements = N == 2    ? 1
                             : N == 6  ? 3
                             : N == 13 ? 5
                                       : 10;

template <int N>
const linear_system<N, measurements<N>>& system() {
  static const linear_system<N, measurements<N>> s;
  return s;
}

[[noreturn]] inline void fail(const char* what) {
  std::fprintf(stderr, "linear_bench: %s was rejected\n", what);
  std::abort();
}

/// One predict; the filter restarts every 100 calls.
template <template <class> class Filter, int N>
void linear_predict(benchmark::State& st) {
  const auto& s = system<N>();
  const Filter<linear_process<N>> start(s.process, s.x0, s.P0);
  auto f = start;
  int i = 0;
  for (auto _ : st) {
    if (!f.predict(0.01)) fail("predict");
    benchmark::DoNotOptimize(f);
    if (++i == 100) {
      i = 0;
      f = start;
    }
  }
}

/// One update of the same prior (its copy is inside the timing).
template <template <class> class Filter, int N>
void linear_update(benchmark::State& st) {
  const auto& s = system<N>();
  const Filter<linear_process<N>> prior(s.process, s.x0, s.P0);
  for (auto _ : st) {
    auto f = prior;
    if (!f.update(s.sensor, s.z)) fail("update");
    benchmark::DoNotOptimize(f);
  }
}

/// The predict and update benchmarks of one filter at the four sizes.
#define KF_LINEAR_FILTER_BENCH(filter, N)               \
  BENCHMARK(kf_linear_bench::linear_predict<filter, N>) \
      ->Name("linear_predict/kf_" #filter "/" #N);      \
  BENCHMARK(kf_linear_bench::linear_update<filter, N>)->Name("linear_update/kf_" #filter "/" #N)
#ifndef KF_BENCHMARK_SMOKE
#define KF_LINEAR_FILTER_BENCHES(filter) \
  KF_LINEAR_FILTER_BENCH(filter, 2);     \
  KF_LINEAR_FILTER_BENCH(filter, 6);     \
  KF_LINEAR_FILTER_BENCH(filter, 13);    \
  KF_LINEAR_FILTER_BENCH(filter, 30)
#else  // CI's smoke build (benchmarks/CMakeLists.txt): the smallest size and the flagships' 13
#define KF_LINEAR_FILTER_BENCHES(filter) \
  KF_LINEAR_FILTER_BENCH(filter, 2);     \
  KF_LINEAR_FILTER_BENCH(filter, 13)
#endif

}  // namespace kf_linear_bench
