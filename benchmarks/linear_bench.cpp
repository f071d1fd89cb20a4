// SPDX-License-Identifier: MIT
// Predict and update on linear models of sizes N = 2, 6, 13 and 30 (M = 1, 3, 5 and 10
// measurements) for kf's four filters: the filters' own arithmetic, with models that cost almost
// nothing. Also the products every step is made of, F P Fᵀ by Eigen's own product and by kf's
// (include/kf/detail/products.hpp): they decide which kernel kf uses at which size.
//   linear_predict/<filter>/<N>, linear_update/<filter>/<N>, sandwich/{eigen,kf}/<N>
// and peak/fma, the machine's measured double-precision multiply-add rate (the flop-count floors
// of docs/benchmarks.md divide by it). The filters' benchmarks are in linear/<filter>.cpp, one
// translation unit each (sr_ukf's two: sr_ukf_large.cpp), which compile in parallel, on the
// systems of linear/system.hpp.
#include <benchmark/benchmark.h>

#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky.hpp"
#include "kf/detail/products.hpp"
#include "linear/system.hpp"

namespace {

using kf_linear_bench::system;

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

#define KF_PRODUCT_BENCH(N)                                 \
  BENCHMARK(sandwich_eigen<N>)->Name("sandwich/eigen/" #N); \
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

KF_PRODUCT_BENCH(2);
KF_PRODUCT_BENCH(6);
KF_PRODUCT_BENCH(13);
KF_PRODUCT_BENCH(30);

BENCHMARK(finite_kf<13>)->Name("checks/finite_kf/13");
BENCHMARK(finite_eigen<13>)->Name("checks/finite_eigen_allFinite/13");
BENCHMARK(is_psd_diagonal<13>)->Name("checks/is_psd_gershgorin_diagonal_Q/13");
BENCHMARK(is_psd_dense<13>)->Name("checks/is_psd_cholesky_dense_Q/13");
BENCHMARK(psd_cholesky_only<13>)->Name("checks/psd_cholesky_alone/13");

}  // namespace
