// SPDX-License-Identifier: MIT
// The 13-state error model of spec A§3: x' = F x + G w with the article's f_ij and G_ij, the
// roll-formula coupling ("coupled F", the baseline) or the article-literal F, the GNSS and
// speed-log measurement matrices, the angle-of-attack coefficients a_1…a_6 and the derived P0.
#pragma once

#include <cmath>

#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/frames.hpp"
#include "hydrofoil/spec/sensor_table.hpp"
#include "kf/types.hpp"

namespace hydrofoil {

/// Where F, G, H and a are evaluated: the estimate (EKF) or the truth (covariance analysis).
struct linearization_point {
  double K = 0, psi = 0, theta = 0;  ///< heading, trim, roll [rad]
  double K_dot = 0;                  ///< heading rate (K'_m for the estimate) [rad/s]
  double psi_dot = 0;                ///< trim rate [rad/s]
  vec3 v;                            ///< velocity over ground in NhE [m/s]
  double phi = 0;                    ///< latitude [rad]
  vec3 W;                            ///< bias-compensated specific force in body axes [m/s²]
};

/// Spec A§3. x = computed − true for navigation states; states 10-13 are the residual sensor
/// biases (measured − true after the algorithm's compensation); w = [n_g n_x n_y n_z xi_g … xi_z].
struct error_model {
  enum index : int { dK, dpsi, dtheta, dvN, dvh, dvE, dphi, dh, dlambda, bwz, bWx, bWy, bWz, size };
  enum noise_index : int { n_g, n_x, n_y, n_z, xi_g, xi_x, xi_y, xi_z, noise_size };
  enum class variant { coupled, literal };  ///< roll-formula coupling (baseline) or the article's F
  enum class p0_mode { derived, diag };  ///< A§3 P0 with the levelling correlations, or diagonal

  using state = kf::vector<size>;
  using matrix = kf::matrix<size, size>;
  using noise_matrix = kf::matrix<size, noise_size>;

  sensor_table table = sensor_table::article();
  variant F_variant = variant::coupled;
  double sigma_hm = 0.2;  ///< height pseudo-measurement sigma [m] (A§5 item 3)

  /// Roll-formula coupling: dtheta_total = x3 + k·x with k_psi = tan psi tan theta,
  /// k_vN = K' cos K/(g cos psi), k_vE = K' sin K/(g cos psi), k_K = K' v_lat/(g cos psi).
  /// Zero for the literal variant.
  state k(const linearization_point& p) const {
    state kv = state::Zero();
    if (F_variant == variant::literal) return kv;
    const double gc = g * std::cos(p.psi);
    const double v_lat = p.v.dot(z_g(p.K));  // d v_xg / dK
    kv[dK] = p.K_dot * v_lat / gc;
    kv[dpsi] = std::tan(p.psi) * std::tan(p.theta);
    kv[dvN] = p.K_dot * std::cos(p.K) / gc;
    kv[dvE] = p.K_dot * std::sin(p.K) / gc;
    return kv;
  }

  /// The article's non-zero f_ij (1-based in the article, index names here).
  matrix F_article(const linearization_point& p) const {
    matrix F = matrix::Zero();
    const double sp = std::sin(p.psi), cp = std::cos(p.psi), tt = std::tan(p.theta);
    F(dpsi, dpsi) = sp * tt * p.K_dot;                          // f2,2
    F(dpsi, dtheta) = -(cp * p.K_dot - tt * p.psi_dot);         // f2,3
    F(dpsi, bwz) = 1.0 / std::cos(p.theta);                     // f2,10
    F.block<3, 1>(dvN, dK) = B(p.K, p.psi, p.theta) * p.W;      // f4..6,1 = B W
    F.block<3, 1>(dvN, dpsi) = D(p.K, p.psi, p.theta) * p.W;    // f4..6,2 = D W
    F.block<3, 1>(dvN, dtheta) = E(p.K, p.psi, p.theta) * p.W;  // f4..6,3 = E W
    F.block<3, 3>(dvN, bWx) = C(p.K, p.psi, p.theta);           // f4..6,11..13 = C
    F(dphi, dvN) = 1.0 / R_earth;                               // f7,4
    F(dh, dvh) = 1.0;                                           // f8,5
    F(dlambda, dvE) = 1.0 / (R_earth * std::cos(p.phi));        // f9,6
    return F;
  }

  /// Continuous F: the article's, plus F[:,3] kᵀ for the coupled variant.
  matrix F(const linearization_point& p) const {
    matrix F = F_article(p);
    if (F_variant == variant::coupled) F += F.col(dtheta) * k(p).transpose();
    return F;
  }

  /// G (13×8): G2,1 = 1/cos theta (printed G1,1, A§5 item 1), G4..6,2..4 = C, sqrt(Q) of biases.
  noise_matrix G(const linearization_point& p) const {
    noise_matrix G = noise_matrix::Zero();
    G(dpsi, n_g) = 1.0 / std::cos(p.theta);
    G.block<3, 3>(dvN, n_x) = C(p.K, p.psi, p.theta);
    G(bwz, xi_g) = table.gyro.sqrt_Q;
    G(bWx, xi_x) = table.acc_x.sqrt_Q;
    G(bWy, xi_y) = table.acc_y.sqrt_Q;
    G(bWz, xi_z) = table.acc_z.sqrt_Q;
    return G;
  }

  /// Qc = diag(N_g², N_x², N_y², N_z², 1, 1, 1, 1).
  kf::matrix<noise_size, noise_size> Qc() const {
    kf::vector<noise_size> q;
    q << table.gyro.N * table.gyro.N, table.acc_x.N * table.acc_x.N, table.acc_y.N * table.acc_y.N,
        table.acc_z.N * table.acc_z.N, 1, 1, 1, 1;
    return q.asDiagonal();
  }

  /// GNSS + height: z = [v_N, v_E, phi, h, lambda]^INS − external; H selects states 4, 6, 7, 8, 9.
  static kf::matrix<5, size> H_gnss() {
    kf::matrix<5, size> H = kf::matrix<5, size>::Zero();
    H(0, dvN) = H(1, dvE) = H(2, dphi) = H(3, dh) = H(4, dlambda) = 1.0;
    return H;
  }
  /// The height pseudo-measurement alone (the row h of H_gnss), for the epochs without a fix.
  static kf::matrix<1, size> H_height() {
    kf::matrix<1, size> H = kf::matrix<1, size>::Zero();
    H(0, dh) = 1.0;
    return H;
  }
  /// R = diag(0.3², 0.3², (50/R)², sigma_hm², (50/(R cos phi))²).
  kf::matrix<5, 5> R_gnss(double phi) const {
    const double sv = table.gnss_velocity, sp = table.gnss_position / R_earth;
    const double sl = table.gnss_position / (R_earth * std::cos(phi));
    return kf::vector<5>{sv * sv, sv * sv, sp * sp, sigma_hm * sigma_hm, sl * sl}.asDiagonal();
  }

  /// Speed log: z_log = (C e_x)·v − v_x^log, H = [(B e_x)·v, (D e_x)·v, (E e_x)·v, (C e_x)ᵀ, 0…]
  /// plus the roll coupling H[3] kᵀ.
  kf::matrix<1, size> H_log(const linearization_point& p) const {
    kf::matrix<1, size> H = kf::matrix<1, size>::Zero();
    H(0, dK) = B(p.K, p.psi, p.theta).col(0).dot(p.v);
    H(0, dpsi) = D(p.K, p.psi, p.theta).col(0).dot(p.v);
    H(0, dtheta) = E(p.K, p.psi, p.theta).col(0).dot(p.v);
    H.block<1, 3>(0, dvN) = C(p.K, p.psi, p.theta).col(0).transpose();
    if (F_variant == variant::coupled) H += H(0, dtheta) * k(p).transpose();
    return H;
  }
  double R_log() const { return table.speed_log * table.speed_log; }

  /// AoA error dalpha = aᵀ x (A§3): s = sqrt(v² − v_y²), a1 = (B e_y)·v/s, a2 = (D e_y)·v/s,
  /// a3 = (E e_y)·v/s, [a4 a5 a6] = (C e_y − (v_y/v²) v)ᵀ/s; plus a3 k for the coupled variant.
  state a(const linearization_point& p) const {
    state av = state::Zero();
    const vec3 Cy = C(p.K, p.psi, p.theta).col(1);
    const double vy = Cy.dot(p.v), v2 = p.v.squaredNorm();
    const double s = std::sqrt(v2 - vy * vy);
    av[dK] = B(p.K, p.psi, p.theta).col(1).dot(p.v) / s;
    av[dpsi] = D(p.K, p.psi, p.theta).col(1).dot(p.v) / s;
    av[dtheta] = E(p.K, p.psi, p.theta).col(1).dot(p.v) / s;
    av.segment<3>(dvN) = (Cy - (vy / v2) * p.v) / s;
    if (F_variant == variant::coupled) av += av[dtheta] * k(p);
    return av;
  }
  /// sigma_alpha = sqrt(aᵀ P a).
  static double sigma_aoa(const state& av, const matrix& P) { return std::sqrt(av.dot(P * av)); }
  /// The article's "maximum" variance formula, sqrt(sum a_i² P_ii) (A§5 item 12).
  static double sigma_aoa_diagformula(const state& av, const matrix& P) {
    return std::sqrt(av.cwiseAbs2().dot(P.diagonal()));
  }

  /// P0 of A§3 at the initial trim psi0 and roll theta0 and latitude phi: dK 1°, levelling
  /// correlations cov(dpsi, db_x) = +sigma_bx²/(g cos psi0), cov(dtheta, db_z) =
  /// −sigma_bz²/(g cos psi0 cos theta0), dv (0.3, 0.2, 0.3), 50 m, h 0.3 m, run-to-run biases.
  matrix P0(double psi0, double theta0, double phi, p0_mode mode = p0_mode::derived) const {
    matrix P = matrix::Zero();
    const double sbx = table.acc_x.run_to_run, sbz = table.acc_z.run_to_run;
    const double gx = g * std::cos(psi0), gz = g * std::cos(psi0) * std::cos(theta0);
    const double lev = table.levelling_noise;
    P(dK, dK) = table.heading_offset * table.heading_offset;
    P(dpsi, dpsi) = (sbx / gx) * (sbx / gx) + lev * lev;
    P(dtheta, dtheta) = (sbz / gz) * (sbz / gz) + lev * lev;
    for (int i = 0; i < 3; ++i)
      P(dvN + i, dvN + i) = table.initial_velocity[i] * table.initial_velocity[i];
    const double sp = table.initial_position / R_earth;
    const double sl = table.initial_position / (R_earth * std::cos(phi));
    P(dphi, dphi) = sp * sp;
    P(dh, dh) = table.initial_height * table.initial_height;
    P(dlambda, dlambda) = sl * sl;
    P(bwz, bwz) = table.gyro.run_to_run * table.gyro.run_to_run;
    P(bWx, bWx) = sbx * sbx;
    P(bWy, bWy) = table.acc_y.run_to_run * table.acc_y.run_to_run;
    P(bWz, bWz) = sbz * sbz;
    if (mode == p0_mode::derived) {
      P(dpsi, bWx) = P(bWx, dpsi) = sbx * sbx / gx;
      P(dtheta, bWz) = P(bWz, dtheta) = -sbz * sbz / gz;
    }
    return P;
  }
};

}  // namespace hydrofoil
