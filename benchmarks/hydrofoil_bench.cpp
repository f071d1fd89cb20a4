// SPDX-License-Identifier: MIT
// The 13-state hydrofoil AHRS/INS (examples/hydrofoil) per call: predict at 100 Hz (one IMU
// sample per block), the article's 5-component GNSS + height update, and the duty cycle of one
// GNSS second (100 predicts + 1 update), for kf's four filters and baselines written the way
// users write them today. The benchmark names are stable so that runs compare by machine:
//   duty_cycle/<name>, predict/<name>, update/<name> with <name> one of
//   kf_ekf (analytic F), kf_ekf_ad (F by AD), kf_ukf, kf_sr_ekf (analytic F), kf_sr_ukf,
//   textbook_ekf (Eigen::MatrixXd, the plain formulas), handwritten_ekf (fixed-size Eigen, by
//   hand, the Joseph form), minimal_ekf and minimal_ukf (the fastest plain fixed-size filters,
//   support/minimal_ekf.hpp and support/minimal_ukf.hpp).
// Every filter runs the same model functions (f, F, Q, h, R) on the same recorded FAST data, so
// the differences are the filters' own. model/* times the model functions alone: the part of each
// predict that no filter can save.
#include <Eigen/Cholesky>
#include <Eigen/Core>
#include <Eigen/LU>
#include <array>
#include <cmath>
#include <type_traits>

#include "hydrofoil/kf_model/ins_model.hpp"
#include "hydrofoil/kf_model/measurements.hpp"
#include "hydrofoil/runs/run.hpp"
#include "kf/ekf.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/ukf.hpp"
#include "support/count_heap.hpp"
#include "support/duty_cycle.hpp"
#include "support/minimal_ekf.hpp"
#include "support/minimal_ukf.hpp"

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

/// The GNSS fix with its analytic H: it selects v_N, v_E, phi, h, lambda (all of sign +1). The
/// baselines take it as the matrix; kf's filters over the analytic model as the kf::selection it
/// is (gnss_fix_selected), so that kf::ekf gathers H P Hᵀ and P Hᵀ instead of multiplying.
struct gnss_fix_analytic : gnss_fix_measurement {
  kf::matrix<5, N> H(const state&) const { return hydrofoil::error_model::H_gnss(); }
};
struct gnss_fix_selected : gnss_fix_measurement {
  using ix = hydrofoil::error_model::index;
  kf::selection<ix::dvN, ix::dvE, ix::dphi, ix::dh, ix::dlambda> H(const state&) const {
    return {};
  }
};

/// The analytic model without its joint `linearize`: kf calls f, F and Q one by one, as the
/// baselines do (predict/kf_ekf_separate shows what the joint linearization saves).
struct ins_model_separate : ins_model {
  kf::matrix<N, N> F(const state& x, const imu_block& u, double dt) const {
    return ins_model_analytic::F_from(x, u.previous, start_of(x, u.previous), dt);
  }
};

/// ins_model without its f_batch: kf::ukf then evaluates f at one sigma point after another
/// (duty_cycle/kf_ukf_pointwise shows what evaluating them together saves).
struct ins_model_pointwise {
  using state = ins_model::state;
  using covariance = ins_model::covariance;
  using input = imu_block;
  static constexpr auto Q_sparsity = ins_model::Q_sparsity;
  ins_model model;
  state f(const state& x, const imu_block& u, double dt) const { return model.f(x, u, dt); }
  covariance Q(const state& x, const imu_block& u, double dt) const { return model.Q(x, u, dt); }
};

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
// The recording every filter replays.

/// One GNSS second of FAST (seed 1, starting at t = 0): the initial state and covariance, the
/// 100 one-sample IMU blocks and the fix at its end. Recorded once; every benchmark replays it
/// (the recording of support/duty_cycle.hpp).
struct recorded_second {
  static constexpr double dt = hydrofoil::dt_imu;
  ins_model_analytic model;
  state x0;
  covariance P0;
  std::array<imu_block, cycle> inputs;
  gnss_fix_measurement::measurement z;
  gnss_fix_analytic fix;
  gnss_fix_selected fix_selected;

  recorded_second() {
    hydrofoil::run_options o;
    o.seed = 1;
    hydrofoil::run_world world(o);
    model.table = world.instruments.table();
    x0 = ins_model::initial_state(world.ic);
    P0 = model.P0(x0, world.m0);
    imu_sample previous = world.m0;
    for (imu_block& b : inputs) {
      world.truth.advance();
      b.previous = previous;
      b.push(world.instruments.measure(world.truth.sample()));
      previous = b.last();
    }
    z = gnss_fix_measurement::from(world.instruments.gnss(world.truth.sample()));
    fix.table = model.table;
    fix_selected.table = model.table;
  }

  static const recorded_second& get() {
    static const recorded_second d;
    return d;
  }

  /// The filter at the start of the second, over the model it needs: the analytic one (F and
  /// H written out) or the plain one (F by automatic differentiation, or none).
  template <class Filter>
  Filter make() const {
    const ins_model& plain = model;
    if constexpr (std::is_same_v<Filter, textbook_ekf>)
      return textbook_ekf(model, x0, P0);
    else if constexpr (std::is_same_v<Filter, handwritten_ekf> ||
                       std::is_same_v<Filter, kf_bench::minimal_ekf<ins_model_analytic>>)
      return Filter{model, x0, P0};
    else if constexpr (std::is_same_v<Filter, kf_bench::minimal_ukf<ins_model>>)
      return Filter{plain, x0, P0};
    else if constexpr (std::is_same_v<typename Filter::process_type, ins_model_analytic>)
      return Filter(model, x0, P0);
    else
      return Filter(typename Filter::process_type{plain}, x0, P0);
  }

  /// The fix, with its H as a selection for kf's filters over the analytic model, as a matrix for
  /// the baselines (the other kf filters differentiate h, or need no H).
  template <class Filter>
  void update(Filter& f) const {
    if constexpr (std::is_same_v<Filter, textbook_ekf>) {
      f.update(fix, Eigen::VectorXd(z));
    } else if constexpr (!requires { typename Filter::process_type; }) {
      f.update(fix, z);
    } else if constexpr (std::is_same_v<typename Filter::process_type, ins_model_analytic>) {
      if (!f.update(fix_selected, z)) kf_bench::rejected("update");
    } else {
      if (!f.update(static_cast<const gnss_fix_measurement&>(fix), z)) kf_bench::rejected("update");
    }
  }
};

using kf_ekf = kf::ekf<ins_model_analytic>;
using kf_ekf_ad = kf::ekf<ins_model>;
using kf_ukf = kf::ukf<ins_model>;
using kf_sr_ekf = kf::sr_ekf<ins_model_analytic>;
using kf_sr_ukf = kf::sr_ukf<ins_model>;
using kf_ekf_separate = kf::ekf<ins_model_separate>;
using kf_ukf_pointwise = kf::ukf<ins_model_pointwise>;

using minimal_ekf = kf_bench::minimal_ekf<ins_model_analytic>;
using minimal_ukf = kf_bench::minimal_ukf<ins_model>;

#define KF_HYDROFOIL_BENCH(name) KF_DUTY_CYCLE_BENCH(recorded_second, "", name)

KF_HYDROFOIL_BENCH(kf_ekf);
KF_HYDROFOIL_BENCH(kf_ekf_ad);
KF_HYDROFOIL_BENCH(kf_ukf);
KF_HYDROFOIL_BENCH(kf_sr_ekf);
KF_HYDROFOIL_BENCH(kf_sr_ukf);
KF_HYDROFOIL_BENCH(kf_ukf_pointwise);
KF_HYDROFOIL_BENCH(textbook_ekf);
KF_HYDROFOIL_BENCH(handwritten_ekf);
KF_HYDROFOIL_BENCH(minimal_ekf);
KF_HYDROFOIL_BENCH(minimal_ukf);
[[maybe_unused]] const auto* const predict_separate = benchmark::RegisterBenchmark(
    "predict/kf_ekf_separate", &kf_bench::predict<recorded_second, kf_ekf_separate>);

// ---------------------------------------------------------------------------------------------
// The model functions alone, at the recorded start: what every predict pays before any filter
// arithmetic.

void model_f(benchmark::State& st) {
  const recorded_second& d = recorded_second::get();
  for (auto _ : st) benchmark::DoNotOptimize(d.model.f(d.x0, d.inputs[0], hydrofoil::dt_imu));
}
void model_F_analytic(benchmark::State& st) {
  const recorded_second& d = recorded_second::get();
  for (auto _ : st) benchmark::DoNotOptimize(d.model.F(d.x0, d.inputs[0], hydrofoil::dt_imu));
}
void model_f_and_F_by_ad(benchmark::State& st) {
  const recorded_second& d = recorded_second::get();
  const ins_model& m = d.model;
  for (auto _ : st)
    benchmark::DoNotOptimize(
        kf::jacobian([&](const auto& x) { return m.f(x, d.inputs[0], hydrofoil::dt_imu); }, d.x0));
}
void model_f_batch(benchmark::State& st) {  // f at the 27 sigma points of P0, together
  const recorded_second& d = recorded_second::get();
  const covariance L = d.P0.llt().matrixL();
  kf::matrix<N, 2 * N + 1> chi;
  chi.col(0) = d.x0;
  for (int i = 0; i < N; ++i) {
    chi.col(1 + i) = d.x0 + std::sqrt(double(N)) * L.col(i);
    chi.col(1 + N + i) = d.x0 - std::sqrt(double(N)) * L.col(i);
  }
  for (auto _ : st) benchmark::DoNotOptimize(d.model.f_batch(chi, d.inputs[0], hydrofoil::dt_imu));
}
void model_linearize(benchmark::State& st) {
  const recorded_second& d = recorded_second::get();
  for (auto _ : st)
    benchmark::DoNotOptimize(d.model.linearize(d.x0, d.inputs[0], hydrofoil::dt_imu));
}
void model_Q(benchmark::State& st) {
  const recorded_second& d = recorded_second::get();
  for (auto _ : st) benchmark::DoNotOptimize(d.model.Q(d.x0, d.inputs[0], hydrofoil::dt_imu));
}
BENCHMARK(model_f)->Name("model/f");
BENCHMARK(model_f_batch)->Name("model/f_batch");
BENCHMARK(model_F_analytic)->Name("model/F_analytic");
BENCHMARK(model_f_and_F_by_ad)->Name("model/f_and_F_by_ad");
BENCHMARK(model_Q)->Name("model/Q");
BENCHMARK(model_linearize)->Name("model/linearize");

}  // namespace
