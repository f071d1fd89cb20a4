// SPDX-License-Identifier: MIT
// The error budget of a filter by linear covariance analysis: how much of the final uncertainty
// of chosen outputs y = C x comes from the initial uncertainty P0, from each block of process
// noise and from each sensor's noise R. It answers "which error source limits the accuracy?"
// without a Monte Carlo, and so which sensor is worth improving.
//
// With the gains K fixed (those of the full filter), the Joseph recursions
//   predict  P ← F P Fᵀ + Σⱼ Qⱼ,     update  P ← A P Aᵀ + K R Kᵀ,  A = I − K H,
// are linear in the sources (P0, each Qⱼ, each sensor's R), so each source's share propagates by
// the same recursion on its own — P0's share starts at P0, the others at zero and each receives
// only its own Qⱼ or K R Kᵀ — and the shares sum to the total exactly (to rounding). The total is
// propagated alongside on its own and gives the optimal gains, so on a linear model it is the
// Kalman filter's P; a gain can also be given, to budget a suboptimal filter.
//
// On a manifold (a model that declares a `tangent`) the budget is over the K-dimensional error,
// as the filters' P is: error_budget<K>, with the models linearised at the stored state x the way
// the EKFs linearise them, F = ∂[f(x ⊞ δ) ⊟ f(x)]/∂δ and H = ∂h(x ⊞ δ)/∂δ at δ = 0. Run along
// an EKF's own trajectory (its prior x at each step), the total is then that EKF's P.
#pragma once

#include <Eigen/Cholesky>
#include <algorithm>
#include <concepts>
#include <cstddef>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "kf/concepts.hpp"
#include "kf/detail/checks.hpp"
#include "kf/detail/cholesky.hpp"
#include "kf/detail/model_access.hpp"
#include "kf/types.hpp"

namespace kf {

namespace detail {
/// The kf models an error budget of K errors linearises: a process model (without or with input)
/// whose error space has K dimensions (its state on a vector space, its tangent on a manifold),
/// and a measurement model on that process's state. A vector-space measurement model may come
/// alone: its state is then the budget's.
template <class M, int K, class Scalar>
concept budget_process = declares_state<M> && tangent_dim<M>
== K&& std::same_as<scalar_of<state_of<M>>, Scalar> && !declares_input<M>;
template <class M, int K, class Scalar>
concept budget_process_with_input = declares_state<M> && tangent_dim<M>
== K&& std::same_as<scalar_of<state_of<M>>, Scalar>&& declares_input<M>;
template <class P, class M, int K, class Scalar>
concept budget_measurement_of = declares_state<P> && tangent_dim<P>
== K&& std::same_as<scalar_of<state_of<P>>, Scalar>&& declares_state<M>&& declares_measurement<M>&&
        std::same_as<state_of<M>, state_of<P>>;
}  // namespace detail

/// A named covariance: one part of P0 or one block of process noise.
template <int N, class Scalar = double>
struct named_covariance {
  std::string name;                 ///< the source's name in the budget
  matrix<N, N, Scalar> covariance;  ///< its covariance, N × N
};

/// The process-noise block G Qⱼ Gᵀ of a noise wⱼ ~ N(0, Qⱼ) of W components entering through G.
template <int N, int W, class Scalar>
matrix<N, N, Scalar> noise_block(const matrix<N, W, Scalar>& G, const matrix<W, W, Scalar>& Qj) {
  matrix<N, N, Scalar> Q = G * Qj * G.transpose();
  detail::symmetrize(Q);
  return Q;
}

/// What a source of the budget is.
enum class budget_source_kind {
  initial,            ///< a part of P0
  process_noise,      ///< a block of Q
  measurement_noise,  ///< a sensor's R
};

/// The budget of outputs y = C x: one row per source with its share C Pₛ Cᵀ of y's covariance.
template <int Y, class Scalar = double>
struct budget_table {
  /// One source's share of the outputs' covariance.
  struct row {
    std::string source;               ///< the source's name
    budget_source_kind kind;          ///< what the source is
    matrix<Y, Y, Scalar> covariance;  ///< C Pₛ Cᵀ
  };
  std::vector<row> rows;       ///< in the order the sources appeared (P0's parts first)
  matrix<Y, Y, Scalar> total;  ///< C P Cᵀ of the separately propagated total

  /// The variance of output `output` due to source `r`.
  Scalar variance(std::size_t r, int output) const { return rows.at(r).covariance(output, output); }

  /// That variance's fraction of the output's total variance.
  Scalar share(std::size_t r, int output) const {
    return variance(r, output) / total(output, output);
  }

  /// Σₛ C Pₛ Cᵀ, which equals `total` to rounding.
  matrix<Y, Y, Scalar> sum() const {
    matrix<Y, Y, Scalar> s = matrix<Y, Y, Scalar>::Zero();
    for (const row& r : rows) s += r.covariance;
    return s;
  }
};

/// Linear covariance analysis of a linear(ised) filter, split by source (see the header comment).
template <int N, class Scalar = double>
class error_budget {
 public:
  using covariance = matrix<N, N, Scalar>;  ///< N × N, the type of P and of every share
  /// The error vector the budget's covariances are over: the state of a vector-space model, the
  /// tangent (N = K) of a model on a manifold.
  using state = vector<N, Scalar>;

  /// One source and its share of the covariance so far.
  struct source {
    std::string name;         ///< a part of P0's, a noise block's or a sensor's name
    budget_source_kind kind;  ///< what the source is
    covariance P;             ///< its share Pₛ of P
  };

  /// Starts from P0 as one source named `name`. Throws std::invalid_argument unless P0 is finite
  /// and symmetric positive definite.
  explicit error_budget(const covariance& P0, std::string name = "P0")
      : error_budget(std::vector<named_covariance<N, Scalar>>{{std::move(name), P0}}) {}

  /// Starts from P0 = Σ parts, each a source: every part symmetric positive semi-definite, their
  /// sum positive definite, names distinct (std::invalid_argument otherwise).
  explicit error_budget(const std::vector<named_covariance<N, Scalar>>& initial) {
    if (initial.empty()) throw std::invalid_argument("kf::error_budget: no initial covariance");
    total_.setZero();
    for (const named_covariance<N, Scalar>& part : initial) {
      check_psd(part.covariance, "kf::error_budget", "initial covariance", part.name);
      for (const source& s : sources_)
        if (s.name == part.name)
          throw std::invalid_argument("kf::error_budget: two initial parts are named '" +
                                      part.name + "'");
      sources_.push_back({part.name, budget_source_kind::initial, part.covariance});
      total_ += part.covariance;
    }
    if (!detail::is_spd(total_))
      throw std::invalid_argument(
          "kf::error_budget: the initial covariance (the sum of its parts) is not positive "
          "definite");
  }

  /// The time update with transition F and process noise Q = Σ noise[j].covariance, each block a
  /// source by name (a name seen before adds to that source). Throws std::invalid_argument if F
  /// is not finite, a block is not symmetric positive semi-definite or its name is a source of
  /// another kind; std::overflow_error if the covariance overflows. Nothing is changed then.
  void predict(const covariance& F, const std::vector<named_covariance<N, Scalar>>& noise) {
    if (!F.allFinite()) throw std::invalid_argument("kf::error_budget::predict: F is not finite");
    for (const named_covariance<N, Scalar>& block : noise) {
      check_psd(block.covariance, "kf::error_budget::predict", "process noise", block.name);
      check_kind(block.name, budget_source_kind::process_noise);
    }
    std::vector<source> next = sources_;
    for (source& s : next) s.P = transform(F, s.P);
    covariance total = transform(F, total_);
    for (const named_covariance<N, Scalar>& block : noise) {
      find_or_add(next, block.name, budget_source_kind::process_noise).P += block.covariance;
      total += block.covariance;
    }
    commit(std::move(next), total, "kf::error_budget::predict");
  }

  /// The time update of a process model without input linearised at x over dt: F = ∂f/∂x (own
  /// or automatic; on a manifold F = ∂[f(x ⊞ δ) ⊟ f(x)]/∂δ at δ = 0, x the stored state) and the
  /// model's whole Q(x, dt) as the source `noise_name`.
  template <class Process>
  requires detail::budget_process<Process, N, Scalar>
  void predict(const Process& model, const state_of<Process>& x, Scalar dt,
               std::string_view noise_name) {
    predict(model, x, dt, {{std::string(noise_name), detail::call_Q(model, x, no_input{}, dt)}});
  }

  /// The same with the process noise given as named blocks (the model's Q split by source, their
  /// sum Q): F from the model, each block a source as in predict(F, noise).
  template <class Process>
  requires detail::budget_process<Process, N, Scalar>
  void predict(const Process& model, const state_of<Process>& x, Scalar dt,
               const std::vector<named_covariance<N, Scalar>>& noise) {
    predict(detail::linearize_f(model, x, no_input{}, dt).F, noise);
  }

  /// The time update of a process model with input u, its whole Q(x, u, dt) as one source.
  template <class Process>
  requires detail::budget_process_with_input<Process, N, Scalar>
  void predict(const Process& model, const state_of<Process>& x, const input_of<Process>& u,
               Scalar dt, std::string_view noise_name) {
    predict(model, x, u, dt, {{std::string(noise_name), detail::call_Q(model, x, u, dt)}});
  }

  /// The same with the process noise given as named blocks.
  template <class Process>
  requires detail::budget_process_with_input<Process, N, Scalar>
  void predict(const Process& model, const state_of<Process>& x, const input_of<Process>& u,
               Scalar dt, const std::vector<named_covariance<N, Scalar>>& noise) {
    predict(detail::linearize_f(model, x, u, dt).F, noise);
  }

  /// The measurement update of `sensor` (H, R) with the optimal gain K = P Hᵀ (H P Hᵀ + R)⁻¹ of
  /// the total P, which it returns. Throws std::invalid_argument if H is not finite, R or the
  /// innovation covariance is not symmetric positive definite, or `sensor` names a source of
  /// another kind; std::overflow_error if the covariance overflows. Nothing is changed then.
  template <int M>
  matrix<N, M, Scalar> update(std::string_view sensor, const matrix<M, N, Scalar>& H,
                              const matrix<M, M, Scalar>& R) {
    check_measurement(sensor, H, R);
    matrix<M, M, Scalar> L = H * total_ * H.transpose() + R;
    detail::symmetrize(L);
    if (!detail::cholesky_in_place(L))
      throw std::invalid_argument("kf::error_budget::update: sensor '" + std::string(sensor) +
                                  "': the innovation covariance H P Hᵀ + R is not positive "
                                  "definite");
    matrix<M, N, Scalar> Kt = H * total_;  // S⁻¹ H P = Kᵀ, by two triangular solves
    detail::forward_substitute(L, Kt);
    detail::back_substitute_transposed(L, Kt);
    const matrix<N, M, Scalar> K = Kt.transpose();
    apply_update(sensor, H, R, K);
    return K;
  }

  /// The measurement update of `sensor` with a given gain K (any gain: the Joseph form gives the
  /// covariance a filter using it actually has). Throws std::invalid_argument as above or if K is
  /// not finite.
  template <int M>
  void update(std::string_view sensor, const matrix<M, N, Scalar>& H, const matrix<M, M, Scalar>& R,
              const matrix<N, M, Scalar>& K) {
    check_measurement(sensor, H, R);
    if (!K.allFinite())
      throw std::invalid_argument("kf::error_budget::update: sensor '" + std::string(sensor) +
                                  "': the gain K is not finite");
    apply_update(sensor, H, R, K);
  }

  /// The optimal-gain update of a kf measurement model on a vector space, linearised at x: H(x)
  /// (own or automatic) and R(x). Returns the gain, a kf::matrix<N, M>. On a manifold the
  /// process model gives ⊞: use update(sensor, process, model, x).
  template <class Measurement>
  requires declares_state<Measurement> && declares_measurement<Measurement>
  auto update(std::string_view sensor, const Measurement& model, const state_of<Measurement>& x) {
    static_assert(std::same_as<state_of<Measurement>, state>,
                  "kf::error_budget::update(sensor, model, x): the measurement model's state is "
                  "not the budget's error vector (a state on a manifold?); pass the process "
                  "model too, update(sensor, process, model, x), so that H = ∂h(x ⊞ δ)/∂δ");
    if constexpr (std::same_as<state_of<Measurement>, state>)  // (no second error after the first)
      return update(sensor, detail::dense_jacobian<N, Scalar>(detail::linearize_h(model, x).H),
                    model.R(x));
  }

  /// The optimal-gain update of a measurement model on the state of `process`, linearised at the
  /// stored state x: H = ∂h(x ⊞ δ)/∂δ at δ = 0 (M × K, the model's own H if it has one of that
  /// shape) with ⊞ the process's, and R(x). On a vector space it equals update(sensor, model, x).
  template <class Process, class Measurement>
  requires detail::budget_measurement_of<Process, Measurement, N, Scalar>
  auto update(std::string_view sensor, const Process& process, const Measurement& model,
              const state_of<Process>& x) {
    return update(sensor,
                  detail::dense_jacobian<N, Scalar>(detail::linearize_h(process, model, x).H),
                  model.R(x));
  }

  /// The total covariance, propagated on its own (the filter's P on a linear model).
  const covariance& total() const noexcept { return total_; }

  /// Σₛ Pₛ, which equals total() to rounding.
  covariance sum_of_sources() const {
    covariance sum = covariance::Zero();
    for (const source& s : sources_) sum += s.P;
    return sum;
  }

  /// Every source, in the order it appeared (P0's parts first).
  const std::vector<source>& sources() const noexcept { return sources_; }

  /// One source's share of the covariance; throws std::out_of_range for an unknown name.
  const covariance& contribution(std::string_view name) const {
    for (const source& s : sources_)
      if (s.name == name) return s.P;
    throw std::out_of_range("kf::error_budget::contribution: no source '" + std::string(name) +
                            "'");
  }

  /// The budget of the outputs y = C x, C a fixed-size Y × N matrix (or expression). Throws
  /// std::invalid_argument if C is not finite.
  template <class DC>
  budget_table<DC::RowsAtCompileTime, Scalar> table(const Eigen::MatrixBase<DC>& C_in) const {
    constexpr int Y = DC::RowsAtCompileTime;
    static_assert(Y > 0 && int{DC::ColsAtCompileTime} == N,
                  "kf::error_budget::table: C must be a fixed-size Y × N matrix");
    const matrix<Y, N, Scalar> C = C_in;
    if (!C.allFinite()) throw std::invalid_argument("kf::error_budget::table: C is not finite");
    budget_table<Y, Scalar> out;
    out.rows.reserve(sources_.size());
    for (const source& s : sources_) out.rows.push_back({s.name, s.kind, transform(C, s.P)});
    out.total = transform(C, total_);
    return out;
  }

 private:
  template <int R, int C>
  static matrix<R, R, Scalar> transform(const matrix<R, C, Scalar>& A,
                                        const matrix<C, C, Scalar>& P) {
    matrix<R, R, Scalar> out = A * P * A.transpose();
    detail::symmetrize(out);
    return out;
  }

  static void check_psd(const covariance& Q, const char* who, const char* what,
                        const std::string& name) {
    covariance L;
    bool psd = Q.allFinite() && detail::plausible_covariance(Q);
    if (psd && !detail::psd_cholesky(Q, L)) {
      // A semi-definite block of low rank (one noise driving a few states through F) can defeat
      // the unpivoted factorisation by rounding alone; the pivoted LDLᵀ decides then.
      const Eigen::LDLT<covariance> ldlt(Q);
      const Scalar tol = Scalar(4 * N) * std::numeric_limits<Scalar>::epsilon() *
                         std::max(Q.diagonal().maxCoeff(), Scalar(0));
      // (Eigen flags any pivot below zero as a numerical issue; rounding-level ones are fine.)
      psd = ldlt.vectorD().allFinite() && (ldlt.vectorD().array() >= -tol).all();
    }
    if (!psd)
      throw std::invalid_argument(std::string(who) + ": " + what + " '" + name +
                                  "' is not finite and symmetric positive semi-definite");
  }

  template <int M>
  void check_measurement(std::string_view sensor, const matrix<M, N, Scalar>& H,
                         const matrix<M, M, Scalar>& R) const {
    const std::string who = "kf::error_budget::update: sensor '" + std::string(sensor) + "': ";
    if (!H.allFinite()) throw std::invalid_argument(who + "H is not finite");
    if (!detail::is_spd(R))
      throw std::invalid_argument(who + "R is not finite and symmetric positive definite");
    check_kind(sensor, budget_source_kind::measurement_noise);
  }

  template <int M>
  void apply_update(std::string_view sensor, const matrix<M, N, Scalar>& H,
                    const matrix<M, M, Scalar>& R, const matrix<N, M, Scalar>& K) {
    const covariance A = covariance::Identity() - K * H;
    const covariance KRKt = transform(K, R);
    std::vector<source> next = sources_;
    for (source& s : next) s.P = transform(A, s.P);
    find_or_add(next, sensor, budget_source_kind::measurement_noise).P += KRKt;
    commit(std::move(next), transform(A, total_) + KRKt, "kf::error_budget::update");
  }

  void check_kind(std::string_view name, budget_source_kind kind) const {
    for (const source& s : sources_)
      if (s.name == name && s.kind != kind)
        throw std::invalid_argument("kf::error_budget: the name '" + std::string(name) +
                                    "' already names a source of another kind");
  }

  // Kinds are checked (check_kind) before anything is computed, so this only finds or appends.
  static source& find_or_add(std::vector<source>& sources, std::string_view name,
                             budget_source_kind kind) {
    for (source& s : sources)
      if (s.name == name) return s;
    sources.push_back({std::string(name), kind, covariance::Zero()});
    return sources.back();
  }

  // Replaces the state only if every share is finite: a step that overflows changes nothing.
  void commit(std::vector<source>&& next, const covariance& total, const char* who) {
    bool finite = total.allFinite();
    for (const source& s : next) finite = finite && s.P.allFinite();
    if (!finite) throw std::overflow_error(std::string(who) + ": the covariance overflows");
    sources_ = std::move(next);
    total_ = total;
  }

  std::vector<source> sources_;
  covariance total_;
};

}  // namespace kf
