// SPDX-License-Identifier: MIT
// A fixed-lag smoother for online use: it filters, keeps the last Lag + 1 filtered estimates and
// the Lag predictions between them in fixed-size ring buffers, and on request runs the smoother of
// the filter's type (kf/rts_smoother.hpp) backwards over that window. Its estimate of step k − Lag
// is by definition the full smoother's estimate of that step from the data up to step k, and it
// is computed by the same backward step, so the two agree to the last bit. Nothing allocates.
#pragma once

#include <array>
#include <concepts>
#include <cstddef>
#include <stdexcept>
#include <string>
#include <type_traits>
#include <utility>

#include "kf/concepts.hpp"
#include "kf/detail/requirements.hpp"
#include "kf/forward_pass.hpp"
#include "kf/result.hpp"
#include "kf/rts_smoother.hpp"

namespace kf {

/// A smoothed estimate x_{j|k}, P_{j|k} of one step j from the data up to the newest step k.
/// On any status but `accepted`, `estimate` is NaN and `failed_step` is the step i whose backward
/// step i ← i + 1 failed.
template <class Filter>
struct [[nodiscard]] smoothed_estimate {
  kf::status status = kf::status::accepted;  ///< accepted, or why a backward step failed
  std::size_t step = 0;                      ///< j, the step this is the estimate of
  std::size_t failed_step = 0;               ///< i, when the backward step i ← i + 1 failed
  gaussian_estimate<Filter> estimate;        ///< in the filter's representation (P, or S)

  /// True when the estimate was smoothed (status accepted).
  constexpr explicit operator bool() const noexcept { return status == kf::status::accepted; }
};

namespace detail {

/// The visitor of lagged() and smoothed().
struct ignore_estimates {
  template <class Estimate>
  void operator()(std::size_t, const Estimate&) const {}
};

/// The backward pass over a fixed-lag window from its newest step down to step j, calling
/// visit(i, x_{i|newest}) on the way. Step i is in slot i mod `slots` of the two ring buffers. A
/// free function of the slot count, not of the lag, so that every lag shares one instantiation.
template <class Filter, class Visitor>
smoothed_estimate<Filter> smooth_ring(const Filter& filter,
                                      const gaussian_estimate<Filter>* filtered,
                                      const prediction<Filter>* predictions, std::size_t slots,
                                      std::size_t newest, std::size_t j, Visitor&& visit) {
  smoothed_estimate<Filter> result;
  result.step = j;
  const backward_step<Filter> step(filter);
  gaussian_estimate<Filter> current = filtered[newest % slots];
  visit(newest, std::as_const(current));
  for (std::size_t i = newest; i-- > j;) {
    gaussian_estimate<Filter> previous;
    const status s = step(filtered[i % slots], predictions[i % slots], current, previous);
    if (s != status::accepted) {
      result.status = s;
      result.failed_step = i;
      return result;
    }
    current = previous;
    visit(i, std::as_const(current));
  }
  result.estimate = current;
  return result;
}

}  // namespace detail

/// Filters with `Filter` and smooths over the last Lag steps. Steps are counted as in
/// kf::forward_pass: step 0 is the filter's estimate at construction, each accepted predict makes
/// a new step, and accepted updates refine the newest one. lagged() is the estimate of step
/// k − Lag given steps 0..k (of step 0 while fewer than Lag + 1 steps have been seen), at a cost
/// of Lag backward steps per call (docs/smoothing.md); with Lag at least the length of the run it
/// is the full smoother. The object holds (Lag + 1) (N + N² + input + 1) scalars.
template <class Filter, std::size_t Lag>
class fixed_lag_smoother {
  static_assert(filter_like<Filter>,
                "kf::fixed_lag_smoother: the first argument must be a kf filter (kf::ekf, "
                "kf::ukf, kf::sr_ekf or kf::sr_ukf)");
  static_assert(std::default_initializable<typename Filter::input>,
                "kf::fixed_lag_smoother keeps the inputs of the last Lag predictions in a "
                "fixed-size ring buffer: the model's input type must be default-constructible");

 public:
  using filter_type = Filter;                        ///< the filter it runs
  using estimate_type = gaussian_estimate<Filter>;   ///< one step's estimate (x, and P or S)
  using input = typename Filter::input;              ///< the process model's input
  using scalar = scalar_of<typename Filter::state>;  ///< the filter's scalar type
  static constexpr std::size_t lag = Lag;            ///< Lag, the window's length in steps

  /// Takes the filter; its current estimate is step 0.
  explicit fixed_lag_smoother(Filter filter) : filter_(std::move(filter)) {
    filtered_[0] = estimate_type(filter_);
  }

  /// The filter's predict(dt); on success the new estimate becomes the newest step.
  predict_result predict(scalar dt) requires(!declares_input<typename Filter::process_type>) {
    const predict_result result = filter_.predict(dt);
    if (result) push(input{}, dt);
    return result;
  }

  /// The filter's predict(u, dt); on success the new estimate becomes the newest step.
  predict_result predict(const input& u,
                         scalar dt) requires declares_input<typename Filter::process_type> {
    const predict_result result = filter_.predict(u, dt);
    if (result) push(u, dt);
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
  /// k, the newest step (0 at construction).
  std::size_t newest() const { return steps_ - 1; }
  /// The oldest step in the window: max(k − Lag, 0).
  std::size_t oldest() const { return steps_ > Lag ? steps_ - 1 - Lag : 0; }

  /// x_{j|k}, P_{j|k} for j = oldest(): the fixed-lag estimate.
  smoothed_estimate<Filter> lagged() const {
    return backward(oldest(), detail::ignore_estimates{});
  }

  /// x_{j|k}, P_{j|k} for a step j of the window, in k − j backward steps. Throws
  /// std::out_of_range if j is not in [oldest(), newest()].
  smoothed_estimate<Filter> smoothed(std::size_t j) const {
    if (j < oldest() || j > newest())
      throw std::out_of_range("kf::fixed_lag_smoother::smoothed: step " + std::to_string(j) +
                              " is outside the window [" + std::to_string(oldest()) + ", " +
                              std::to_string(newest()) + "]");
    return backward(j, detail::ignore_estimates{});
  }

  /// One backward pass over the whole window: calls visit(j, estimate) for j = k, k − 1, …,
  /// oldest() with each smoothed estimate x_{j|k}, P_{j|k}, and returns the oldest one, as
  /// lagged() does. On a failure the steps not yet visited are not visited.
  template <class Visitor>
  smoothed_estimate<Filter> smooth_window(Visitor&& visit) const {
    return backward(oldest(), visit);
  }

 private:
  template <class Measurement, class Z>
  auto update_with(const Measurement& model, const Z& z) {
    auto result = filter_.update(model, z);
    if (result) filtered_[slot(newest())] = estimate_type(filter_);
    return result;
  }

  static std::size_t slot(std::size_t step) { return step % (Lag + 1); }

  void push(const input& u, scalar dt) {
    predictions_[slot(newest())] = prediction<Filter>{u, dt};  // from the current newest step
    ++steps_;
    filtered_[slot(newest())] = estimate_type(filter_);
  }

  template <class Visitor>
  smoothed_estimate<Filter> backward(std::size_t j, Visitor&& visit) const {
    return detail::smooth_ring(filter_, filtered_.data(), predictions_.data(), Lag + 1, newest(), j,
                               visit);
  }

  Filter filter_;
  std::array<estimate_type, Lag + 1> filtered_;          ///< step i in slot i mod (Lag + 1)
  std::array<prediction<Filter>, Lag + 1> predictions_;  ///< the prediction i → i + 1, likewise
  std::size_t steps_ = 1;
};

}  // namespace kf
