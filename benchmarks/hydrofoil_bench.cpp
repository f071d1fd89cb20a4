// SPDX-License-Identifier: MIT
// The 13-state hydrofoil AHRS/INS (examples/hydrofoil) per call: predict at 100 Hz (one IMU
// sample per block), the article's 5-component GNSS + height update, and the duty cycle of one
// GNSS second (100 predicts + 1 update), for kf's four filters and two baselines written the way
// users write them today. The benchmark names are stable so that runs compare by machine:
//   duty_cycle/<name>, predict/<name>, update/<name> with <name> one of
//   kf_ekf (analytic F), kf_ekf_ad (F by AD), kf_ukf, kf_sr_ekf (analytic F), kf_sr_ukf,
//   textbook_ekf (Eigen::MatrixXd, the plain formulas), handwritten_ekf (fixed-size Eigen, by
//   hand).
// Every filter runs the same model functions (f, F, Q, h, R) on the same recorded FAST data, so
// the differences are the filters' own. model/* times the model functions alone: the part of each
// predict that no filter can save.
#include <benchmark/benchmark.h>

#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <atomic>
#include <cstddef>
#include <cstdio>
#include <cstdlib>
#include <vector>

#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/kf_model/measurements.hpp"
#include "hydrofoil/runs/run.hpp"
#include "kf/ekf.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/ukf.hpp"

// Every heap allocation of the process, counted: malloc is interposed (glibc resolves the
// executable's malloc first and __libc_malloc is its own), so Eigen's dynamic matrices, which
// allocate through std::malloc rather than operator new, are counted too. duty_cycle/* reports
// the count per iteration as `heap_allocations`. Not under AddressSanitizer, whose runtime owns
// malloc and free (an interposed malloc would hand its free pointers it never allocated): the
// sanitizer build runs these benchmarks as smoke tests only, without the counter.
#if defined(__SANITIZE_ADDRESS__)
#define KF_BENCH_COUNTS_HEAP 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define KF_BENCH_COUNTS_HEAP 0
#endif
#endif
#ifndef KF_BENCH_COUNTS_HEAP
#define KF_BENCH_COUNTS_HEAP 1
#endif

namespace {
std::atomic<std::size_t> heap_allocations{0};
}
#if KF_BENCH_COUNTS_HEAP
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) noexcept {
  heap_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
#endif

namespace {

using hydrofoil::gnss_fix_measurement;
using hydrofoil::imu_block;
using hydrofoil::imu_sample;
using hydrofoil::ins_model;
using hydrofoil::ins_model_analytic;
using state = ins_model::state;
using covariance = ins_model::covariance;
constexpr int N = ins_model::size;
constexpr int cycle = hydrofoil::steps_per_epoch;  // predicts per GNSS update

/// The GNSS fix with its analytic H: it selects v_N, v_E, phi, h, lambda (all of sign +1).
struct gnss_fix_analytic : gnss_fix_measurement {
  kf::matrix<5, N> H(const state&) const { return hydrofoil::error_model::H_gnss(); }
};

/// The analytic model without its joint `linearize`: kf calls f, F and Q one by one, as the
/// baselines do (predict/kf_ekf_separate shows what the joint linearization saves).
struct ins_model_separate : ins_model {
  kf::matrix<N, N> F(const state& x, const imu_block& u, double dt) const {
    return ins_model_analytic::F_from(x, u.previous, start_of(x, u.previous), dt);
  }
};

/// One GNSS second of FAST (seed 1, starting at t = 0): the initial state and covariance, the
/// 100 one-sample IMU blocks and the fix at its end. Recorded once; every benchmark replays it.
struct recorded_second {
  ins_model_analytic model;
  state x0;
  covariance P0;
  std::array<imu_block, cycle> blocks;
  gnss_fix_measurement::measurement z;
  gnss_fix_analytic fix;

  recorded_second() {
    hydrofoil::run_options o;
    o.seed = 1;
    hydrofoil::run_world world(o);
    model.table = world.instruments.table();
    x0 = ins_model::initial_state(world.ic);
    P0 = model.P0(x0, world.m0);
    imu_sample previous = world.m0;
    for (imu_block& b : blocks) {
      world.truth.advance();
      b.previous = previous;
      b.push(world.instruments.measure(world.truth.sample()));
      previous = b.last();
    }
    z = gnss_fix_measurement::from(world.instruments.gnss(world.truth.sample()));
    fix.table = model.table;
  }
};

const recorded_second& data() {
  static const recorded_second d;
  return d;
}

[[noreturn]] void fail(const char* what) {
  std::fprintf(stderr, "hydrofoil_bench: %s was rejected\n", what);
  std::abort();
}

// ---------------------------------------------------------------------------------------------
// Baselines, written the way users write an EKF today, over the same model functions.

/// The textbook EKF with dynamic sizes: Eigen::MatrixXd and the formulas as printed,
/// P = F P Fᵀ + Q, K = P Hᵀ S⁻¹, P = (I − K H) P (the form most code uses).
struct textbook_ekf {
  ins_model_analytic model;
  Eigen::VectorXd x;
  Eigen::MatrixXd P;

  textbook_ekf(const ins_model_analytic& m, const state& x0, const covariance& P0)
      : model(m), x(x0), P(P0) {}

  void predict(const imu_block& u, double dt) {
    const state xs = x;
    const Eigen::MatrixXd F = model.F(xs, u, dt);
    const Eigen::MatrixXd Q = model.Q(xs, u, dt);
    x = model.f(xs, u, dt);
    P = F * P * F.transpose() + Q;
  }

  void update(const gnss_fix_analytic& m, const Eigen::VectorXd& z) {
    const state xs = x;
    const Eigen::MatrixXd H = m.H(xs);
    const Eigen::MatrixXd R = m.R(xs);
    const Eigen::VectorXd y = z - Eigen::VectorXd(m.h(xs));
    const Eigen::MatrixXd S = H * P * H.transpose() + R;
    const Eigen::MatrixXd K = P * H.transpose() * S.inverse();
    x = x + K * y;
    P = (Eigen::MatrixXd::Identity(N, N) - K * H) * P;
  }
};

/// A careful hand-written fixed-size 13-state EKF: Eigen fixed-size matrices, the Joseph update
/// with a Cholesky solve and symmetrisation (the same arithmetic kf::ekf does), no checks.
struct handwritten_ekf {
  ins_model_analytic model;
  state x;
  covariance P;

  void predict(const imu_block& u, double dt) {
    const covariance F = model.F(x, u, dt);
    const covariance Q = model.Q(x, u, dt);
    x = model.f(x, u, dt);
    P = F * P * F.transpose() + Q;
    P = 0.5 * (P + P.transpose()).eval();
  }

  void update(const gnss_fix_analytic& m, const kf::vector<5>& z) {
    const kf::matrix<5, N> H = m.H(x);
    const kf::matrix<5, 5> R = m.R(x);
    const kf::vector<5> y = z - m.h(x);
    const kf::matrix<N, 5> PHt = P * H.transpose();
    const kf::matrix<5, 5> S = H * PHt + R;
    const kf::matrix<N, 5> K = S.llt().solve(PHt.transpose()).transpose();
    x += K * y;
    const covariance IKH = covariance::Identity() - K * H;
    P = IKH * P * IKH.transpose() + K * R * K.transpose();
    P = 0.5 * (P + P.transpose()).eval();
  }
};

// ---------------------------------------------------------------------------------------------
// The filters under test, made and driven alike.

template <class Filter>
Filter make_kf() {
  const recorded_second& d = data();
  using process = typename Filter::process_type;
  if constexpr (std::is_same_v<process, ins_model> || std::is_same_v<process, ins_model_separate>)
    return Filter(process{static_cast<const ins_model&>(d.model)}, d.x0, d.P0);
  else
    return Filter(d.model, d.x0, d.P0);
}

template <class Filter>
void predict_once(Filter& f, const imu_block& b) {
  if constexpr (requires { f.predict(b, 0.0).status; }) {
    if (f.predict(b, hydrofoil::dt_imu).status != kf::status::accepted) fail("predict");
  } else {
    f.predict(b, hydrofoil::dt_imu);
  }
}

template <class Filter>
void update_once(Filter& f) {
  const recorded_second& d = data();
  if constexpr (std::is_same_v<Filter, textbook_ekf>) {
    f.update(d.fix, Eigen::VectorXd(d.z));
  } else if constexpr (std::is_same_v<Filter, handwritten_ekf>) {
    f.update(d.fix, d.z);
  } else if constexpr (!std::is_same_v<typename Filter::process_type, ins_model_analytic>) {
    if (!f.update(static_cast<const gnss_fix_measurement&>(d.fix), d.z)) fail("update");
  } else {
    if (!f.update(d.fix, d.z)) fail("update");
  }
}

template <class Filter>
Filter make() {
  const recorded_second& d = data();
  if constexpr (std::is_same_v<Filter, textbook_ekf>)
    return textbook_ekf(d.model, d.x0, d.P0);
  else if constexpr (std::is_same_v<Filter, handwritten_ekf>)
    return handwritten_ekf{d.model, d.x0, d.P0};
  else
    return make_kf<Filter>();
}

/// 100 predicts and the GNSS update, from the same start every iteration (the copy of the
/// starting filter is inside the timing: ~1.5 kB, under 1% of the cycle).
template <class Filter>
void duty_cycle(benchmark::State& st) {
  const recorded_second& d = data();
  const Filter start = make<Filter>();
  const std::size_t allocations_before = heap_allocations.load();
  for (auto _ : st) {
    Filter f = start;
    for (const imu_block& b : d.blocks) predict_once(f, b);
    update_once(f);
    benchmark::DoNotOptimize(f);
  }
  if (KF_BENCH_COUNTS_HEAP)
    st.counters["heap_allocations"] =
        static_cast<double>(heap_allocations.load() - allocations_before) /
        static_cast<double>(st.iterations());
}

/// One predict; the filter restarts every 100 calls (the restart's copy is 1% of the calls).
template <class Filter>
void predict(benchmark::State& st) {
  const recorded_second& d = data();
  const Filter start = make<Filter>();
  Filter f = start;
  std::size_t i = 0;
  for (auto _ : st) {
    predict_once(f, d.blocks[i]);
    benchmark::DoNotOptimize(f);
    if (++i == d.blocks.size()) {
      i = 0;
      f = start;
    }
  }
}

/// One GNSS update of the filter after the 100 predicts (a copy of that filter per call, inside
/// the timing).
template <class Filter>
void update(benchmark::State& st) {
  const recorded_second& d = data();
  Filter prior = make<Filter>();
  for (const imu_block& b : d.blocks) predict_once(prior, b);
  for (auto _ : st) {
    Filter f = prior;
    update_once(f);
    benchmark::DoNotOptimize(f);
  }
}

using kf_ekf = kf::ekf<ins_model_analytic>;
using kf_ekf_ad = kf::ekf<ins_model>;
using kf_ukf = kf::ukf<ins_model>;
using kf_sr_ekf = kf::sr_ekf<ins_model_analytic>;
using kf_sr_ukf = kf::sr_ukf<ins_model>;
using kf_ekf_separate = kf::ekf<ins_model_separate>;

#define KF_HYDROFOIL_BENCH(name)                                   \
  BENCHMARK_TEMPLATE(duty_cycle, name)->Name("duty_cycle/" #name); \
  BENCHMARK_TEMPLATE(predict, name)->Name("predict/" #name);       \
  BENCHMARK_TEMPLATE(update, name)->Name("update/" #name)

KF_HYDROFOIL_BENCH(kf_ekf);
KF_HYDROFOIL_BENCH(kf_ekf_ad);
KF_HYDROFOIL_BENCH(kf_ukf);
KF_HYDROFOIL_BENCH(kf_sr_ekf);
KF_HYDROFOIL_BENCH(kf_sr_ukf);
KF_HYDROFOIL_BENCH(textbook_ekf);
KF_HYDROFOIL_BENCH(handwritten_ekf);
BENCHMARK_TEMPLATE(predict, kf_ekf_separate)->Name("predict/kf_ekf_separate");

// ---------------------------------------------------------------------------------------------
// The model functions alone, at the recorded start: what every predict pays before any filter
// arithmetic.

void model_f(benchmark::State& st) {
  const recorded_second& d = data();
  for (auto _ : st) benchmark::DoNotOptimize(d.model.f(d.x0, d.blocks[0], hydrofoil::dt_imu));
}
void model_F_analytic(benchmark::State& st) {
  const recorded_second& d = data();
  for (auto _ : st) benchmark::DoNotOptimize(d.model.F(d.x0, d.blocks[0], hydrofoil::dt_imu));
}
void model_f_and_F_by_ad(benchmark::State& st) {
  const recorded_second& d = data();
  const ins_model& m = d.model;
  for (auto _ : st)
    benchmark::DoNotOptimize(
        kf::jacobian([&](const auto& x) { return m.f(x, d.blocks[0], hydrofoil::dt_imu); }, d.x0));
}
void model_linearize(benchmark::State& st) {
  const recorded_second& d = data();
  for (auto _ : st)
    benchmark::DoNotOptimize(d.model.linearize(d.x0, d.blocks[0], hydrofoil::dt_imu));
}
void model_Q(benchmark::State& st) {
  const recorded_second& d = data();
  for (auto _ : st) benchmark::DoNotOptimize(d.model.Q(d.x0, d.blocks[0], hydrofoil::dt_imu));
}
BENCHMARK(model_f)->Name("model/f");
BENCHMARK(model_F_analytic)->Name("model/F_analytic");
BENCHMARK(model_f_and_F_by_ad)->Name("model/f_and_F_by_ad");
BENCHMARK(model_Q)->Name("model/Q");
BENCHMARK(model_linearize)->Name("model/linearize");

}  // namespace
