// SPDX-License-Identifier: MIT
// The compile-time checks every filter runs on its models, one static_assert per missing piece,
// each naming the member, its signature and the alternative (docs/compile-errors.md lists them).
// The filters read their types through `safe_state` so that a model missing `state` produces
// this one message, not a cascade of errors from every member declaration that uses it.
#pragma once

#include <type_traits>

#include "kf/concepts.hpp"
#include "kf/sigma_points.hpp"

namespace kf::detail {

/// The model's state, or a 1-vector stand-in when it has none (the static_assert then reports it).
/// The filters' signatures use these, so that a model missing a declaration fails at the named
/// static_assert instead of at overload resolution ("no matching function for call to update").
template <class M>
struct safe_state_impl {
  using type = vector<1>;
};
template <declares_state M>
struct safe_state_impl<M> {
  using type = typename M::state;
};
template <class M>
using safe_state = typename safe_state_impl<M>::type;

/// The model's error space: its tangent, or its (safe) state.
template <class M>
struct safe_tangent_impl {
  using type = safe_state<M>;
};
template <declares_tangent M>
struct safe_tangent_impl<M> {
  using type = typename M::tangent;
};
template <class M>
using safe_tangent = typename safe_tangent_impl<M>::type;

template <class M>
struct safe_measurement_impl {
  using type = vector<1>;
};
template <declares_measurement M>
struct safe_measurement_impl<M> {
  using type = typename M::measurement;
};
template <class M>
using safe_measurement = typename safe_measurement_impl<M>::type;

/// The model has a member F of some shape (to tell a wrong shape from a missing F).
template <class M>
concept declares_any_F =
    (!declares_input<M> &&
     requires(const M& m, const state_of<M>& x, scalar_of<state_of<M>> dt) { m.F(x, dt); }) ||
    (declares_input<M> && requires(const M& m, const state_of<M>& x, const input_of<M>& u,
                                   scalar_of<state_of<M>> dt) { m.F(x, u, dt); });

/// The measurement model has a member H of some shape.
template <class M>
concept declares_any_H = requires(const M& m, const state_of<M>& x) {
  m.H(x);
};

/// The type of the second parameter of a const member function (or a static one), decayed.
template <class F>
struct second_parameter {
  using type = void;
};
template <class R, class C, class A, class B>
struct second_parameter<R (C::*)(A, B) const> {
  using type = std::remove_cvref_t<B>;
};
template <class R, class A, class B>
struct second_parameter<R (*)(A, B)> {  // a static member (kf::manifold's)
  using type = std::remove_cvref_t<B>;
};

/// `boxplus` takes the correction as the model's tangent, not as another vector that Eigen's
/// unconstrained converting constructor would silently accept (a state-sized δ, say). A plain
/// member's second parameter is read off its pointer, a template's off its double instance;
/// an overload set that neither reveals is given the benefit of the doubt.
template <class M>
constexpr bool boxplus_takes_tangent() {
  if constexpr (requires { &M::boxplus; }) {
    return std::is_same_v<typename second_parameter<decltype(&M::boxplus)>::type, tangent_of<M>>;
  } else if constexpr (requires { &M::template boxplus<scalar_of<state_of<M>>>; }) {
    return std::is_same_v<
        typename second_parameter<decltype(&M::template boxplus<scalar_of<state_of<M>>>)>::type,
        tangent_of<M>>;
  } else {
    return true;
  }
}

/// What every filter needs of its process model: one static_assert per missing piece, each only
/// where the pieces it depends on are there (a mistake is reported once, not again through what
/// follows from it). Returns whether the model passed, so that the filter stops every member that
/// would otherwise fail on the same mistake with errors of its own (docs/compile-errors.md).
template <class Process>
constexpr bool check_process_model() {
  static_assert(declares_state<Process>,
                "kf: the process model needs `using state = kf::vector<N>;` (a fixed-size "
                "kf::vector: state dimensions are compile-time constants)");
  if constexpr (!declares_state<Process>) {
    return false;
  } else {
    static_assert(has_transition<Process>,
                  "kf: the process model needs the transition `state f(const state& x, double dt) "
                  "const` (or `state f(const state& x, const input& u, double dt) const` when it "
                  "declares `using input = ...;`), returning a kf::vector<N> of the state's size");
    static_assert(has_process_noise<Process>,
                  "kf: the process model needs the process noise `kf::matrix<N, N> Q(const state& "
                  "x, double dt) const` (or `Q(x, u, dt)` with an input); "
                  "kf::discretize_van_loan builds it from a continuous model");
    constexpr bool jacobian_fits = !declares_any_F<Process> || has_transition_jacobian<Process>;
    constexpr bool sparsity_fits = !names_F_sparsity<Process> || declares_F_sparsity<Process>;
    static_assert(sparsity_fits,
                  "kf: the process model's `F_sparsity` must be a `static constexpr "
                  "kf::sparsity<K, K> F_sparsity = ...;` with K the size of F (the state's, or the "
                  "tangent's on a manifold): which entries of F may be nonzero (kf/sparsity.hpp)");
    constexpr bool noise_sparsity_fits = !names_Q_sparsity<Process> || declares_Q_sparsity<Process>;
    static_assert(noise_sparsity_fits,
                  "kf: the process model's `Q_sparsity` must be a `static constexpr "
                  "kf::sparsity<K, K> Q_sparsity = ...;` with K the size of Q (the state's, or the "
                  "tangent's on a manifold): which entries of Q may be nonzero (kf/sparsity.hpp)");
    if constexpr (declares_tangent<Process>) {
      constexpr bool manifold_fits =
          (has_manifold_operations<Process> && boxplus_takes_tangent<Process>()) ||
          tangent_dim<Process> == state_dim<Process>;
      static_assert(manifold_fits,
                    "kf: the process model declares `using tangent = kf::vector<K>;` and so needs "
                    "`state boxplus(const state& x, const tangent& d) const` returning the state "
                    "and `tangent boxminus(const state& a, const state& b) const` returning a "
                    "kf::vector<K> (the shapes are checked); kf/so3.hpp has them for a unit "
                    "quaternion");
      static_assert(jacobian_fits,
                    "kf: on a manifold the process model's `F` must return a kf::matrix<K, K> "
                    "with K the tangent's size (the Jacobian of the error, ∂[f(x ⊞ δ) ⊟ f(x)]/∂δ) "
                    "and the state's scalar");
      return has_transition<Process> && has_process_noise<Process> && manifold_fits &&
             jacobian_fits && sparsity_fits && noise_sparsity_fits;
    } else {
      static_assert(jacobian_fits,
                    "kf: the process model's `F` must return a kf::matrix<N, N> with N the state's "
                    "size and the state's scalar (its RowsAtCompileTime and ColsAtCompileTime are "
                    "checked)");
      return has_transition<Process> && has_process_noise<Process> && jacobian_fits &&
             sparsity_fits && noise_sparsity_fits;
    }
  }
}

/// The number of rows of what `h(x)` returns for the model's state, or -1 when it cannot be
/// called so or returns no fixed-size Eigen vector.
template <class M>
constexpr int h_rows() {
  if constexpr (requires(const M& m, const state_of<M>& x) { m.h(x); }) {
    using returned = std::remove_cvref_t<decltype(std::declval<const M&>().h(
        std::declval<const state_of<M>&>()))>;
    if constexpr (requires { returned::RowsAtCompileTime; }) return returned::RowsAtCompileTime;
  }
  return -1;
}

/// h returns the measurement's size: the compilers print both numbers with this one message
/// (g++ as `[with int h_returns = 3; int measurement_has = 2]`, clang++ as `'3 == 2'`).
template <int h_returns, int measurement_has>
constexpr bool h_size_agrees() {
  static_assert(h_returns == measurement_has,
                "kf: the measurement model's `h` returns a kf::vector of another size than its "
                "`measurement` (h_returns and measurement_has are the two sizes)");
  return h_returns == measurement_has;
}

/// T is an Eigen matrix or expression: it has a compile-time shape and a scalar.
template <class T>
concept eigen_shaped = requires {
  T::RowsAtCompileTime;
  T::ColsAtCompileTime;
  typename T::Scalar;
};

/// z has the measurement's size (the compilers print the numbers, as for h_size_agrees; a
/// dynamic size reads -1).
template <int z_rows, int z_cols, int measurement_has>
constexpr bool z_size_agrees() {
  static_assert(z_cols == 1 && z_rows == measurement_has,
                "kf: update(model, z): z is not a vector of the model's `measurement` size "
                "(z_rows by z_cols against measurement_has by 1; a dynamic size reads -1: pass a "
                "fixed-size kf::vector<M>)");
  return z_cols == 1 && z_rows == measurement_has;
}

/// The measurement z given to update is the model's measurement type, or a fixed-size Eigen
/// vector expression of its size and scalar (which update converts).
template <class Z, class Measurement>
constexpr bool check_measurement_argument() {
  using z_type = std::remove_cvref_t<Z>;
  if constexpr (!eigen_shaped<z_type>) {
    static_assert(eigen_shaped<z_type>,
                  "kf: update(model, z): z must be the model's `measurement`, a kf::vector<M> "
                  "(or an Eigen expression of that size)");
    return false;
  } else {
    constexpr int M = dim<safe_measurement<Measurement>>;
    constexpr bool fits = z_type::ColsAtCompileTime == 1 && z_type::RowsAtCompileTime == M;
    if constexpr (!fits) {
      return z_size_agrees<z_type::RowsAtCompileTime, z_type::ColsAtCompileTime, M>();
    } else {
      static_assert(
          std::is_same_v<typename z_type::Scalar, scalar_of<safe_measurement<Measurement>>>,
          "kf: update(model, z): z's scalar is not the measurement's (cast it: "
          "`z.cast<double>()`)");
      return std::is_same_v<typename z_type::Scalar, scalar_of<safe_measurement<Measurement>>>;
    }
  }
}

/// What every filter needs of a measurement model used with a filter over `State` whose error
/// space has K dimensions (K = N unless the process model declares a tangent). Like
/// check_process_model, it reports each mistake once and returns whether the model passed.
template <class Measurement, class State, int K = dim<State>>
constexpr bool check_measurement_model() {
  static_assert(declares_state<Measurement>,
                "kf: the measurement model needs `using state = ...;`, the filter's state type");
  static_assert(declares_measurement<Measurement>,
                "kf: the measurement model needs `using measurement = kf::vector<M>;` "
                "(fixed size)");
  if constexpr (!declares_state<Measurement> || !declares_measurement<Measurement>) {
    return false;
  } else if constexpr (!std::is_same_v<typename Measurement::state, State>) {
    static_assert(std::is_same_v<typename Measurement::state, State>,
                  "kf: the measurement model's `state` is not the filter's state type");
    return false;
  } else {
    constexpr int rows = h_rows<Measurement>();
    constexpr bool size_fits = [] {
      if constexpr (rows == -1) {
        return true;  // no h to measure, or no fixed size: has_observation's message says which
      } else {
        return h_size_agrees<rows, measurement_dim<Measurement>>();
      }
    }();
    static_assert(
        !size_fits || has_observation<Measurement>,
        "kf: the measurement model needs `measurement h(const state& x) const`, returning "
        "a kf::vector<M> of the measurement's size");
    static_assert(has_measurement_noise<Measurement>,
                  "kf: the measurement model needs the noise covariance `kf::matrix<M, M> R(const "
                  "state& x) const`");
    constexpr bool jacobian_fits =
        !declares_any_H<Measurement> || has_observation_jacobian<Measurement, K>;
    if constexpr (K == dim<State>) {
      static_assert(jacobian_fits,
                    "kf: the measurement model's `H` must return a kf::matrix<M, N> (M the "
                    "measurement's size, N the state's) with the state's scalar, or a "
                    "kf::selection<i, ...> of M indices below N");
    } else {
      static_assert(jacobian_fits,
                    "kf: on a manifold the measurement model's `H` must return a kf::matrix<M, K> "
                    "(M the measurement's size, K the process model's tangent size: ∂h(x ⊞ δ)/∂δ) "
                    "with the state's scalar, or a kf::selection<i, ...> of M indices below K");
    }
    return size_fits && has_observation<Measurement> && has_measurement_noise<Measurement> &&
           jacobian_fits;
  }
}

/// What a filter needs of its process model beyond check_process_model: F, analytic or by
/// automatic differentiation, for kf::ekf and kf::sr_ekf (Scheme void); a scheme for this N for
/// kf::ukf and kf::sr_ukf. The messages name the filter and its counterpart.
template <class Process, class Scheme, bool SquareRoot>
constexpr bool check_filter_process() {
  if constexpr (std::is_void_v<Scheme>) {
    constexpr bool ok = !process_model<Process> || linearizable_process_model<Process>;
    if constexpr (declares_tangent<Process>) {
      static_assert(
          ok || has_transition_jacobian<Process> || has_differentiable_manifold_operations<Process>,
          "kf::ekf and kf::sr_ekf: to differentiate a model on a manifold, its `boxplus` "
          "and `boxminus` must be templates over the scalar too (`template <class T> "
          "kf::vector<N, T> boxplus(const kf::vector<N, T>& x, const kf::vector<K, T>& "
          "d) const` and `template <class T> kf::vector<K, T> boxminus(const "
          "kf::vector<N, T>& a, const kf::vector<N, T>& b) const`), or the model gives "
          "the error Jacobian `kf::matrix<K, K> F(...)`");
    }
    if constexpr (!SquareRoot) {
      static_assert(
          ok,
          "kf::ekf: needs the Jacobian `kf::matrix<N, N> F(const state& x, double dt) "
          "const` (or `F(x, u, dt)` with an input), or a template `f` for automatic "
          "differentiation (`template <class T> kf::vector<N, T> f(const kf::vector<N, T>& "
          "x, double dt) const`); kf::ukf needs neither, and kf::with_numeric_jacobians<Model> "
          "adds F by central differences");
    } else {
      static_assert(
          ok,
          "kf::sr_ekf: needs the Jacobian `kf::matrix<N, N> F(const state& x, double dt) "
          "const` (or `F(x, u, dt)` with an input), or a template `f` for automatic "
          "differentiation (`template <class T> kf::vector<N, T> f(const kf::vector<N, T>& "
          "x, double dt) const`); kf::sr_ukf needs neither, and "
          "kf::with_numeric_jacobians<Model> adds F by central differences");
    }
  } else if constexpr (!SquareRoot) {
    static_assert(sigma_point_scheme_for<Scheme, dim<safe_tangent<Process>>>,
                  "kf::ukf: the second template argument must be a sigma-point scheme "
                  "(kf::merwe_scaled, kf::julier or kf::spherical_cubature, or a struct with "
                  "`template <int N> static constexpr int count`, `void validate(int) const` and "
                  "`template <int N, class Scalar> kf::sigma_weights<N, count<N>, Scalar> "
                  "weights() const`)");
  } else {
    static_assert(sigma_point_scheme_for<Scheme, dim<safe_tangent<Process>>>,
                  "kf::sr_ukf: the second template argument must be a sigma-point scheme "
                  "(kf::merwe_scaled, kf::julier or kf::spherical_cubature, or a struct with "
                  "`template <int N> static constexpr int count`, `void validate(int) const` and "
                  "`template <int N, class Scalar> kf::sigma_weights<N, count<N>, Scalar> "
                  "weights() const`)");
  }
  if constexpr (std::is_void_v<Scheme>) {
    return !process_model<Process> || linearizable_process_model<Process>;
  } else if constexpr (sigma_point_scheme_for<Scheme, dim<safe_tangent<Process>>> &&
                       process_model<Process>) {
    // A batched f the filter would silently pass over (a wrong signature) is a mistake to name:
    // the model's author meant the points to be evaluated together.
    constexpr int points = Scheme::template count<dim<safe_tangent<Process>>>;
    constexpr bool batch_fits =
        !names_f_batch<Process, points> || has_batched_transition<Process, points>;
    static_assert(batch_fits,
                  "kf::ukf and kf::sr_ukf: the process model's `f_batch` must be `template <int "
                  "P> kf::matrix<N, P> f_batch(const kf::matrix<N, P>& points, double dt) const` "
                  "(or `f_batch(points, u, dt)` with an input), returning f of every column of "
                  "points; kf::in_lanes (kf/simd.hpp) writes it from a template f");
    return batch_fits;
  } else {
    return sigma_point_scheme_for<Scheme, dim<safe_tangent<Process>>>;
  }
}

/// What kf::ekf and kf::sr_ekf need of a measurement model beyond check_measurement_model: H,
/// analytic or by automatic differentiation (M × K).
template <class Measurement, bool SquareRoot, int K = state_dim<Measurement>>
constexpr bool check_linearizable_measurement() {
  constexpr bool ok = linearizable_measurement_model<Measurement, K>;
  if constexpr (!SquareRoot) {
    static_assert(ok,
                  "kf::ekf::update: the measurement model needs the Jacobian `kf::matrix<M, N> "
                  "H(const state& x) const`, or a template `h` for automatic differentiation "
                  "(`template <class T> kf::vector<M, T> h(const kf::vector<N, T>& x) const`); "
                  "kf::ukf needs neither, and kf::with_numeric_jacobians<Model> adds H");
  } else {
    static_assert(ok,
                  "kf::sr_ekf::update: the measurement model needs the Jacobian `kf::matrix<M, N> "
                  "H(const state& x) const`, or a template `h` for automatic differentiation "
                  "(`template <class T> kf::vector<M, T> h(const kf::vector<N, T>& x) const`); "
                  "kf::sr_ukf needs neither, and kf::with_numeric_jacobians<Model> adds H");
  }
  return ok;
}

}  // namespace kf::detail
