// SPDX-License-Identifier: MIT
// Predict and update on linear models of sizes N = 2, 6, 13 and 30 (M = 1, 3, 5 and 10
// measurements) for kf's four filters: the filters' own arithmetic, with models that cost almost
// nothing. Also the products every step is made of, F P Fᵀ by Eigen's own product and by kf's
// (include/kf/detail/products.hpp): they decide which kernel kf uses at which size.
//   linear_predict/<filter>/<N>, linear_update/<filter>/<N>, sandwich/{eigen,kf}/<N>
// and peak/fma, the machine's measured double-precision multiply-add rate (the flop-count floors
// of docs/benchmarks.md divide by it).
#include <benchmark/benchmark.h>

#include <cstdio>
#include <cstdlib>

#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky.hpp"
#include "kf/detail/products.hpp"
#include "kf/ekf.hpp"
#include "kf/random.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/ukf.hpp"

namespace {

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

[[noreturn]] void fail(const char* what) {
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

/// F P Fᵀ + Q by Eigen's product, as most code writes it.
template <int N>
void sandwich_eigen(benchmark::State& st) {
  const auto& s = system<N>();
  const kf::matrix<N, N>& F = s.process.A;
  kf::matrix<N, N> P = s.P0;
  for (auto _ : st) {
    P = F * P * F.transpose() + s.process.Qd;
    benchmark::DoNotOptimize(P);
    P = s.P0;
  }
}

/// F P Fᵀ + Q by kf::detail::sandwich.
template <int N>
void sandwich_kf(benchmark::State& st) {
  const auto& s = system<N>();
  const kf::matrix<N, N>& F = s.process.A;
  kf::matrix<N, N> P = s.P0;
  for (auto _ : st) {
    P = kf::detail::sandwich(F, P) + s.process.Qd;
    benchmark::DoNotOptimize(P);
    P = s.P0;
  }
}

/// The finiteness check of every filter step, kf's vectorised sum against Eigen's allFinite(),
/// on an N × N covariance (three such checks run per EKF predict).
template <int N>
void finite_kf(benchmark::State& st) {
  kf::matrix<N, N> P = system<N>().P0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(P);
    bool ok = kf::detail::finite(P);
    benchmark::DoNotOptimize(ok);
  }
}
template <int N>
void finite_eigen(benchmark::State& st) {
  kf::matrix<N, N> P = system<N>().P0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(P);
    bool ok = P.allFinite();
    benchmark::DoNotOptimize(ok);
  }
}

/// The process-noise check of every covariance-form predict: kf::detail::is_psd on a diagonal Q
/// (settled by the Gershgorin test) and on a dense one (the Cholesky decides), against the
/// rounding-tolerant Cholesky alone.
template <int N>
void is_psd_diagonal(benchmark::State& st) {
  kf::matrix<N, N> Q = system<N>().process.Qd.diagonal().asDiagonal();
  for (auto _ : st) {
    benchmark::DoNotOptimize(Q);
    bool ok = kf::detail::is_psd(Q);
    benchmark::DoNotOptimize(ok);
  }
}
template <int N>
void is_psd_dense(benchmark::State& st) {
  kf::matrix<N, N> Q = system<N>().P0;
  for (auto _ : st) {
    benchmark::DoNotOptimize(Q);
    bool ok = kf::detail::is_psd(Q);
    benchmark::DoNotOptimize(ok);
  }
}
template <int N>
void psd_cholesky_only(benchmark::State& st) {
  kf::matrix<N, N> Q = system<N>().process.Qd.diagonal().asDiagonal();
  kf::matrix<N, N> L;
  for (auto _ : st) {
    benchmark::DoNotOptimize(Q);
    bool ok = kf::detail::psd_cholesky(Q, L);
    benchmark::DoNotOptimize(ok);
    benchmark::DoNotOptimize(L);
  }
}

template <class P>
using ekf = kf::ekf<P>;
template <class P>
using ukf = kf::ukf<P>;
template <class P>
using sr_ekf = kf::sr_ekf<P>;
template <class P>
using sr_ukf = kf::sr_ukf<P>;

#define KF_LINEAR_BENCH(N)                                                    \
  BENCHMARK(linear_predict<ekf, N>)->Name("linear_predict/kf_ekf/" #N);       \
  BENCHMARK(linear_predict<ukf, N>)->Name("linear_predict/kf_ukf/" #N);       \
  BENCHMARK(linear_predict<sr_ekf, N>)->Name("linear_predict/kf_sr_ekf/" #N); \
  BENCHMARK(linear_predict<sr_ukf, N>)->Name("linear_predict/kf_sr_ukf/" #N); \
  BENCHMARK(linear_update<ekf, N>)->Name("linear_update/kf_ekf/" #N);         \
  BENCHMARK(linear_update<ukf, N>)->Name("linear_update/kf_ukf/" #N);         \
  BENCHMARK(linear_update<sr_ekf, N>)->Name("linear_update/kf_sr_ekf/" #N);   \
  BENCHMARK(linear_update<sr_ukf, N>)->Name("linear_update/kf_sr_ukf/" #N);   \
  BENCHMARK(sandwich_eigen<N>)->Name("sandwich/eigen/" #N);                   \
  BENCHMARK(sandwich_kf<N>)->Name("sandwich/kf/" #N)

/// Independent multiply-adds on 128 doubles (16 AVX-512 registers' worth: enough chains to
/// cover the FMA latency), vectorised by the compiler at the build's SIMD width: flops per
/// second, the "peak" the flop-count floors of docs/benchmarks.md divide by.
void peak_fma(benchmark::State& st) {
  constexpr int width = 128;
  constexpr int rounds = 64;
  alignas(64) double a[width], b[width], c[width];
  for (int i = 0; i < width; ++i) {
    a[i] = 1.0;
    b[i] = 0.999999;
    c[i] = 1e-9;
  }
  for (auto _ : st) {
    for (int r = 0; r < rounds; ++r)
      for (int i = 0; i < width; ++i) a[i] = a[i] * b[i] + c[i];
    benchmark::DoNotOptimize(a);
  }
  st.counters["flops"] =
      benchmark::Counter(2.0 * width * rounds, benchmark::Counter::kIsIterationInvariantRate);
}
BENCHMARK(peak_fma)->Name("peak/fma");

KF_LINEAR_BENCH(2);
KF_LINEAR_BENCH(6);
KF_LINEAR_BENCH(13);
KF_LINEAR_BENCH(30);

BENCHMARK(finite_kf<13>)->Name("checks/finite_kf/13");
BENCHMARK(finite_eigen<13>)->Name("checks/finite_eigen_allFinite/13");
BENCHMARK(is_psd_diagonal<13>)->Name("checks/is_psd_gershgorin_diagonal_Q/13");
BENCHMARK(is_psd_dense<13>)->Name("checks/is_psd_cholesky_dense_Q/13");
BENCHMARK(psd_cholesky_only<13>)->Name("checks/psd_cholesky_alone/13");

}  // namespace
