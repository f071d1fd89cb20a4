// SPDX-License-Identifier: MIT
// The light 13-state INS (light/light_ins.hpp) per call and per duty cycle, for kf's four filters
// and the hand-written baselines minimal_ekf and minimal_ukf: the model costs little (four sin/cos
// per predict, H a selection), so what differs is the filters' own algebra and checks. Names:
//   duty_cycle_light/<name>, predict_light/<name>, update_light/<name> with <name> one of kf_ekf,
//   kf_ukf, kf_sr_ekf, kf_sr_ukf, minimal_ekf, minimal_ukf, and kf_ukf_pointwise (kf::ukf with f
//   point by point: kf_ukf and kf_sr_ukf take the model's f over all sigma points at once).
#include <array>
#include <cmath>

#include "kf/ekf.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/ukf.hpp"
#include "light/light_ins.hpp"
#include "support/count_heap.hpp"
#include "support/duty_cycle.hpp"
#include "support/minimal_ekf.hpp"
#include "support/minimal_ukf.hpp"

namespace {

using kf_bench::light_gnss_fix;
using kf_bench::light_gnss_fix_dense;
using kf_bench::light_ins;
using kf_bench::light_ins_batched;
using state = light_ins::state;
using covariance = light_ins::covariance;
constexpr int cycle = 100;  // predicts per GNSS update: 100 Hz IMU, 1 Hz GNSS

/// One GNSS second of a gentle turn at 10 m/s: the inputs of 100 predicts and the fix at its end,
/// from a noise-free truth and an estimate that starts 1 m, 0.1 m/s and 5 mrad off it.
struct light_second {
  static constexpr double dt = 0.01;
  light_ins model;
  state x0;
  covariance P0;
  std::array<light_ins::input, cycle> inputs;
  light_gnss_fix fix;              // H a kf::selection: kf's filters
  light_gnss_fix_dense fix_dense;  // H a matrix: the baselines
  light_gnss_fix::measurement z;

  light_second() {
    state truth = state::Zero();
    truth[light_ins::vN] = 10.0;
    truth[light_ins::psi] = 0.3;
    x0 = truth;
    x0.head<3>() += kf::vector<3>::Constant(1.0);
    x0.segment<3>(light_ins::vN) += kf::vector<3>::Constant(0.1);
    x0.segment<3>(light_ins::phi) += kf::vector<3>::Constant(5e-3);
    kf::vector<light_ins::size> sigma;
    sigma << kf::vector<3>::Constant(2.0), kf::vector<3>::Constant(0.2),
        kf::vector<3>::Constant(1e-2), kf::vector<3>::Constant(1e-4), 1e-2;
    P0 = sigma.cwiseAbs2().asDiagonal();
    for (int k = 0; k < cycle; ++k) {
      const double t = k * dt;
      inputs[static_cast<std::size_t>(k)] =
          light_ins::input{0.01 * std::sin(t), 0.005 * std::cos(0.7 * t), 0.05, 0.3, -light_ins::g};
      truth = model.f(truth, inputs[static_cast<std::size_t>(k)], dt);
    }
    z = fix.h(truth);
  }

  static const light_second& get() {
    static const light_second d;
    return d;
  }

  template <class Filter>
  Filter make() const {
    if constexpr (requires { typename Filter::process_type; })
      return Filter(typename Filter::process_type{model}, x0, P0);  // a kf filter
    else
      return Filter{model, x0, P0};  // a baseline
  }

  template <class Filter>
  void update(Filter& f) const {
    if constexpr (!requires { typename Filter::process_type; })
      f.update(fix_dense, z);  // a baseline
    else if (!f.update(fix, z))
      kf_bench::rejected("update");
  }
};

using kf_ekf = kf::ekf<light_ins>;
using kf_ukf = kf::ukf<light_ins_batched>;  // f over all sigma points at once (kf/simd.hpp)
using kf_sr_ekf = kf::sr_ekf<light_ins>;
using kf_sr_ukf = kf::sr_ukf<light_ins_batched>;
using kf_ukf_pointwise = kf::ukf<light_ins>;  // f point by point: what batching saves
using minimal_ekf = kf_bench::minimal_ekf<light_ins>;
using minimal_ukf = kf_bench::minimal_ukf<light_ins>;

KF_DUTY_CYCLE_BENCH(light_second, "_light", kf_ekf);
KF_DUTY_CYCLE_BENCH(light_second, "_light", kf_ukf);
KF_DUTY_CYCLE_BENCH(light_second, "_light", kf_sr_ekf);
KF_DUTY_CYCLE_BENCH(light_second, "_light", kf_sr_ukf);
KF_DUTY_CYCLE_BENCH(light_second, "_light", kf_ukf_pointwise);
KF_DUTY_CYCLE_BENCH(light_second, "_light", minimal_ekf);
KF_DUTY_CYCLE_BENCH(light_second, "_light", minimal_ukf);

void model_f(benchmark::State& st) {
  const light_second& d = light_second::get();
  for (auto _ : st) benchmark::DoNotOptimize(d.model.f(d.x0, d.inputs[0], d.dt));
}
void model_F(benchmark::State& st) {
  const light_second& d = light_second::get();
  for (auto _ : st) benchmark::DoNotOptimize(d.model.F(d.x0, d.inputs[0], d.dt));
}
BENCHMARK(model_f)->Name("model_light/f");
BENCHMARK(model_F)->Name("model_light/F");

}  // namespace
