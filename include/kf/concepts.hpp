// SPDX-License-Identifier: MIT
// What a model is, as small named concepts with one requirement each. The filters check them one
// by one with static_assert so that a model missing a piece fails with one message naming the
// member, its signature and the alternative (docs/compile-errors.md). Users can static_assert
// them on their own models too.
//
// Shapes are checked through RowsAtCompileTime/ColsAtCompileTime: Eigen's converting constructors
// are unconstrained, so `std::convertible_to<kf::matrix<2, 2>>` is true of a 3×3 matrix.
#pragma once

#include <concepts>
#include <type_traits>

#include "kf/dual.hpp"
#include "kf/selection.hpp"
#include "kf/sparsity.hpp"
#include "kf/types.hpp"

namespace kf {

/// T is an Eigen matrix type (or expression) of exactly Rows × Cols at compile time.
template <class T, int Rows, int Cols>
concept fixed_shape = requires {
  std::remove_cvref_t<T>::RowsAtCompileTime;
  std::remove_cvref_t<T>::ColsAtCompileTime;
}
&&std::remove_cvref_t<T>::RowsAtCompileTime == Rows&& std::remove_cvref_t<T>::ColsAtCompileTime ==
    Cols;

/// T is an Eigen matrix type of Rows × Cols whose scalar is Scalar.
template <class T, int Rows, int Cols, class Scalar>
concept fixed_shape_of =
    fixed_shape<T, Rows, Cols> && std::same_as<typename std::remove_cvref_t<T>::Scalar, Scalar>;

// ---------------------------------------------------------------------------------------------
// Declarations every model makes.

/// The model declares `using state = kf::vector<N>` (fixed size).
template <class M>
concept declares_state = requires {
  typename M::state;
}
&&fixed_vector<typename M::state>;

/// The model declares `using measurement = kf::vector<M>` (fixed size).
template <class M>
concept declares_measurement = requires {
  typename M::measurement;
}
&&fixed_vector<typename M::measurement>;

/// The process model declares `using input = ...`; then f, F and Q take the input.
template <class M>
concept declares_input = requires {
  typename M::input;
};

/// The model declares `using tangent = kf::vector<K>`: the space its errors live in, when the
/// state is stored in more numbers than it has degrees of freedom (a unit quaternion: storage 4,
/// tangent 3). Then P, Q, F and the gain are K × K (H is M × K), `boxplus(x, δ)` takes δ of size
/// K and `boxminus(a, b)` returns one (docs/writing-a-model.md, "States on manifolds").
template <class M>
concept declares_tangent = requires {
  typename M::tangent;
}
&&fixed_vector<typename M::tangent>;

/// The state type a model declares, `M::state`.
template <class M>
using state_of = typename M::state;
/// The measurement type a measurement model declares, `M::measurement`.
template <class M>
using measurement_of = typename M::measurement;
/// The number of components of a model's state.
template <class M>
inline constexpr int state_dim = dim<typename M::state>;
/// The number of components of a measurement model's measurement.
template <class M>
inline constexpr int measurement_dim = dim<typename M::measurement>;

namespace detail {
template <class M>
struct tangent_of_impl {
  using type = typename M::state;
};
template <declares_tangent M>
struct tangent_of_impl<M> {
  using type = typename M::tangent;
};
}  // namespace detail

/// The error space of a model: its `tangent`, or its state when it declares none.
template <class M>
using tangent_of = typename detail::tangent_of_impl<M>::type;
/// K, the dimension of the error space (of P): the tangent's size, or N.
template <class M>
inline constexpr int tangent_dim = dim<tangent_of<M>>;

namespace detail {
template <class M>
struct input_of_impl {
  using type = no_input;
};
template <declares_input M>
struct input_of_impl<M> {
  using type = typename M::input;
};
}  // namespace detail

/// The input type of a process model: its `input`, or kf::no_input when it declares none.
template <class M>
using input_of = typename detail::input_of_impl<M>::type;

// ---------------------------------------------------------------------------------------------
// Process model pieces.

namespace detail {
template <class M, class X, class Scalar, int N, class ResultScalar>
concept f_callable = (!declares_input<M> &&
                      requires(const M& m, const X& x, Scalar dt) {
                        { m.f(x, dt) } -> fixed_shape_of<N, 1, ResultScalar>;
                      }) ||
                     (declares_input<M> &&
                      requires(const M& m, const X& x, const input_of<M>& u, Scalar dt) {
                        { m.f(x, u, dt) } -> fixed_shape_of<N, 1, ResultScalar>;
                      });
}  // namespace detail

/// `state f(const state& x, double dt) const` (or `f(x, u, dt)` with an input).
template <class M>
concept has_transition =
    declares_state<M> && detail::f_callable<M, state_of<M>, scalar_of<state_of<M>>, state_dim<M>,
                                            scalar_of<state_of<M>>>;

/// The model has a member named f_batch: a function, or a template over the number of points
/// (has_batched_transition checks its signature).
template <class M, int Points>
concept names_f_batch = requires {
  &M::f_batch;
}
|| requires { &M::template f_batch<Points>; };

/// `kf::matrix<N, P> f_batch(const kf::matrix<N, P>& points, double dt) const` (or
/// `f_batch(points, u, dt)` with an input), for P = the filter's number of sigma points, usually a
/// `template <int P>`: f at every column of points at once (column i of the result is f of
/// column i). kf::ukf and kf::sr_ukf then call it instead of f point by point; kf/simd.hpp runs a
/// template f over SIMD lanes this way.
template <class M, int Points>
concept has_batched_transition = declares_state<M> &&
    ((!declares_input<M> &&
      requires(const M& m, const matrix<state_dim<M>, Points, scalar_of<state_of<M>>>& X,
               scalar_of<state_of<M>> dt) {
        { m.f_batch(X, dt) } -> fixed_shape_of<state_dim<M>, Points, scalar_of<state_of<M>>>;
      }) ||
     (declares_input<M> &&
      requires(const M& m, const matrix<state_dim<M>, Points, scalar_of<state_of<M>>>& X,
               const input_of<M>& u, scalar_of<state_of<M>> dt) {
        { m.f_batch(X, u, dt) } -> fixed_shape_of<state_dim<M>, Points, scalar_of<state_of<M>>>;
      }));

/// `kf::matrix<N, N> F(const state& x, double dt) const` (or `F(x, u, dt)`): the analytic Jacobian.
/// On a manifold (a declared tangent) it is K × K, the Jacobian of the error:
/// ∂[f(x ⊞ δ) ⊟ f(x)]/∂δ at δ = 0.
template <class M>
concept has_transition_jacobian = declares_state<M> &&
    ((!declares_input<M> &&
      requires(const M& m, const state_of<M>& x, scalar_of<state_of<M>> dt) {
        { m.F(x, dt) } -> fixed_shape_of<tangent_dim<M>, tangent_dim<M>, scalar_of<state_of<M>>>;
      }) ||
     (declares_input<M> &&
      requires(const M& m, const state_of<M>& x, const input_of<M>& u, scalar_of<state_of<M>> dt) {
        { m.F(x, u, dt) } -> fixed_shape_of<tangent_dim<M>, tangent_dim<M>, scalar_of<state_of<M>>>;
      }));

/// The model has a member named F_sparsity (of any type: declares_F_sparsity checks it).
template <class M>
concept names_F_sparsity = requires {
  M::F_sparsity;
};

/// `static constexpr kf::sparsity<K, K> F_sparsity`: which entries of F may be nonzero, K the
/// error space's dimension (kf/sparsity.hpp). kf::ekf then forms F P Fᵀ from them alone.
template <class M>
concept declares_F_sparsity = declares_state<M> && names_F_sparsity<M> &&
    std::same_as<std::remove_cvref_t<decltype(M::F_sparsity)>,
                 sparsity<tangent_dim<M>, tangent_dim<M>>>;

/// The model has a member named Q_sparsity (of any type: declares_Q_sparsity checks it).
template <class M>
concept names_Q_sparsity = requires {
  M::Q_sparsity;
};

/// `static constexpr kf::sparsity<K, K> Q_sparsity`: which entries of Q may be nonzero
/// (kf/sparsity.hpp). kf::ekf and kf::ukf then test Q's symmetry on those entries alone.
template <class M>
concept declares_Q_sparsity = declares_state<M> && names_Q_sparsity<M> &&
    std::same_as<std::remove_cvref_t<decltype(M::Q_sparsity)>,
                 sparsity<tangent_dim<M>, tangent_dim<M>>>;

/// `kf::transition<N> linearize(const state& x, double dt) const` (or `linearize(x, u, dt)`):
/// f(x), F and Q of one step together, for models whose three share work. Optional: the EKFs
/// call it instead of f, F and Q; it must return exactly what they return.
template <class M>
concept has_joint_linearization = declares_state<M> &&
    ((!declares_input<M> &&
      requires(const M& m, const state_of<M>& x, scalar_of<state_of<M>> dt) {
        {
          m.linearize(x, dt)
          } -> std::same_as<transition<state_dim<M>, scalar_of<state_of<M>>, tangent_dim<M>>>;
      }) ||
     (declares_input<M> &&
      requires(const M& m, const state_of<M>& x, const input_of<M>& u, scalar_of<state_of<M>> dt) {
        {
          m.linearize(x, u, dt)
          } -> std::same_as<transition<state_dim<M>, scalar_of<state_of<M>>, tangent_dim<M>>>;
      }));

/// The dual number that carries one derivative per tangent direction.
template <class M>
using tangent_dual = dual<scalar_of<state_of<M>>, tangent_dim<M>>;

/// On a manifold, ⊞ and ⊟ are templates over the scalar too, so that automatic differentiation
/// can form F = ∂[f(x ⊞ δ) ⊟ f(x)]/∂δ and H = ∂h(x ⊞ δ)/∂δ with δ of size K:
/// `template <class T> kf::vector<N, T> boxplus(const kf::vector<N, T>&, const kf::vector<K, T>&)`
/// and `template <class T> kf::vector<K, T> boxminus(const kf::vector<N, T>&, const
/// kf::vector<N, T>&)`.
template <class M>
concept has_differentiable_manifold_operations = declares_tangent<M> && declares_state<M> &&
    requires(const M& m, const vector<state_dim<M>, tangent_dual<M>>& x,
             const vector<tangent_dim<M>, tangent_dual<M>>& d) {
  { m.boxplus(x, d) } -> fixed_shape_of<state_dim<M>, 1, tangent_dual<M>>;
  { m.boxminus(x, x) } -> fixed_shape_of<tangent_dim<M>, 1, tangent_dual<M>>;
};

/// The process model's `f` is a template over the scalar, so its Jacobian comes by forward-mode
/// automatic differentiation: `template <class T> kf::vector<N, T> f(const kf::vector<N, T>&,
/// double)`. On a manifold the duals carry K derivatives and ⊞, ⊟ must be templates as well.
template <class M>
concept has_differentiable_transition = declares_state<M> &&
    detail::f_callable<M, vector<state_dim<M>, tangent_dual<M>>, scalar_of<state_of<M>>,
                       state_dim<M>, tangent_dual<M>> &&
    (!declares_tangent<M> || has_differentiable_manifold_operations<M>);

/// `kf::matrix<N, N> Q(const state& x, double dt) const` (or `Q(x, u, dt)`): the discrete process
/// noise covariance added over dt (K × K on a manifold: the noise of the error).
template <class M>
concept has_process_noise = declares_state<M> &&
    ((!declares_input<M> &&
      requires(const M& m, const state_of<M>& x, scalar_of<state_of<M>> dt) {
        { m.Q(x, dt) } -> fixed_shape_of<tangent_dim<M>, tangent_dim<M>, scalar_of<state_of<M>>>;
      }) ||
     (declares_input<M> &&
      requires(const M& m, const state_of<M>& x, const input_of<M>& u, scalar_of<state_of<M>> dt) {
        { m.Q(x, u, dt) } -> fixed_shape_of<tangent_dim<M>, tangent_dim<M>, scalar_of<state_of<M>>>;
      }));

/// `state boxplus(const state& x, const tangent& dx) const` and
/// `tangent boxminus(const state& a, const state& b) const`: x ⊞ dx and a ⊟ b for states that are
/// not plain vectors (angles that wrap, attitudes). The tangent is the state itself unless the
/// model declares one. Without them ⊞ is + and ⊟ is −.
template <class M>
concept has_manifold_operations = declares_state<M> &&
    requires(const M& m, const state_of<M>& x, const tangent_of<M>& dx) {
  { m.boxplus(x, dx) } -> fixed_shape_of<state_dim<M>, 1, scalar_of<state_of<M>>>;
  { m.boxminus(x, x) } -> fixed_shape_of<tangent_dim<M>, 1, scalar_of<state_of<M>>>;
};

/// Everything a UKF needs of a process model.
template <class M>
concept process_model = has_transition<M> && has_process_noise<M>;

/// Everything an EKF needs of a process model: also a Jacobian, analytic or by AD.
template <class M>
concept linearizable_process_model = process_model<M> &&
    (has_transition_jacobian<M> || has_differentiable_transition<M>);

// ---------------------------------------------------------------------------------------------
// Measurement model pieces.

/// `measurement h(const state& x) const`: the predicted measurement.
template <class M>
concept has_observation = declares_state<M> && declares_measurement<M> &&
    requires(const M& m, const state_of<M>& x) {
  { m.h(x) } -> fixed_shape_of<measurement_dim<M>, 1, scalar_of<state_of<M>>>;
};

/// `kf::selection<i, ...> H(const state& x) const`: h selects components of the state (or of the
/// filter's error, on a manifold), M indices below K.
template <class M, int K = state_dim<M>>
concept has_selection_jacobian = declares_state<M> && declares_measurement<M> &&
    requires(const M& m, const state_of<M>& x) {
  { m.H(x) } -> selection_of<measurement_dim<M>, K>;
};

/// `kf::matrix<M, N> H(const state& x) const`: the analytic Jacobian of h, or a selection. K is
/// the dimension of the filter's error space (its process model's tangent): on a manifold H is
/// M × K, ∂h(x ⊞ δ)/∂δ at δ = 0.
template <class M, int K = state_dim<M>>
concept has_observation_jacobian = has_selection_jacobian<M, K> ||
    (declares_state<M>&& declares_measurement<M>&& requires(const M& m, const state_of<M>& x) {
      { m.H(x) } -> fixed_shape_of<measurement_dim<M>, K, scalar_of<state_of<M>>>;
    });

/// h is a template over the scalar, so H comes by automatic differentiation (with duals of K
/// derivatives, K the filter's error dimension).
template <class M, int K = state_dim<M>>
concept has_differentiable_observation = declares_state<M> && declares_measurement<M> &&
    requires(const M& m, const vector<state_dim<M>, dual<scalar_of<state_of<M>>, K>>& x) {
  { m.h(x) } -> fixed_shape_of<measurement_dim<M>, 1, dual<scalar_of<state_of<M>>, K>>;
};

/// `kf::matrix<M, M> R(const state& x) const`: the measurement noise covariance.
template <class M>
concept has_measurement_noise = declares_state<M> && declares_measurement<M> &&
    requires(const M& m, const state_of<M>& x) {
  { m.R(x) } -> fixed_shape_of<measurement_dim<M>, measurement_dim<M>, scalar_of<state_of<M>>>;
};

/// `measurement residual(const measurement& z, const measurement& zhat) const`: z ⊖ ẑ, for
/// measurements that wrap (angles). Without it the residual is z − ẑ.
template <class M>
concept has_residual = declares_measurement<M> && requires(const M& m, const measurement_of<M>& z) {
  { m.residual(z, z) } -> fixed_shape<measurement_dim<M>, 1>;
};

/// Everything a UKF needs of a measurement model.
template <class M>
concept measurement_model = has_observation<M> && has_measurement_noise<M>;

/// Everything an EKF needs of a measurement model: also a Jacobian, analytic or by AD (M × K).
template <class M, int K = state_dim<M>>
concept linearizable_measurement_model = measurement_model<M> &&
    (has_observation_jacobian<M, K> || has_differentiable_observation<M, K>);

// ---------------------------------------------------------------------------------------------
// Filters.

/// How a filter keeps its covariance.
enum class covariance_storage {
  covariance,             ///< P itself (kf::ekf)
  covariance_and_factor,  ///< P and its lower Cholesky factor L, kept in step (kf::ukf: its sigma
                          ///< points need L, and factoring each new P is also its definiteness
                          ///< check)
  factor,                 ///< only the lower-triangular S with P = S Sᵀ (kf::sr_ekf, kf::sr_ukf)
};

/// What kf knows of a filter type, declared once beside each filter: `process_type`, `name` (for
/// messages), `storage` (a kf::covariance_storage), `square_root` (storage is the factor S) and
/// `scheme_type` (its sigma-point scheme, or void for the linearising filters). The smoothers,
/// kf::guarded_filter, kf::forward_pass and the tests read it instead of guessing from members.
/// A type that is not a kf filter has an empty one.
template <class Filter>
struct filter_traits {};

namespace detail {
/// P from what a filter stores: P itself, or S Sᵀ formed from the factor.
template <bool SquareRoot, class Covariance>
decltype(auto) covariance_from(const Covariance& stored) {
  if constexpr (SquareRoot) {
    return Covariance(stored * stored.transpose());
  } else {
    return (stored);
  }
}
}  // namespace detail

/// A kf filter: kf::ekf, kf::ukf, kf::sr_ekf or kf::sr_ukf (or a filter of one's own that
/// specialises kf::filter_traits and has their public shape).
template <class F>
concept filter_like = requires {
  typename filter_traits<F>::process_type;
  { filter_traits<F>::square_root } -> std::convertible_to<bool>;
  typename filter_traits<F>::scheme_type;
}
&&requires(const F& f) {
  typename F::state;
  typename F::covariance;
  typename F::input;
  f.x();
  f.model();
};

/// A square-root filter (kf::sr_ekf, kf::sr_ukf): it carries S with P = S Sᵀ as `sqrt_P()`.
template <class F>
concept square_root_filter = filter_like<F> && filter_traits<F>::square_root;

/// An unscented filter (kf::ukf, kf::sr_ukf): it has a sigma-point scheme and its weights.
template <class F>
concept unscented_filter =
    filter_like<F> && !std::is_void_v<typename filter_traits<F>::scheme_type>;

}  // namespace kf
