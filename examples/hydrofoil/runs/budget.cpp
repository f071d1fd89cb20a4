// SPDX-License-Identifier: MIT
// The error budget along the truth (budget.hpp), in a translation unit of its own.
#include "hydrofoil/runs/budget.hpp"

#include <Eigen/Eigenvalues>
#include <algorithm>
#include <cmath>
#include <string>
#include <vector>

#include "hydrofoil/article/article_filter.hpp"
#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/runs/run.hpp"
#include "hydrofoil/sim/scenario.hpp"
#include "hydrofoil/spec/sensor_table.hpp"
#include "kf/error_budget.hpp"

namespace hydrofoil {

namespace budget_detail {

/// The columns of G of one noise block (Qc is diagonal, so the blocks' Qd sum to the total Qd).
inline kf::matrix<error_model::size, error_model::noise_size> columns(
    const error_model::noise_matrix& G, int first, int count) {
  error_model::noise_matrix Gj = error_model::noise_matrix::Zero();
  Gj.middleCols(first, count) = G.middleCols(first, count);
  return Gj;
}

inline const char* kind_name(kf::budget_source_kind k) {
  switch (k) {
    case kf::budget_source_kind::initial:
      return "initial";
    case kf::budget_source_kind::process_noise:
      return "process noise";
    case kf::budget_source_kind::measurement_noise:
      return "sensor";
  }
  return "?";
}

}  // namespace budget_detail

budget_result error_budget_along_truth(const run_options& o) {
  using ix = error_model::index;
  constexpr int n = error_model::size;
  using mat = error_model::matrix;

  truth_generator truth(o.trajectory);
  error_model e;
  e.table = sensor_table::article(o.reading);
  e.sigma_hm = o.sigma_hm;
  const linearization_point p0 = truth_point(truth.sample());
  const mat P0 = e.P0(p0.psi, p0.theta, p0.phi, o.p0);

  // P0 in parts that are each PSD: the attitude and accelerometer biases carry the levelling
  // correlations, so they form one part.
  auto part = [&](std::initializer_list<int> states) {
    mat Pj = mat::Zero();
    for (int i : states)
      for (int j : states) Pj(i, j) = P0(i, j);
    return Pj;
  };
  kf::error_budget<n> budget(std::vector<kf::named_covariance<n>>{
      {"initial heading offset", part({ix::dK})},
      {"initial trim, roll and accelerometer biases (levelling)",
       part({ix::dpsi, ix::dtheta, ix::bWx, ix::bWy, ix::bWz})},
      {"initial velocity", part({ix::dvN, ix::dvh, ix::dvE})},
      {"initial position and height", part({ix::dphi, ix::dh, ix::dlambda})},
      {"initial gyro bias", part({ix::bwz})}});

  const double t_out = std::min(cruise_end, o.t_end);
  const int last = static_cast<int>(std::lround(t_out / dt_imu));
  vec3 W_sum = vec3::Zero();
  int W_count = 0;
  for (int k = 1; k <= last; ++k) {
    check_stop(o, k);
    truth.advance();
    const truth_sample& ts = truth.sample();
    W_sum += ts.W;
    ++W_count;
    if (k % steps_per_block == 0) {
      linearization_point p = truth_point(ts);
      p.W = W_sum / static_cast<double>(W_count);
      W_sum.setZero();
      W_count = 0;
      const mat F = e.F(p);
      const error_model::noise_matrix G = e.G(p);
      const auto Qc = e.Qc();
      auto block = [&](const char* name, int first, int count) {
        const auto d =
            discretize_error_model(F, budget_detail::columns(G, first, count), Qc, block_dt);
        // Van Loan's Qd is Phi (Phi⁻¹ Qd): symmetric and semi-definite only to rounding, and
        // a block that drives few states is singular, so its rounding shows as tiny negative
        // eigenvalues. Clipping them to zero (a change at the rounding level) makes each block
        // semi-definite, as the budget requires of a source.
        const Eigen::SelfAdjointEigenSolver<mat> eig(mat(0.5 * (d.Qd + d.Qd.transpose())));
        const mat Qj = eig.eigenvectors() * eig.eigenvalues().cwiseMax(0.0).asDiagonal() *
                       eig.eigenvectors().transpose();
        return kf::named_covariance<n>{name, mat(0.5 * (Qj + Qj.transpose()))};
      };
      const mat Phi = discretize_error_model(F, G, Qc, block_dt).Phi;
      budget.predict(Phi, {block("gyro noise", error_model::n_g, 1),
                           block("accelerometer noise", error_model::n_x, 3),
                           block("gyro bias walk", error_model::xi_g, 1),
                           block("accelerometer bias walk", error_model::xi_x, 3)});
    }
    if (k % steps_per_epoch != 0) continue;
    // The article's 5-component update as three sensors with diagonal R: sequential updates with
    // the optimal gains equal the joint one.
    const kf::matrix<5, n> H = error_model::H_gnss();
    const kf::matrix<5, 5> R = e.R_gnss(ts.phi);
    kf::matrix<2, n> Hv, Hp;
    Hv << H.row(0), H.row(1);
    Hp << H.row(2), H.row(4);
    budget.update("GNSS velocity", Hv,
                  kf::matrix<2, 2>(kf::vector<2>{R(0, 0), R(1, 1)}.asDiagonal()));
    budget.update("GNSS position", Hp,
                  kf::matrix<2, 2>(kf::vector<2>{R(2, 2), R(4, 4)}.asDiagonal()));
    budget.update("height pseudo-measurement", kf::matrix<1, n>(H.row(3)),
                  kf::matrix<1, 1>{{R(3, 3)}});
    if (o.speed_log)
      budget.update("speed log", e.H_log(truth_point(ts)), kf::matrix<1, 1>{{e.R_log()}});
  }

  budget_result out;
  out.t = last * dt_imu;
  const linearization_point p = truth_point(truth.sample());
  kf::matrix<3, n> C = kf::matrix<3, n>::Zero();
  C(0, ix::dpsi) = 1.0;
  C(1, ix::dh) = 1.0;
  C.row(2) = e.a(p).transpose();
  const auto table = budget.table(C);
  const double deg2 = (180.0 / pi) * (180.0 / pi);
  const char* names[3] = {"trim", "height", "angle of attack"};
  const char* units[3] = {"deg", "m", "deg"};
  const double scale[3] = {deg2, 1.0, deg2};
  for (int i = 0; i < 3; ++i) {
    budget_output b;
    b.name = names[i];
    b.unit = units[i];
    b.sigma = std::sqrt(table.total(i, i) * scale[i]);
    for (std::size_t r = 0; r < table.rows.size(); ++r)
      b.sources.push_back({table.rows[r].source, budget_detail::kind_name(table.rows[r].kind),
                           table.variance(r, i) * scale[i], table.share(r, i)});
    out.outputs.push_back(std::move(b));
  }
  const mat diff = budget.sum_of_sources() - budget.total();
  out.sum_vs_total = diff.cwiseAbs().maxCoeff() / budget.total().cwiseAbs().maxCoeff();
  return out;
}

}  // namespace hydrofoil
