// SPDX-License-Identifier: MIT
// The GNSS/INS of kf-gnss-ins (examples/gnss_ins, docs/gnss-ins.md): its mechanisation at rest and
// on a closed-form circle, its Earth, the antenna's lever arm, the IMU read between its samples
// for a fix's time stamp, and the automatic Jacobian of the strapdown model on its manifold.
#include <doctest/doctest.h>

#include <cmath>
#include <kf/detail/model_access.hpp>
#include <kf/so3.hpp>
#include <numbers>
#include <vector>

#include "gnss_ins/data/recording.hpp"
#include "gnss_ins/earth/wgs84.hpp"
#include "gnss_ins/model/aiding.hpp"
#include "gnss_ins/model/strapdown.hpp"
#include "gnss_ins/runs/pass.hpp"

namespace {

using namespace gnss_ins;
constexpr double deg = std::numbers::pi / 180;

// A site like the drive's: 40° N, 1600 m.
earth::chart site() { return earth::chart::at(40 * deg, -105 * deg, 1600); }

model::strapdown strapdown_at(const earth::chart& chart) {
  model::strapdown m;
  m.chart = chart;
  m.noise = data::card_noise();
  return m;
}

kf::vector<16> state(const kf::vector<4>& q, const kf::vector<3>& v, const kf::vector<3>& p) {
  kf::vector<16> x = kf::vector<16>::Zero();
  x << q, v, p, kf::vector<3>::Zero(), kf::vector<3>::Zero();
  return x;
}

// What a perfect IMU reads on a trajectory with attitude q, NED velocity v, acceleration a (NED,
// over the Earth) and NED-relative body rate w_nb (body frame), at latitude L and height h:
// f = C(q)ᵀ (a − g + (2 ω_ie + ω_en) × v), ω = w_nb + C(q)ᵀ (ω_ie + ω_en) (Groves 5.54 turned
// around).
kf::vector<6> perfect_imu(const earth::chart& chart, const kf::vector<4>& q, const kf::vector<3>& v,
                          const kf::vector<3>& a, const kf::vector<3>& w_nb,
                          const kf::vector<3>& p) {
  const double L = chart.latitude(p[0]);
  const double h = chart.height0 + p[2];
  const earth::radii<double> r = earth::radii_at(L);
  const kf::vector<3> w_ie = earth::earth_rate(L);
  const kf::vector<3> w_en = earth::transport_rate(v, L, h, r);
  const kf::vector<3> g{0, 0, earth::gravity(L, h)};
  const kf::vector<4> qc = kf::so3::conjugate(q);
  kf::vector<6> u;
  u << kf::so3::rotate(qc, kf::vector<3>(a - g + model::cross(kf::vector<3>(2 * w_ie + w_en), v))),
      w_nb + kf::so3::rotate(qc, kf::vector<3>(w_ie + w_en));
  return u;
}

}  // namespace

TEST_CASE(
    "WGS-84 normal gravity is 9.780 m/s² at the equator and 9.832 m/s² at the pole, and falls "
    "3.086e-6 m/s² per metre of height") {
  // Groves table 2.1 / the WGS-84 standard: γ_e = 9.7803253359, γ_p = 9.8321849378 m/s².
  CHECK(earth::gravity(0.0, 0.0) == doctest::Approx(9.7803253359).epsilon(1e-10));
  CHECK(earth::gravity(std::numbers::pi / 2, 0.0) == doctest::Approx(9.8321849378).epsilon(1e-9));
  const double per_metre = (earth::gravity(0.7, 0.0) - earth::gravity(0.7, 1000.0)) / 1000;
  CHECK(per_metre == doctest::Approx(3.086e-6).epsilon(2e-3));  // the free-air gradient
}

TEST_CASE(
    "the local chart maps a point to metres and back exactly, and its metres are metres near the "
    "origin") {
  const earth::chart chart = site();
  const kf::vector<3> p = chart.to_local(40.001, -104.999, 1650);
  const kf::vector<3> back = chart.to_geodetic_deg(p);
  CHECK(back[0] == doctest::Approx(40.001).epsilon(1e-14));
  CHECK(back[1] == doctest::Approx(-104.999).epsilon(1e-14));
  CHECK(back[2] == doctest::Approx(1650).epsilon(1e-14));
  // 0.001° of latitude at 40° is 111.06 m: the meridian radius there, a (1 − e²) / (1 − e²
  // sin² L)^{3/2} = 6 361.81 km, plus the 1.6 km of height.
  CHECK(p[0] == doctest::Approx((6361.81e3 + 1600) * 0.001 * deg).epsilon(1e-5));
}

TEST_CASE(
    "an IMU at rest reading exactly gravity and the Earth's rate keeps position and velocity "
    "within 1 mm and 1 mm/s over 60 s") {
  const earth::chart chart = site();
  const model::strapdown m = strapdown_at(chart);
  const kf::vector<4> q = model::from_euler(2 * deg, -3 * deg, 130 * deg);
  const kf::vector<3> zero = kf::vector<3>::Zero();
  const kf::vector<6> u = perfect_imu(chart, q, zero, zero, zero, zero);
  kf::vector<16> x = state(q, zero, zero);
  for (int k = 0; k < 6000; ++k) x = m.f(x, u, 0.01);
  CHECK(model::velocity(x).norm() < 1e-3);
  CHECK(model::position(x).norm() < 1e-3);
  // The attitude stays put too (to rounding, 6000 normalisations).
  CHECK(kf::so3::log(kf::so3::multiply(kf::so3::conjugate(q), model::attitude(x))).norm() < 1e-9);
}

TEST_CASE("a closed-form circle at constant speed and turn rate integrates to its closed form") {
  // V = 10 m/s, turn rate Ω = 0.2 rad/s (radius 50 m), level, over 60 s (almost two turns) at
  // 100 Hz, the IMU read at each step's ends and averaged as the run does. The first-order
  // scheme's error per step is O((Ω dt)² V dt): bounds of 2 cm and 1 mm/s (measured 2.2 mm and
  // 9.4e-6 m/s) leave room for rounding; a wrong sign or a missing term of the mechanisation (the
  // Coriolis acceleration 2 Ω_ie sin L V is 9.4e-4 m/s² here) moves the end by metres.
  const earth::chart chart = site();
  const model::strapdown m = strapdown_at(chart);
  const double V = 10, W = 0.2, dt = 0.01, psi0 = 30 * deg;
  auto truth = [&](double t, kf::vector<4>& q, kf::vector<3>& v, kf::vector<3>& a,
                   kf::vector<3>& p) {
    const double psi = psi0 + W * t;
    q = model::from_euler(0, 0, psi);
    v = {V * std::cos(psi), V * std::sin(psi), 0};
    a = {-V * W * std::sin(psi), V * W * std::cos(psi), 0};
    // Chart metres are true metres to 1e-4 over 100 m: the circle in metres north and east.
    p = {V / W * (std::sin(psi) - std::sin(psi0)), -V / W * (std::cos(psi) - std::cos(psi0)), 0};
  };
  kf::vector<4> q;
  kf::vector<3> v, a, p;
  truth(0, q, v, a, p);
  kf::vector<16> x = state(q, v, p);
  const kf::vector<3> w_nb{0, 0, W};
  kf::vector<6> u_prev = perfect_imu(chart, q, v, a, w_nb, p);
  for (int k = 1; k <= 6000; ++k) {
    truth(k * dt, q, v, a, p);
    const kf::vector<6> u_next = perfect_imu(chart, q, v, a, w_nb, p);
    x = m.f(x, kf::vector<6>(0.5 * (u_prev + u_next)), dt);
    u_prev = u_next;
  }
  truth(60, q, v, a, p);
  MESSAGE("circle after 60 s: position error " << (model::position(x) - p).norm()
                                               << " m, velocity error "
                                               << (model::velocity(x) - v).norm() << " m/s");
  CHECK((model::position(x) - p).norm() < 0.02);
  CHECK((model::velocity(x) - v).norm() < 1e-3);
}

TEST_CASE("the antenna's lever arm: position and velocity by hand") {
  const earth::chart chart = site();
  // Heading east (yaw 90°): body right points south, so an antenna 0.5 m to the right sits
  // 0.5 m south of the IMU; turning at 1 rad/s (yaw rate), an antenna 1 m ahead moves 1 m/s to
  // the body's right, that is south.
  const kf::vector<4> q = model::from_euler(0, 0, 90 * deg);
  const kf::vector<3> p0{10, 20, 5};
  const kf::vector<16> x = state(q, kf::vector<3>(0, 3, 0), p0);

  const model::gnss_position<> right{chart, kf::vector<3>(0, 0.5, 0), kf::vector<3>::Ones()};
  const kf::vector<3> z = right.h(x);
  const double scale = chart.north_scale / (earth::radii_at(chart.latitude(10.0)).meridian +
                                            chart.height0 + 5);  // chart metres per metre north
  CHECK(z[0] == doctest::Approx(10 - 0.5 * scale).epsilon(1e-12));
  CHECK(z[1] == doctest::Approx(20).epsilon(1e-12));
  CHECK(z[2] == doctest::Approx(5).epsilon(1e-12));

  const model::gnss_velocity<> ahead{kf::vector<3>(1, 0, 0), kf::vector<3>(0, 0, 1),
                                     kf::vector<3>::Ones()};
  const kf::vector<3> vz = ahead.h(x);
  CHECK(vz[0] == doctest::Approx(-1).epsilon(1e-12));  // south
  CHECK(vz[1] == doctest::Approx(3).epsilon(1e-12));   // the vehicle's own 3 m/s east
  CHECK(std::abs(vz[2]) < 1e-12);
}

TEST_CASE(
    "a fix between two IMU samples is reached by splitting the interval at its time stamp, the "
    "reading interpolated") {
  // Samples at 0, 0.01 and 0.02 s; a fix at 0.004 s.
  std::vector<data::imu_reading> imu(3);
  for (int i = 0; i < 3; ++i) {
    imu[i].t = 0.01 * i;
    imu[i].force = kf::vector<3>(1.0 + i, 0, -9.8);
    imu[i].rate = kf::vector<3>(0, 0, 0.1 * i);
  }
  runs::detail::imu_track track(imu);
  const kf::vector<6> at_fix = track.at(0.004);
  CHECK(at_fix[0] == doctest::Approx(1.4).epsilon(1e-14));   // 1 + 0.4 × (2 − 1)
  CHECK(at_fix[5] == doctest::Approx(0.04).epsilon(1e-14));  // 0.4 × 0.1
  std::vector<double> between;
  track.each_sample_between(0.0, 0.004, [&](double t) { between.push_back(t); });
  CHECK(between.empty());  // the first piece is 0 → 0.004 s, with no sample inside
  track.each_sample_between(0.004, 0.02, [&](double t) { between.push_back(t); });
  REQUIRE(between.size() == 1);  // then 0.004 → 0.01 → 0.02
  CHECK(between[0] == 0.01);

  // The model's process noise grows linearly with the step (bar the position's dt³ term): the
  // split step 0.004 + 0.006 adds up to the whole step's Q in attitude, velocity and biases.
  const model::strapdown m = strapdown_at(site());
  const kf::vector<16> x = state(kf::so3::identity(), kf::vector<3>::Zero(), kf::vector<3>::Zero());
  const kf::matrix<15, 15> whole = m.Q(x, at_fix, 0.01);
  const kf::matrix<15, 15> split = m.Q(x, at_fix, 0.004) + m.Q(x, at_fix, 0.006);
  CHECK((whole.diagonal().head<6>() - split.diagonal().head<6>()).norm() <
        1e-15 * whole.diagonal().head<6>().norm());
  CHECK((whole.diagonal().tail<6>() - split.diagonal().tail<6>()).norm() <
        1e-15 * whole.diagonal().tail<6>().norm());
}

TEST_CASE_TEMPLATE(
    "the EKF's automatic F on the strapdown manifold equals central differences of f(x ⊞ δ) ⊟ "
    "f(x), with and without scale factors",
    Model, model::strapdown, model::strapdown_with_scale_factors) {
  constexpr int N = Model::N, K = Model::K;
  Model m;
  m.chart = site();
  m.noise = data::card_noise();
  kf::vector<N> x = kf::vector<N>::Zero();
  x.template head<16>() = state(model::from_euler(5 * deg, -8 * deg, 200 * deg),
                                kf::vector<3>(8, -3, 0.5), kf::vector<3>(120, -40, 7));
  x.template segment<3>(model::layout::accel_bias) = kf::vector<3>(0.05, -0.02, 0.1);
  x.template segment<3>(model::layout::gyro_bias) = kf::vector<3>(1e-3, -2e-3, 3e-3);
  if constexpr (Model::scale_factors) {
    x.template segment<3>(model::layout::accel_scale) = kf::vector<3>(0.01, -0.005, 0.002);
    x.template segment<3>(model::layout::gyro_scale) = kf::vector<3>(-0.01, 0.003, 0.008);
  }
  kf::vector<6> u;
  u << 0.5, 1.5, -9.7, 0.05, -0.1, 0.4;
  const double dt = 0.01;
  const auto lin = kf::detail::linearize_f(m, x, u, dt);
  const kf::vector<N> fx = m.f(x, u, dt);
  CHECK((lin.fx - fx).norm() < 1e-15 * fx.norm());
  // Central differences with steps of 1e-6 in each error direction: truncation O(h²) and
  // rounding O(ε |f| / h) bound their error near 1e-7 for entries of order 1.
  kf::matrix<K, K> numeric;
  for (int j = 0; j < K; ++j) {
    kf::vector<K> d = kf::vector<K>::Zero();
    d[j] = 1e-6;
    const kf::vector<N> plus = m.f(Model::template boxplus<double>(x, d), u, dt);
    const kf::vector<N> minus = m.f(Model::template boxplus<double>(x, kf::vector<K>(-d)), u, dt);
    numeric.col(j) =
        (Model::template boxminus<double>(plus, fx) - Model::template boxminus<double>(minus, fx)) /
        2e-6;
  }
  CHECK((lin.F - numeric).cwiseAbs().maxCoeff() < 1e-6);
  // And it is the identity plus terms of order dt: one step is a small perturbation.
  CHECK((lin.F - kf::matrix<K, K>::Identity()).cwiseAbs().maxCoeff() < 0.2);
}

TEST_CASE("the data card's standard test has 11 outages on the drive and 2 on the walk") {
  data::recording r;
  r.config = data::drive_setup();
  r.gnss.resize(2);
  r.gnss[0].t = 0;
  r.gnss[1].t = 549.0;
  const std::vector<runs::outage> drive = runs::standard_outages(r);
  REQUIRE(drive.size() == 11);
  CHECK(drive.front().start_s == 40);
  CHECK(drive.back().end_s == 40 + 10 * 45 + 15);  // 505 s, ≥ 30 s before the end
  r.config = data::walk_setup();
  r.gnss[1].t = 133.75;
  const std::vector<runs::outage> walk = runs::standard_outages(r);
  REQUIRE(walk.size() == 2);
  CHECK(walk[1].start_s == 70);
}
