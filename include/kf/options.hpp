// SPDX-License-Identifier: MIT
// The options every filter shares: the NIS gate, sequential scalar updates and the conditioning
// guard of the conventional forms. They are validated at construction (std::invalid_argument
// naming the option), so a bad value never reaches the filter loop.
#pragma once

#include <cmath>
#include <optional>
#include <stdexcept>
#include <string>

namespace kf {

/// The options every filter's constructor takes (kf::ekf, kf::ukf, kf::sr_ekf, kf::sr_ukf).
/// Default-constructed, only the conditioning guard is on.
struct filter_options {
  /// Chi-square gate on the NIS: 0 turns it off; p in (0, 1) rejects a measurement of dimension m
  /// whose NIS exceeds the p-quantile of χ²(m) (status::gated). 0.999 rejects 1 in 1000 good ones.
  double gate_probability = 0.0;

  /// kf::ekf and kf::sr_ekf: process a measurement whose R is diagonal one component at a time
  /// (linearised once, at the prior), which equals the vector update; other R go through the
  /// vector update. The unscented filters ignore it.
  bool sequential_updates = false;

  /// Conditioning guard. kf::ekf and kf::ukf reject an update whose innovation covariance, scaled
  /// to unit diagonal, has a reciprocal condition number below this (status::ill_conditioned):
  /// there the conventional gain has lost most of its digits (error ≈ ε/rcond) and a square-root
  /// filter is the right tool. kf::sr_ukf rejects an update whose innovation factor resolves less
  /// than this fraction of the predicted measurements (sigma points cannot see information below
  /// the rounding of h), and one that takes a state's σ below this fraction of its prior spread
  /// (S⁺ is resolved to about ε of it); kf::ukf also rejects an update that takes a state's
  /// variance below this fraction of its prior variance (P⁺ = P⁻ − K S Kᵀ is resolved to about
  /// ε P⁻). kf::sr_ekf needs no guard. 0 turns it off; unset, it is the default of the filter's
  /// scalar for kf::ekf and kf::ukf (kf::default_min_innovation_rcond<Scalar>), and
  /// kf::default_min_factor_resolution for kf::sr_ukf.
  std::optional<double> min_innovation_rcond{};
};

/// The conditioning guard's default for a scalar type: where the gain keeps no more than the
/// digits worth having, ε/rcond. In double 1e-10 (ε/rcond ≈ 2e-6: six digits kept, far from any
/// well-posed navigation update). In float that rule would refuse ordinary updates (float has
/// seven digits in all), so 1e-5: ε/rcond ≈ 1e-2, two digits kept, where a float gain that has
/// lost more is no longer an estimate. (The old single default, 1e-10, sat below float's own
/// precision, so the guard could not fire in float.)
template <class Scalar>
inline constexpr double default_min_innovation_rcond = 1e-10;
/// float's default (see above).
template <>
inline constexpr double default_min_innovation_rcond<float> = 1e-5;

/// kf::sr_ukf's guard: the least ratio of its innovation factor's smallest pivot to the largest
/// predicted measurement, and of each posterior σ to the spread of that state's prior sigma
/// deviations. It is not a reciprocal condition number of S (it is about the factor,
/// S's square root, against h's rounding) and it can fall far below ε, so one default serves
/// every scalar: on Dyer–McReynolds it passes δ = 10⁻⁹ and refuses 10⁻¹⁰ (sr_ukf.hpp). In float
/// it lets R = 1e-30 I next to P ≈ I through with a posterior variance of 4e-15 (float's own
/// resolution of a state near 1), as it must a state measured twice at r = 1e-14, which the joint
/// form gets right to 1e-7 of its σ at the same ratio (docs/robustness.md, "In float").
inline constexpr double default_min_factor_resolution = 1e-10;

namespace detail {
inline void validate(const filter_options& o, const char* filter) {
  const std::string who = std::string(filter) + ": ";
  if (!(o.gate_probability == 0.0 || (o.gate_probability > 0.0 && o.gate_probability < 1.0)))
    throw std::invalid_argument(who + "gate_probability must be 0 (off) or in (0, 1), got " +
                                std::to_string(o.gate_probability));
  if (o.min_innovation_rcond && !(*o.min_innovation_rcond >= 0.0 && *o.min_innovation_rcond < 1.0))
    throw std::invalid_argument(who + "min_innovation_rcond must be in [0, 1), got " +
                                std::to_string(*o.min_innovation_rcond));
}
/// The conditioning guard in force for kf::ekf or kf::ukf of scalar type Scalar.
template <class Scalar>
double min_innovation_rcond(const filter_options& o) {
  return o.min_innovation_rcond.value_or(default_min_innovation_rcond<Scalar>);
}
/// The options, validated: for member initialisers, so that nothing is built from a bad option.
inline const filter_options& validated(const filter_options& o, const char* filter) {
  validate(o, filter);
  return o;
}
}  // namespace detail

}  // namespace kf
