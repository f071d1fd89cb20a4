// SPDX-License-Identifier: MIT
// What a filter step reports. A step throws nothing of its own and never leaves a half-updated
// filter: it returns a typed status, and on anything but `accepted` the state and covariance are
// bitwise what they were before the call. An exception thrown by the model passes through with
// the same guarantee (the strong one: docs/robustness.md).
#pragma once

#include <limits>
#include <string_view>

#include "kf/types.hpp"

namespace kf {

/// Why a step was accepted or rejected.
enum class status {
  accepted,               ///< the step was applied
  non_finite_input,       ///< z or u holds NaN or Inf, or z ⊖ ẑ overflows
  non_finite_model,       ///< f, h, a Jacobian, Q or R returned NaN or Inf
  not_positive_definite,  ///< Q, R, the innovation covariance S or the new P is not SPD
  ill_conditioned,        ///< S is too ill-conditioned for the conventional form to be trusted
  /// No longer returned by kf's filters: a predicted covariance that cannot be factored is
  /// not_positive_definite in all four (docs/robustness.md). Kept so that code naming it compiles.
  factorization_failed,
  downdate_failed,  ///< a square-root Cholesky downdate would make the factor indefinite
  gated,            ///< the NIS exceeded the chi-square gate; the measurement is an outlier
  /// dt is not a finite positive number (NaN, ±Inf, 0 or negative): a time step is its own kind
  /// of bad input, most often a clock that went backwards or repeated a stamp.
  invalid_time_step,
  /// F or Q has a nonzero entry where the process model's F_sparsity or Q_sparsity
  /// (kf/sparsity.hpp) says it has none: the model broke its promise, and the filter that relies
  /// on it (kf::ekf for F, every filter for Q) refuses the predict rather than drop the entry.
  outside_declared_sparsity,
};

/// A short English name of a status, for logs and JSON.
constexpr std::string_view to_string(status s) noexcept {
  switch (s) {
    case status::accepted:
      return "accepted";
    case status::non_finite_input:
      return "non_finite_input";
    case status::non_finite_model:
      return "non_finite_model";
    case status::not_positive_definite:
      return "not_positive_definite";
    case status::ill_conditioned:
      return "ill_conditioned";
    case status::factorization_failed:
      return "factorization_failed";
    case status::downdate_failed:
      return "downdate_failed";
    case status::gated:
      return "gated";
    case status::invalid_time_step:
      return "invalid_time_step";
    case status::outside_declared_sparsity:
      return "outside_declared_sparsity";
  }
  return "unknown";
}

/// The result of `predict`: converts to `true` when the prediction was applied.
struct predict_result {
  kf::status status = kf::status::accepted;  ///< accepted, or why the prediction was refused
  /// True when the prediction was applied (status accepted).
  constexpr explicit operator bool() const noexcept { return status == kf::status::accepted; }
};

/// The result of `update(model, z)`: converts to `true` when the measurement was applied.
/// It carries the innovation y = z ⊖ h(x⁻), its covariance S and the NIS yᵀ S⁻¹ y, filled as far
/// as the update got (the NIS is NaN when S could not be factored).
template <int M, class Scalar = double>
struct [[nodiscard]] update_result {
  kf::status status = kf::status::accepted;  ///< accepted, or why the update was refused
  vector<M, Scalar> innovation = vector<M, Scalar>::Zero();                   ///< y = z ⊖ h(x⁻)
  matrix<M, M, Scalar> innovation_covariance = matrix<M, M, Scalar>::Zero();  ///< S
  Scalar nis = std::numeric_limits<Scalar>::quiet_NaN();  ///< yᵀ S⁻¹ y (NaN if S did not factor)

  /// True when the measurement was applied (status accepted).
  constexpr explicit operator bool() const noexcept { return status == kf::status::accepted; }
};

}  // namespace kf
