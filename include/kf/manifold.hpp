// SPDX-License-Identifier: MIT
// States and measurements built from pieces: a vector, an angle that wraps, a unit quaternion.
// A model that derives from kf::manifold<Pieces...> gets `state`, `tangent`, `boxplus` and
// `boxminus` from its pieces; a measurement model that derives from kf::measurement_space<...>
// gets `measurement` and a wrapping `residual`. Then every filter handles the wrap (an EKF's
// correction, a UKF's sigma-point mean across ±π, a smoother's difference) by construction,
// instead of the model writing ⊞ and ⊟ by hand and a filter silently averaging 179° and −179° to
// 0°. The pieces are templates over the scalar, so the EKFs differentiate through them.
//
//   struct planar_robot : kf::manifold<kf::euclidean<2>, kf::angle> {  // [x, y, heading]
//     template <class T> kf::vector<3, T> f(const kf::vector<3, T>& x, const input& u, double dt)
//     const; ...
//   };
//   struct bearing : kf::measurement_space<kf::angle> { ... h, R ... };
//
// Each piece P has `storage` and `dimension` (its numbers stored and its degrees of freedom) and
// static `plus(x, δ)` and `minus(a, b)` over Eigen blocks; docs/writing-a-model.md shows them.
#pragma once

#include <cmath>
#include <numbers>
#include <type_traits>

#include "kf/dual.hpp"
#include "kf/so3.hpp"
#include "kf/types.hpp"

namespace kf {

namespace detail {
/// The plain value of a scalar or of a dual number (a dual's derivatives are not needed to decide
/// how many turns to take off an angle: the wrap is a constant shift, derivative 1).
template <class T>
auto plain_value(const T& x) {
  if constexpr (requires { x.value(); }) {
    return plain_value(x.value());
  } else {
    return x;
  }
}
}  // namespace detail

/// An angle wrapped to [−π, π): a − 2π ⌊(a + π) / 2π⌋, with the number of turns decided on the
/// value, so that a dual keeps its derivative.
template <class T>
T wrap_angle(const T& a) {
  using std::floor;
  constexpr double two_pi = 2 * std::numbers::pi;
  const auto turns = floor((detail::plain_value(a) + std::numbers::pi) / two_pi);
  return a - T(two_pi * turns);
}

/// N components of a vector space: ⊞ is +, ⊟ is −.
template <int N>
struct euclidean {
  static constexpr int storage = N;    ///< the numbers it is stored in
  static constexpr int dimension = N;  ///< its degrees of freedom (its share of the tangent)
  /// x ⊞ d = x + d.
  template <class X, class D>
  static auto plus(const X& x, const D& d) {
    return (x + d).eval();
  }
  /// a ⊟ b = a − b.
  template <class A, class B>
  static auto minus(const A& a, const B& b) {
    return (a - b).eval();
  }
};

/// One angle in radians that wraps: x ⊞ δ = wrap(x + δ), a ⊟ b = wrap(a − b), so that 179° ⊟
/// −179° is −2°, not 358°.
struct angle {
  static constexpr int storage = 1;    ///< the numbers it is stored in: the angle
  static constexpr int dimension = 1;  ///< its degrees of freedom
  /// x ⊞ δ = wrap(x + δ).
  template <class X, class D>
  static auto plus(const X& x, const D& d) {
    using T = typename X::Scalar;
    return vector<1, T>{wrap_angle(T(x[0] + d[0]))};
  }
  /// a ⊟ b = wrap(a − b), in [−π, π).
  template <class A, class B>
  static auto minus(const A& a, const B& b) {
    using T = typename A::Scalar;
    return vector<1, T>{wrap_angle(T(a[0] - b[0]))};
  }
};

/// An attitude as a unit quaternion (w, x, y, z), body to world, with its error a rotation
/// vector in the body frame: q ⊞ δ = q ⊗ exp(δ), a ⊟ b = log(b* ⊗ a) (kf/so3.hpp).
struct unit_quaternion {
  static constexpr int storage = 4;    ///< the numbers it is stored in: w, x, y, z
  static constexpr int dimension = 3;  ///< its degrees of freedom: a rotation vector's
  /// q ⊞ δ = q ⊗ exp(δ).
  template <class X, class D>
  static auto plus(const X& x, const D& d) {
    using T = typename X::Scalar;
    return so3::boxplus(vector<4, T>(x), vector<3, T>(d));
  }
  /// a ⊟ b = log(b* ⊗ a).
  template <class A, class B>
  static auto minus(const A& a, const B& b) {
    using T = typename A::Scalar;
    return so3::boxminus(vector<4, T>(a), vector<4, T>(b));
  }
};

namespace detail {
/// Applies `fn(piece, storage offset, tangent offset)` to every piece in order.
template <class... Pieces, class Fn>
constexpr void for_each_piece(Fn&& fn) {
  int s = 0, t = 0;
  (
      [&] {
        fn(Pieces{}, s, t);
        s += Pieces::storage;
        t += Pieces::dimension;
      }(),
      ...);
}
}  // namespace detail

/// A state made of pieces, stored one after the other: derive a process model from it and it
/// declares `state` (all the pieces' numbers), `tangent` (all their degrees of freedom) and the
/// ⊞, ⊟ that apply each piece's own to its segment. kf::manifold<kf::euclidean<3>> is a plain
/// vector; kf::manifold<kf::unit_quaternion, kf::euclidean<3>> an attitude and a gyro bias.
template <class... Pieces>
struct manifold {
  static constexpr int storage_size = (Pieces::storage + ...);    ///< the pieces' numbers
  static constexpr int tangent_size = (Pieces::dimension + ...);  ///< their degrees of freedom
  using state = vector<storage_size>;                             ///< the model's state
  using tangent = vector<tangent_size>;                           ///< the model's error space

  /// x ⊞ δ, piece by piece.
  template <class T>
  static vector<storage_size, T> boxplus(const vector<storage_size, T>& x,
                                         const vector<tangent_size, T>& d) {
    vector<storage_size, T> y;
    detail::for_each_piece<Pieces...>([&](auto piece, int s, int t) {
      using P = decltype(piece);
      y.template segment<P::storage>(s) =
          P::plus(x.template segment<P::storage>(s), d.template segment<P::dimension>(t));
    });
    return y;
  }

  /// a ⊟ b, piece by piece.
  template <class T>
  static vector<tangent_size, T> boxminus(const vector<storage_size, T>& a,
                                          const vector<storage_size, T>& b) {
    vector<tangent_size, T> d;
    detail::for_each_piece<Pieces...>([&](auto piece, int s, int t) {
      using P = decltype(piece);
      d.template segment<P::dimension>(t) =
          P::minus(a.template segment<P::storage>(s), b.template segment<P::storage>(s));
    });
    return d;
  }
};

/// A measurement made of pieces (each with storage equal to its dimension: vectors and angles):
/// derive a measurement model from it and it declares `measurement` and the `residual` z ⊖ ẑ
/// that wraps the angles, which every filter uses for the innovation and the UKFs for the mean
/// of the predicted measurements.
template <class... Pieces>
struct measurement_space {
  static_assert(((Pieces::storage == Pieces::dimension) && ...),
                "kf::measurement_space: a measurement's pieces are vectors and angles (a piece "
                "stored in more numbers than its dimension, such as kf::unit_quaternion, has no "
                "residual in the measurement's own space)");
  static constexpr int size = (Pieces::storage + ...);  ///< the pieces' numbers
  using measurement = vector<size>;                     ///< the model's measurement

  /// z ⊖ ẑ, piece by piece.
  static measurement residual(const measurement& z, const measurement& zhat) {
    return manifold<Pieces...>::boxminus(z, zhat);
  }
};

}  // namespace kf
