// SPDX-License-Identifier: MIT
// The stored forward pass a smoother runs backwards over: the filtered estimate at every step and
// the (u, dt) of each prediction between them. kf::recorder wraps any of the four filters and
// records as it filters; kf::forward_pass takes snapshots pushed by hand. An estimate is kept the
// way its filter keeps it (x with P, or with the factor S of P = S Sᵀ), so nothing is refactored.
#pragma once

#include <concepts>
#include <cstddef>
#include <limits>
#include <type_traits>
#include <utility>
#include <vector>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/requirements.hpp"
#include "kf/result.hpp"
#include "kf/types.hpp"

namespace kf {

/// A Gaussian estimate as a filter of type Filter carries it: x with P (kf::ekf, kf::ukf) or with
/// the lower-triangular S of P = S Sᵀ (kf::sr_ekf, kf::sr_ukf). The accessors are the filter's.
/// A default-constructed estimate is NaN throughout: it is what a failed smoothing step leaves,
/// so that reading it by mistake cannot pass for a plausible value.
template <class Filter>
class gaussian_estimate {
 public:
  using state = typename Filter::state;            ///< the filter's state type
  using scalar = scalar_of<state>;                 ///< the filter's scalar type
  using covariance = typename Filter::covariance;  ///< N × N, the type of P (and of S)
  /// True for a square-root filter's estimate: it stores S, and sqrt_P() exists.
  static constexpr bool square_root = square_root_filter<Filter>;

  /// NaN throughout (see above).
  gaussian_estimate()
      : x_(state::Constant(std::numeric_limits<scalar>::quiet_NaN())),
        stored_(covariance::Constant(std::numeric_limits<scalar>::quiet_NaN())) {}

  /// The filter's current estimate.
  explicit gaussian_estimate(const Filter& filter) : x_(filter.x()), stored_(stored_of(filter)) {}

  /// x with `stored` = P (conventional filters) or S, lower-triangular with P = S Sᵀ (square-root
  /// filters).
  gaussian_estimate(const state& x, const covariance& stored) : x_(x), stored_(stored) {}

  /// The state estimate x.
  const state& x() const { return x_; }

  /// P: the stored matrix, or S Sᵀ formed on request for a square-root filter.
  decltype(auto) P() const { return detail::covariance_from<square_root>(stored_); }

  /// The lower-triangular factor S with P = S Sᵀ (square-root filters only).
  const covariance& sqrt_P() const requires square_root { return stored_; }

  /// What is stored: P, or S for a square-root filter.
  const covariance& stored() const { return stored_; }

 private:
  static covariance stored_of(const Filter& filter) {
    if constexpr (square_root) {
      return filter.sqrt_P();
    } else {
      return filter.P();
    }
  }

  state x_;
  covariance stored_;
};

/// One prediction of a forward pass: the input and the time step of `predict(u, dt)` (u is
/// kf::no_input for a model without input).
template <class Filter>
struct prediction {
  typename Filter::input u{};                ///< u, the input of the predict
  scalar_of<typename Filter::state> dt = 0;  ///< dt, its time step
};

/// A stored forward pass: the filtered estimates of steps 0..n and the n predictions between
/// them. Step 0 is the estimate the pass starts from; step k + 1 is reached from step k by one
/// `predict(u, dt)` and then any number of updates (none, one, or several measurements at that
/// time). Memory: one std::vector entry of N + N² scalars per step and one of (u, dt) per
/// prediction, grown as the pass grows (call reserve() to allocate once).
///
/// The pass does not check that an estimate pushed really came from the filter's predict with that
/// (u, dt): with kf::recorder it always does.
template <class Filter>
class forward_pass {
  static_assert(filter_like<Filter>,
                "kf::forward_pass: the argument must be a kf filter (kf::ekf, kf::ukf, "
                "kf::sr_ekf or kf::sr_ukf)");

 public:
  using filter_type = Filter;                        ///< the filter whose pass it stores
  using estimate_type = gaussian_estimate<Filter>;   ///< one step's estimate (x, and P or S)
  using prediction_type = prediction<Filter>;        ///< one prediction's (u, dt)
  using input = typename Filter::input;              ///< the process model's input
  using scalar = scalar_of<typename Filter::state>;  ///< the filter's scalar type

  /// Starts the pass at the filter's current estimate (step 0).
  explicit forward_pass(const Filter& filter) { filtered_.emplace_back(filter); }

  /// Appends step k + 1: the filter's estimate after `predict(dt)` (and the updates at that time,
  /// or call replace_last() after each of them). Returns status::invalid_time_step, and leaves the
  /// pass unchanged, if dt is not finite and positive.
  status push(const Filter& filter,
              scalar dt) requires(!declares_input<typename Filter::process_type>) {
    return append(filter, input{}, dt);
  }

  /// Appends step k + 1, reached by `predict(u, dt)`. Returns status::invalid_time_step if dt is
  /// not finite and positive, or status::non_finite_input if u (an Eigen vector or a number) holds
  /// NaN or Inf, and leaves the pass unchanged.
  status push(const Filter& filter, const input& u,
              scalar dt) requires declares_input<typename Filter::process_type> {
    return append(filter, u, dt);
  }

  /// The newest step takes the filter's current estimate: call it after an update.
  void replace_last(const Filter& filter) { filtered_.back() = estimate_type(filter); }

  /// Allocates room for `steps` steps at once.
  void reserve(std::size_t steps) {
    filtered_.reserve(steps);
    predictions_.reserve(steps > 0 ? steps - 1 : 0);
  }

  /// The number of steps n + 1 (at least 1).
  std::size_t size() const { return filtered_.size(); }
  /// The filtered estimate of step k.
  const estimate_type& filtered(std::size_t k) const { return filtered_[k]; }
  /// The prediction from step k to step k + 1, k < size() − 1.
  const prediction_type& prediction_from(std::size_t k) const { return predictions_[k]; }

 private:
  status append(const Filter& filter, const input& u, scalar dt) {
    if (!detail::valid_dt(dt)) return status::invalid_time_step;
    if (!detail::all_finite(u)) return status::non_finite_input;
    predictions_.push_back(prediction_type{u, dt});
    try {
      filtered_.emplace_back(filter);
    } catch (...) {  // std::bad_alloc: keep the two vectors in step
      predictions_.pop_back();
      throw;
    }
    return status::accepted;
  }

  std::vector<estimate_type> filtered_;
  std::vector<prediction_type> predictions_;
};

/// A filter that records its own forward pass: predict and update go to the filter, and every
/// accepted step is stored (a rejected one is not). It owns the filter, so that nothing can step
/// the filter behind the record's back; read it through filter().
///
/// The smoother later calls the model with the parameters it has then: a parameter that changes
/// over the run belongs in the input, which the record keeps for every step.
template <class Filter>
class recorder {
  static_assert(filter_like<Filter>,
                "kf::recorder: the argument must be a kf filter (kf::ekf, kf::ukf, kf::sr_ekf or "
                "kf::sr_ukf)");

 public:
  using filter_type = Filter;                        ///< the filter it owns
  using input = typename Filter::input;              ///< the process model's input
  using scalar = scalar_of<typename Filter::state>;  ///< the filter's scalar type

  /// Takes the filter; its current estimate is step 0.
  explicit recorder(Filter filter) : filter_(std::move(filter)), pass_(filter_) {}

  /// The filter's predict(dt); on success the new estimate is appended as the next step.
  predict_result predict(scalar dt) requires(!declares_input<typename Filter::process_type>) {
    const predict_result result = filter_.predict(dt);
    if (result) (void)pass_.push(filter_, dt);
    return result;
  }

  /// The filter's predict(u, dt); on success the new estimate is appended as the next step.
  predict_result predict(const input& u,
                         scalar dt) requires declares_input<typename Filter::process_type> {
    const predict_result result = filter_.predict(u, dt);
    if (result) (void)pass_.push(filter_, u, dt);
    return result;
  }

  /// The filter's update(model, z); on success the newest step takes the updated estimate.
  template <class Measurement>
  auto update(const Measurement& model, const detail::safe_measurement<Measurement>& z) {
    return update_with(model, z);
  }

  /// The same for z of another type, passed on as it is: the filter converts an Eigen
  /// expression of the measurement's size, and refuses anything else with kf's message.
  template <class Measurement, class Z>
  requires(
      !std::is_same_v<std::remove_cvref_t<Z>,
                      detail::safe_measurement<Measurement>>) auto update(const Measurement& model,
                                                                          const Z& z) {
    return update_with(model, z);
  }

  /// The filter, at the newest step.
  const Filter& filter() const { return filter_; }
  /// The record so far, as kf::smooth takes it.
  const forward_pass<Filter>& pass() const { return pass_; }
  /// Allocates room for `steps` steps at once (forward_pass::reserve).
  void reserve(std::size_t steps) { pass_.reserve(steps); }

 private:
  template <class Measurement, class Z>
  auto update_with(const Measurement& model, const Z& z) {
    auto result = filter_.update(model, z);
    if (result) pass_.replace_last(filter_);
    return result;
  }

  Filter filter_;
  forward_pass<Filter> pass_;
};

}  // namespace kf
