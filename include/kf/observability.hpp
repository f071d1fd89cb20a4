// SPDX-License-Identifier: MIT
// Observability along a trajectory: which states do the measurements actually inform, and when?
// Three measures. The variance ratio P_ii(t)/P_ii(0) along a run (the hydrofoil article's Fig. 6:
// a ratio that stays near 1 marks a state the sensors do not see). The variance reduction each
// sensor's updates bring, diag(P⁻) − diag(P⁺) summed per sensor, which tells which sensor informs
// which state. And the observability Gramian of the linearised model over a window, with its
// numerical rank and its least observable directions, which tells it before any filter runs.
#pragma once

#include <Eigen/Eigenvalues>
#include <concepts>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <vector>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky.hpp"
#include "kf/detail/model_access.hpp"
#include "kf/types.hpp"

namespace kf {

namespace detail {
/// The kf models an observability window over K errors linearises: a process model (without or
/// with input) whose error space has K dimensions (its state, or its tangent on a manifold), and
/// a measurement model on that process's state. A vector-space measurement model may come alone.
template <class M, int K, class Scalar>
concept gramian_process = declares_state<M> && tangent_dim<M>
== K&& std::same_as<scalar_of<state_of<M>>, Scalar> && !declares_input<M>;
template <class M, int K, class Scalar>
concept gramian_process_with_input = declares_state<M> && tangent_dim<M>
== K&& std::same_as<scalar_of<state_of<M>>, Scalar>&& declares_input<M>;
template <class P, class M>
concept gramian_measurement_of = declares_state<P> && declares_state<M> &&
    declares_measurement<M> && std::same_as<state_of<M>, state_of<P>>;
/// A process model without input and a measurement model on the same state.
template <class P, class M>
concept gramian_pair = gramian_measurement_of<P, M> && !declares_input<P>;
}  // namespace detail

/// The variance ratio P_ii(t_k)/P_ii(t_0) of every stored covariance: element k of the result
/// holds the N ratios of covariances[k] to covariances[0] (so element 0 is all ones). Throws
/// std::invalid_argument if the sequence is empty, a covariance is not finite, or a variance of
/// covariances[0] is not positive.
template <int N, class Scalar>
std::vector<vector<N, Scalar>> variance_ratio(
    const std::vector<matrix<N, N, Scalar>>& covariances) {
  if (covariances.empty()) throw std::invalid_argument("kf::variance_ratio: no covariances");
  const vector<N, Scalar> initial = covariances.front().diagonal();
  if (!initial.allFinite() || !(initial.array() > Scalar(0)).all())
    throw std::invalid_argument(
        "kf::variance_ratio: the initial variances must be finite and positive");
  std::vector<vector<N, Scalar>> ratios;
  ratios.reserve(covariances.size());
  for (std::size_t k = 0; k < covariances.size(); ++k) {
    if (!covariances[k].allFinite())
      throw std::invalid_argument("kf::variance_ratio: covariance " + std::to_string(k) +
                                  " is not finite");
    ratios.push_back(covariances[k].diagonal().cwiseQuotient(initial));
  }
  return ratios;
}

/// The variance reduction each sensor's updates bring, diag(P⁻) − diag(P⁺), summed per sensor
/// over a run. Record an update with the filter's P() just before and just after it; a rejected
/// update changes nothing and adds zero. Sensors are kept in the order they were first recorded.
template <int N, class Scalar = double>
class variance_reduction {
 public:
  using covariance = matrix<N, N, Scalar>;  ///< N × N, the type of the P recorded

  /// One sensor's total.
  struct sensor_total {
    std::string sensor;                                       ///< the sensor's name, as recorded
    vector<N, Scalar> reduction = vector<N, Scalar>::Zero();  ///< Σ diag(P⁻) − diag(P⁺)
    std::size_t updates = 0;                                  ///< the updates recorded
  };

  /// Adds diag(prior) − diag(posterior) to `sensor`'s total. Throws std::invalid_argument if
  /// either covariance is not finite.
  void record(std::string_view sensor, const covariance& prior, const covariance& posterior) {
    if (!prior.allFinite() || !posterior.allFinite())
      throw std::invalid_argument("kf::variance_reduction::record: sensor '" + std::string(sensor) +
                                  "': a covariance is not finite");
    sensor_total& t = find_or_add(sensor);
    t.reduction += prior.diagonal() - posterior.diagonal();
    ++t.updates;
  }

  /// Every sensor's total, in the order of their first record.
  const std::vector<sensor_total>& sensors() const noexcept { return totals_; }

  /// One sensor's total; throws std::out_of_range for a sensor never recorded.
  const sensor_total& at(std::string_view sensor) const {
    for (const sensor_total& t : totals_)
      if (t.sensor == sensor) return t;
    throw std::out_of_range("kf::variance_reduction::at: no sensor '" + std::string(sensor) + "'");
  }

  /// The reduction of all sensors together.
  vector<N, Scalar> total() const {
    vector<N, Scalar> sum = vector<N, Scalar>::Zero();
    for (const sensor_total& t : totals_) sum += t.reduction;
    return sum;
  }

 private:
  sensor_total& find_or_add(std::string_view sensor) {
    for (sensor_total& t : totals_)
      if (t.sensor == sensor) return t;
    totals_.push_back({std::string(sensor), vector<N, Scalar>::Zero(), 0});
    return totals_.back();
  }

  std::vector<sensor_total> totals_;
};

/// Eigenvalues of the Gramian below this fraction of the largest count as unobservable: far above
/// the rounding of the Gramian's sums (≈ K N ε, 1e-12 for a thousand steps), and a direction 10⁹
/// times less informed than the best one (its standard deviation 3·10⁴ times larger) is
/// unobservable in practice. Pass another tolerance where the units call for it.
inline constexpr double default_observability_tolerance = 1e-9;

/// The eigen-decomposition of an observability Gramian W (symmetric positive semi-definite).
template <int N, class Scalar = double>
struct observability_analysis {
  matrix<N, N, Scalar> gramian;     ///< W, as analysed
  vector<N, Scalar> eigenvalues;    ///< ascending: eigenvalues[0] is the least observable
  matrix<N, N, Scalar> directions;  ///< unit eigenvectors, column j for eigenvalues[j]; a
                                    ///< direction's sign is arbitrary
  int rank = 0;                     ///< eigenvalues > relative_tolerance · largest eigenvalue
  Scalar relative_tolerance = 0;    ///< the tolerance the rank was counted with

  /// True when every direction is observable: rank N.
  bool full_rank() const noexcept { return rank == N; }

  /// The least observable direction: the unit state direction the measurements inform least.
  vector<N, Scalar> least_observable() const { return directions.col(0); }

  /// The directions counted as unobservable (N − rank columns, the least observable first).
  Eigen::Matrix<Scalar, N, Eigen::Dynamic> unobservable_directions() const {
    return directions.leftCols(N - rank);
  }

  /// λmax/λmin: how much better the best direction is informed than the worst (+∞ if λmin ≤ 0).
  Scalar condition_number() const {
    const Scalar lo = eigenvalues[0];
    return lo > Scalar(0) ? eigenvalues[N - 1] / lo : std::numeric_limits<Scalar>::infinity();
  }
};

/// Eigen-decomposes a Gramian and counts its numerical rank: eigenvalues greater than
/// relative_tolerance times the largest (none if the largest is not positive). The eigenvalues
/// depend on the states' units: to compare directions in units of the initial uncertainty,
/// analyse D W D with D = diag(σ₀). Throws std::invalid_argument unless W is finite, symmetric
/// and of non-negative diagonal, and 0 ≤ relative_tolerance < 1.
template <int N, class Scalar>
observability_analysis<N, Scalar> analyse_observability(
    const matrix<N, N, Scalar>& W,
    std::type_identity_t<Scalar> relative_tolerance = default_observability_tolerance) {
  if (!(relative_tolerance >= Scalar(0) && relative_tolerance < Scalar(1)))
    throw std::invalid_argument("kf::analyse_observability: relative_tolerance must lie in [0, 1)");
  if (!W.allFinite() || !detail::plausible_covariance(W))
    throw std::invalid_argument(
        "kf::analyse_observability: the Gramian is not finite, symmetric and of non-negative "
        "diagonal");
  const Eigen::SelfAdjointEigenSolver<matrix<N, N, Scalar>> eigen(W);
  if (eigen.info() != Eigen::Success)
    throw std::invalid_argument("kf::analyse_observability: the eigen-decomposition failed");
  observability_analysis<N, Scalar> out;
  out.gramian = W;
  out.eigenvalues = eigen.eigenvalues();
  out.directions = eigen.eigenvectors();
  out.relative_tolerance = relative_tolerance;
  const Scalar largest = out.eigenvalues[N - 1];
  for (int i = 0; i < N; ++i)
    if (largest > Scalar(0) && out.eigenvalues[i] > relative_tolerance * largest) ++out.rank;
  return out;
}

/// The discrete observability Gramian accumulated along a window, one step at a time:
/// W = Σₖ Φ(k, 0)ᵀ Hₖᵀ Rₖ⁻¹ Hₖ Φ(k, 0), where Φ(k, 0) is the product of the transitions since the
/// window's start. W is the information the window's measurements carry about the state at its
/// start (with no process noise); a direction v with vᵀ W v = 0 is not observable over it.
/// Transitions and measurements come in any interleaving, as the filter meets them, given as
/// matrices or as kf models linearised along a trajectory (stored estimates, or the truth). On a
/// manifold the window is over the K-dimensional error at its start, the models linearised as
/// the EKFs do: F = ∂[f(x ⊞ δ) ⊟ f(x)]/∂δ, H = ∂h(x ⊞ δ)/∂δ at δ = 0, x the stored state.
template <int N, class Scalar = double>
class observability_window {
 public:
  using covariance = matrix<N, N, Scalar>;  ///< N × N, the type of F, Φ and W
  /// The error vector: the state of a vector-space model, the tangent of one on a manifold.
  using state = vector<N, Scalar>;

  /// Advances the window by a transition F (Φ ← F Φ). Throws std::invalid_argument if F is not
  /// finite.
  void propagate(const covariance& F) {
    if (!F.allFinite())
      throw std::invalid_argument("kf::observability_window::propagate: F is not finite");
    Phi_ = (F * Phi_).eval();
  }

  /// Advances by the process model's Jacobian F = ∂f/∂x at x over dt (its own F, or automatic
  /// differentiation of a template f; on a manifold ∂[f(x ⊞ δ) ⊟ f(x)]/∂δ), for a model without
  /// input.
  template <class Process>
  requires detail::gramian_process<Process, N, Scalar>
  void propagate(const Process& model, const state_of<Process>& x, Scalar dt) {
    propagate(detail::linearize_f(model, x, no_input{}, dt).F);
  }

  /// The same for a model that declares an input u.
  template <class Process>
  requires detail::gramian_process_with_input<Process, N, Scalar>
  void propagate(const Process& model, const state_of<Process>& x, const input_of<Process>& u,
                 Scalar dt) {
    propagate(detail::linearize_f(model, x, u, dt).F);
  }

  /// Adds a measurement H with noise covariance R at the current time: W += (HΦ)ᵀ R⁻¹ (HΦ).
  /// Throws std::invalid_argument if H is not finite or R not symmetric positive definite.
  template <int M>
  void observe(const matrix<M, N, Scalar>& H, const matrix<M, M, Scalar>& R) {
    if (!H.allFinite())
      throw std::invalid_argument("kf::observability_window::observe: H is not finite");
    matrix<M, M, Scalar> L = R;
    if (!R.allFinite() || !detail::plausible_covariance(R) || !detail::cholesky_in_place(L))
      throw std::invalid_argument(
          "kf::observability_window::observe: R is not finite and symmetric positive definite");
    matrix<M, N, Scalar> B = H * Phi_;  // L⁻¹ H Φ, so that W += Bᵀ B
    detail::forward_substitute(L, B);
    W_ += B.transpose() * B;
    detail::symmetrize(W_);
    ++measurements_;
  }

  /// Adds a measurement of a kf measurement model on a vector space linearised at x: its H(x) (own
  /// or automatic) and R(x). On a manifold the process gives ⊞: observe(process, model, x).
  template <class Measurement>
  requires declares_state<Measurement> && declares_measurement<Measurement>
  void observe(const Measurement& model, const state_of<Measurement>& x) {
    static_assert(std::same_as<state_of<Measurement>, state>,
                  "kf::observability_window::observe(model, x): the measurement model's state is "
                  "not the window's error vector (a state on a manifold?); pass the process "
                  "model too, observe(process, model, x), so that H = ∂h(x ⊞ δ)/∂δ");
    if constexpr (std::same_as<state_of<Measurement>, state>)  // (no second error after the first)
      observe(detail::dense_jacobian<N, Scalar>(detail::linearize_h(model, x).H), model.R(x));
  }

  /// Adds a measurement of a model on the state of `process`, linearised at the stored state x:
  /// H = ∂h(x ⊞ δ)/∂δ at δ = 0 with the process's ⊞ (or the model's own M × K H), and R(x).
  template <class Process, class Measurement>
  requires detail::gramian_measurement_of<Process, Measurement> &&
      (tangent_dim<Process> == N) void observe(const Process& process, const Measurement& model,
                                               const state_of<Process>& x) {
    observe(detail::dense_jacobian<N, Scalar>(detail::linearize_h(process, model, x).H),
            model.R(x));
  }

  /// W, the Gramian so far.
  const covariance& gramian() const noexcept { return W_; }
  const covariance& transition() const noexcept { return Phi_; }  ///< Φ(now, start)
  /// The number of measurements added.
  std::size_t measurements() const noexcept { return measurements_; }

  /// analyse_observability of the Gramian so far.
  observability_analysis<N, Scalar> analyse(
      Scalar relative_tolerance = default_observability_tolerance) const {
    return analyse_observability(W_, relative_tolerance);
  }

 private:
  covariance Phi_ = covariance::Identity();
  covariance W_ = covariance::Zero();
  std::size_t measurements_ = 0;
};

/// The Gramian of K measurements H[k], R[k] at times 0 … K − 1, with F[k] the transition from
/// time k to time k + 1 (so F has K − 1 elements). Throws std::invalid_argument for mismatched
/// lengths and as observability_window does.
template <int N, int M, class Scalar>
matrix<N, N, Scalar> observability_gramian(const std::vector<matrix<N, N, Scalar>>& F,
                                           const std::vector<matrix<M, N, Scalar>>& H,
                                           const std::vector<matrix<M, M, Scalar>>& R) {
  if (H.empty() || H.size() != R.size() || F.size() + 1 != H.size())
    throw std::invalid_argument(
        "kf::observability_gramian: needs K ≥ 1 measurements H and R and K − 1 transitions F; "
        "got " +
        std::to_string(H.size()) + " H, " + std::to_string(R.size()) + " R, " +
        std::to_string(F.size()) + " F");
  observability_window<N, Scalar> window;
  for (std::size_t k = 0; k < H.size(); ++k) {
    if (k > 0) window.propagate(F[k - 1]);
    window.observe(H[k], R[k]);
  }
  return window.gramian();
}

/// The Gramian of one sensor measuring at every point of a trajectory x₀ … x_{K−1} spaced by dt,
/// the models linearised along it: Fₖ = ∂f/∂x at xₖ, Hₖ = ∂h/∂x at xₖ, Rₖ = R(xₖ) (on a manifold
/// the derivatives are with respect to the error δ at xₖ ⊞ δ, and the Gramian is K × K). For a
/// process model without input.
template <class Process, class Measurement>
requires detail::gramian_pair<Process, Measurement>
auto observability_gramian(const Process& process, const Measurement& sensor,
                           const std::vector<state_of<Process>>& trajectory,
                           scalar_of<state_of<Process>> dt)
    -> matrix<tangent_dim<Process>, tangent_dim<Process>, scalar_of<state_of<Process>>> {
  if (trajectory.empty())
    throw std::invalid_argument("kf::observability_gramian: the trajectory is empty");
  observability_window<tangent_dim<Process>, scalar_of<state_of<Process>>> window;
  for (std::size_t k = 0; k < trajectory.size(); ++k) {
    if (k > 0) window.propagate(process, trajectory[k - 1], dt);
    window.observe(process, sensor, trajectory[k]);
  }
  return window.gramian();
}

}  // namespace kf
