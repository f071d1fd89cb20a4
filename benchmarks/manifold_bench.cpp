// SPDX-License-Identifier: MIT
// The quaternion AHRS on a manifold (tests/support/quaternion_ahrs.hpp: attitude and gyro bias,
// 7 numbers stored, 6 in the tangent) per call, for kf's four filters: predict with one gyro
// sample at 100 Hz, the accelerometer's update, and the duty cycle of one 10 Hz fix (10 predicts,
// accelerometer and magnetometer updates). The EKFs differentiate f(x ⊞ δ) ⊟ f(x) with 6-derivative
// duals; the UKFs draw 13 sigma points in the tangent and iterate their mean on the manifold.
// Names: ahrs_predict/<filter>, ahrs_update/<filter>, ahrs_duty_cycle/<filter>, filter one of
// kf_ekf, kf_ukf, kf_sr_ekf, kf_sr_ukf.
#include <benchmark/benchmark.h>

#include <array>
#include <cstdio>
#include <cstdlib>

#include "kf/ekf.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/ukf.hpp"
#include "support/quaternion_ahrs.hpp"

namespace {

using kf::testing::accelerometer;
using kf::testing::magnetometer;
using kf::testing::quaternion_ahrs;

// One recorded second of a rotating body (100 gyro samples, 10 pairs of fixes), so that every
// filter runs on the same data and the loops do not pay for the simulation.
struct recording {
  std::array<kf::vector<3>, 100> gyro;
  std::array<kf::vector<3>, 10> down, field;
  kf::vector<7> x0;
  recording() {
    kf::testing::rotating_body body;
    kf::random_generator rng(1);
    const quaternion_ahrs model;
    for (int k = 0; k < 100; ++k) {
      gyro[k] = body.step(model, rng);
      if (k % 10 == 9) {
        down[k / 10] = body.sense(accelerometer, rng);
        field[k / 10] = body.sense(magnetometer, rng);
      }
    }
    x0 << 1, 0, 0, 0, 0, 0, 0;
  }
};
const recording data;

template <class Filter>
Filter make_filter() {
  kf::matrix<6, 6> P0 = kf::matrix<6, 6>::Zero();
  P0.diagonal() << kf::vector<3>::Constant(0.01), kf::vector<3>::Constant(1e-4);
  return Filter{quaternion_ahrs{}, data.x0, P0};
}

// A refused step would make the timing meaningless: stop the benchmark loudly.
void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "manifold_bench: %s was refused\n", what);
    std::abort();
  }
}

template <class Filter>
void predict(benchmark::State& st) {
  Filter f = make_filter<Filter>();
  int k = 0;
  for (auto _ : st) {
    require(static_cast<bool>(f.predict(data.gyro[k], 0.01)), "predict");
    k = (k + 1) % 100;
    benchmark::DoNotOptimize(f.x().data());
  }
}

template <class Filter>
void update(benchmark::State& st) {
  const Filter start = make_filter<Filter>();
  Filter f = start;
  int k = 0;
  for (auto _ : st) {
    st.PauseTiming();
    f = start;  // every update starts from the same prior
    st.ResumeTiming();
    require(static_cast<bool>(f.update(accelerometer, data.down[k])), "update");
    k = (k + 1) % 10;
    benchmark::DoNotOptimize(f.x().data());
  }
}

template <class Filter>
void duty_cycle(benchmark::State& st) {
  Filter f = make_filter<Filter>();
  int fix = 0;
  for (auto _ : st) {
    for (int k = 0; k < 10; ++k)
      require(static_cast<bool>(f.predict(data.gyro[10 * fix + k], 0.01)), "predict");
    require(static_cast<bool>(f.update(accelerometer, data.down[fix])), "update");
    require(static_cast<bool>(f.update(magnetometer, data.field[fix])), "update");
    fix = (fix + 1) % 10;
    benchmark::DoNotOptimize(f.x().data());
  }
}

using kf_ekf = kf::ekf<quaternion_ahrs>;
using kf_ukf = kf::ukf<quaternion_ahrs>;
using kf_sr_ekf = kf::sr_ekf<quaternion_ahrs>;
using kf_sr_ukf = kf::sr_ukf<quaternion_ahrs>;

#define KF_MANIFOLD_BENCH(name)                                   \
  BENCHMARK_TEMPLATE(predict, name)->Name("ahrs_predict/" #name); \
  BENCHMARK_TEMPLATE(update, name)->Name("ahrs_update/" #name);   \
  BENCHMARK_TEMPLATE(duty_cycle, name)->Name("ahrs_duty_cycle/" #name)

KF_MANIFOLD_BENCH(kf_ekf);
KF_MANIFOLD_BENCH(kf_ukf);
KF_MANIFOLD_BENCH(kf_sr_ekf);
KF_MANIFOLD_BENCH(kf_sr_ukf);

}  // namespace
