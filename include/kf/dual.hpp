// SPDX-License-Identifier: MIT
// kf's forward-mode dual number: a value plus a fixed-size gradient, so that a model written once
// as a template over its scalar yields exact Jacobians (autodiff.hpp) with no heap and no tape.
// Also the Eigen traits that let such numbers live in (and mix with) fixed-size Eigen matrices.
#pragma once

#include <Eigen/Core>
#include <cmath>
#include <compare>
#include <limits>
#include <ostream>
#include <type_traits>

namespace kf {

namespace detail {
/// A plain arithmetic operand of a dual operation; it is converted to the dual's Scalar first, so
/// `2 * x`, `0.5 * x` and `x / 3` work for every scalar (a double times a dual<float, N> too).
template <class A>
concept dual_operand = std::is_arithmetic_v<A>;
}  // namespace detail

// Every dual operation is inlined into the model that uses it: a model is a few dozen of them, and
// a call per operation (GCC otherwise declines to inline Eigen's assignment loops for N ≈ 13)
// costs more than the operation.
#if defined(__GNUC__) || defined(__clang__)
#define KF_DUAL_INLINE [[gnu::always_inline]] inline
#else
#define KF_DUAL_INLINE inline
#endif

/// sin and cos of one angle. Models take both of most angles (a rotation matrix, its derivative),
/// and a compiler may not merge two calls of std::sin on the same argument (it may set errno), so
/// kf::sin_cos computes each once: for doubles and floats, and for duals (one sin and one cos of
/// the value for both derivatives).
template <class T>
struct sin_cos_pair {
  T sin;  ///< the angle's sine
  T cos;  ///< the angle's cosine
};

/// sin and cos of a float, double or long double angle, each computed once.
template <class T>
requires std::is_floating_point_v<T> sin_cos_pair<T> sin_cos(T a) {
  return {std::sin(a), std::cos(a)};
}

/// A forward-mode dual number x = v + Σᵢ gᵢ εᵢ with εᵢ εⱼ = 0: `value()` carries v and `gradient()`
/// the N directional derivatives g. Arithmetic and the math functions below propagate g by the
/// chain rule, so f(x) evaluated on duals seeded with gᵢ = eᵢ gives f and its Jacobian at once.
/// Comparisons look at the value only (the branch a model takes does not depend on derivatives).
///
/// Each operation is evaluated at once (no expression templates), so `auto y = sin(x) * x;` is a
/// plain dual and never dangles.
template <class Scalar, int N>
class dual {
  static_assert(std::is_floating_point_v<Scalar>,
                "kf::dual<Scalar, N>: Scalar must be float, double or long double");
  static_assert(N > 0, "kf::dual<Scalar, N>: N (the number of derivatives) must be fixed and > 0");

 public:
  using scalar_type = Scalar;                         ///< float, double or long double
  using gradient_type = Eigen::Matrix<Scalar, N, 1>;  ///< the N derivatives
  static constexpr int size = N;                      ///< N, the number of derivatives

  /// Zero with zero gradient. Unlike a double, a default dual is initialised: a garbage gradient
  /// would corrupt a Jacobian silently.
  KF_DUAL_INLINE dual() : value_(0) { gradient_.setZero(); }

  /// A constant: implicit, so `T(1)`, `T x = 0.5;` and Eigen's `Scalar(0)` work for T = dual.
  template <detail::dual_operand A>
  KF_DUAL_INLINE dual(A v)  // NOLINT(google-explicit-constructor): a constant is a dual by design
      : value_(static_cast<Scalar>(v)) {
    gradient_.setZero();
  }

  /// A value and its gradient (any fixed N×1 Eigen expression of Scalar).
  template <class Derived>
  dual(Scalar v, const Eigen::MatrixBase<Derived>& g) : value_(v), gradient_(g) {
    static_assert(Derived::RowsAtCompileTime == N && Derived::ColsAtCompileTime == 1,
                  "kf::dual<Scalar, N>(value, gradient): the gradient must be an N×1 vector");
  }

  ///@{

  /// v, the value: read, or written to seed an input.
  const Scalar& value() const noexcept { return value_; }
  Scalar& value() noexcept { return value_; }
  ///@}

  ///@{

  /// g, the N derivatives: read, or written to seed an input (gᵢ = eᵢ for x's component i).
  const gradient_type& gradient() const noexcept { return gradient_; }
  gradient_type& gradient() noexcept { return gradient_; }
  ///@}

  // -------------------------------------------------------------------------------------------
  // The chain rule, the only two ways a gradient is formed: a function of one dual a has
  // gradient f'(a)·a', of two duals a, b has ∂f/∂a·a' + ∂f/∂b·b'. Written as plain loops over the
  // fixed N, which the compiler vectorises and unrolls in place. Public, so that a user can add a
  // function kf lacks: `return D::chain(erf(v), 2/√π·exp(−v²), x);`.

  /// The dual with value v and gradient da·a'.
  KF_DUAL_INLINE static dual chain(Scalar v, Scalar da, const dual& a) {
    dual r(uninitialized{}, v);
    Scalar* g = r.gradient_.data();
    const Scalar* ga = a.gradient_.data();
    for (int i = 0; i < N; ++i) g[i] = da * ga[i];
    return r;
  }
  /// The dual with value v and gradient da·a' + db·b'.
  KF_DUAL_INLINE static dual chain(Scalar v, Scalar da, const dual& a, Scalar db, const dual& b) {
    dual r(uninitialized{}, v);
    Scalar* g = r.gradient_.data();
    const Scalar* ga = a.gradient_.data();
    const Scalar* gb = b.gradient_.data();
    for (int i = 0; i < N; ++i) g[i] = da * ga[i] + db * gb[i];
    return r;
  }

  // -------------------------------------------------------------------------------------------
  /// \name Compound assignment
  ///@{

  /// `x ∘= o` is `x = x ∘ o`, for o a dual or a plain number, through the binary forms (so
  /// `x *= x` is alias-safe).
  KF_DUAL_INLINE dual& operator+=(const dual& o) { return *this = *this + o; }
  KF_DUAL_INLINE dual& operator-=(const dual& o) { return *this = *this - o; }
  KF_DUAL_INLINE dual& operator*=(const dual& o) { return *this = *this * o; }
  KF_DUAL_INLINE dual& operator/=(const dual& o) { return *this = *this / o; }
  template <detail::dual_operand A>
  KF_DUAL_INLINE dual& operator+=(A s) {
    value_ += static_cast<Scalar>(s);
    return *this;
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE dual& operator-=(A s) {
    value_ -= static_cast<Scalar>(s);
    return *this;
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE dual& operator*=(A s) {
    return *this = *this * s;
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE dual& operator/=(A s) {
    return *this = *this / s;
  }
  ///@}

  // -------------------------------------------------------------------------------------------
  /// \name Arithmetic
  /// Hidden friends: found only by ADL on a dual argument, so they never compete with
  /// (or hide) the scalar overloads in unqualified calls on plain numbers inside namespace kf.
  ///@{

  /// The operation on the values, its gradient by the chain rule; a plain-number operand is a
  /// constant (zero gradient), converted to Scalar first.
  KF_DUAL_INLINE friend dual operator+(const dual& a) { return a; }
  KF_DUAL_INLINE friend dual operator-(const dual& a) { return chain(-a.value_, Scalar(-1), a); }

  KF_DUAL_INLINE friend dual operator+(const dual& a, const dual& b) {
    dual r(uninitialized{}, a.value_ + b.value_);
    for (int i = 0; i < N; ++i)
      r.gradient_.data()[i] = a.gradient_.data()[i] + b.gradient_.data()[i];
    return r;
  }
  KF_DUAL_INLINE friend dual operator-(const dual& a, const dual& b) {
    dual r(uninitialized{}, a.value_ - b.value_);
    for (int i = 0; i < N; ++i)
      r.gradient_.data()[i] = a.gradient_.data()[i] - b.gradient_.data()[i];
    return r;
  }
  KF_DUAL_INLINE friend dual operator*(const dual& a, const dual& b) {  // (ab)' = b a' + a b'
    return chain(a.value_ * b.value_, b.value_, a, a.value_, b);
  }
  KF_DUAL_INLINE friend dual operator/(const dual& a,
                                       const dual& b) {  // (a/b)' = (a' − (a/b) b')/b
    const Scalar inv = Scalar(1) / b.value_;
    const Scalar q = a.value_ * inv;
    return chain(q, inv, a, -q * inv, b);
  }

  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual operator+(const dual& a, A s) {
    dual r = a;
    r.value_ += static_cast<Scalar>(s);
    return r;
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual operator+(A s, const dual& a) {
    dual r = a;
    r.value_ = static_cast<Scalar>(s) + a.value_;
    return r;
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual operator-(const dual& a, A s) {
    dual r = a;
    r.value_ -= static_cast<Scalar>(s);
    return r;
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual operator-(A s, const dual& a) {
    return chain(static_cast<Scalar>(s) - a.value_, Scalar(-1), a);
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual operator*(const dual& a, A s) {
    const Scalar t = static_cast<Scalar>(s);
    return chain(a.value_ * t, t, a);
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual operator*(A s, const dual& a) {
    const Scalar t = static_cast<Scalar>(s);
    return chain(t * a.value_, t, a);
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual operator/(const dual& a, A s) {
    const Scalar inv = Scalar(1) / static_cast<Scalar>(s);
    return chain(a.value_ * inv, inv, a);
  }
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual operator/(A s, const dual& b) {  // (s/b)' = −(s/b) b'/b
    const Scalar inv = Scalar(1) / b.value_;
    const Scalar q = static_cast<Scalar>(s) * inv;
    return chain(q, -q * inv, b);
  }
  ///@}

  // -------------------------------------------------------------------------------------------
  /// \name Comparisons
  /// On the value. C++20 rewrites !=, <, <=, >, >= and the reversed (scalar, dual) forms from
  /// these; partial_ordering because a NaN value compares unordered.
  ///@{

  /// Compares the values; the gradients play no part.
  friend bool operator==(const dual& a, const dual& b) { return a.value_ == b.value_; }
  friend std::partial_ordering operator<=>(const dual& a, const dual& b) {
    return a.value_ <=> b.value_;
  }
  template <detail::dual_operand A>
  friend bool operator==(const dual& a, A s) {
    return a.value_ == static_cast<Scalar>(s);
  }
  template <detail::dual_operand A>
  friend std::partial_ordering operator<=>(const dual& a, A s) {
    return a.value_ <=> static_cast<Scalar>(s);
  }
  ///@}

  // -------------------------------------------------------------------------------------------
  /// \name Math functions
  /// Found by ADL (`using std::sin; sin(x)` works for T = double and T = dual). Each is
  /// chain(f(v), f'(v), x).
  ///@{

  /// f(x): the function of the value, with gradient f'(v)·x'.
  KF_DUAL_INLINE friend dual sin(const dual& x) {
    using std::cos, std::sin;
    return chain(sin(x.value_), cos(x.value_), x);
  }
  KF_DUAL_INLINE friend dual cos(const dual& x) {
    using std::cos, std::sin;
    return chain(cos(x.value_), -sin(x.value_), x);
  }
  /// sin(x) and cos(x) from one sine and one cosine of the value.
  KF_DUAL_INLINE friend sin_cos_pair<dual> sin_cos(const dual& x) {
    using std::cos, std::sin;
    const Scalar s = sin(x.value_), c = cos(x.value_);
    return {chain(s, c, x), chain(c, -s, x)};
  }
  KF_DUAL_INLINE friend dual tan(const dual& x) {  // tan' = 1 + tan²
    using std::tan;
    const Scalar t = tan(x.value_);
    return chain(t, Scalar(1) + t * t, x);
  }
  KF_DUAL_INLINE friend dual asin(const dual& x) {  // asin' = 1/√(1 − v²)
    using std::asin, std::sqrt;
    return chain(asin(x.value_), Scalar(1) / sqrt(Scalar(1) - x.value_ * x.value_), x);
  }
  KF_DUAL_INLINE friend dual acos(const dual& x) {  // acos' = −1/√(1 − v²)
    using std::acos, std::sqrt;
    return chain(acos(x.value_), Scalar(-1) / sqrt(Scalar(1) - x.value_ * x.value_), x);
  }
  KF_DUAL_INLINE friend dual atan(const dual& x) {  // atan' = 1/(1 + v²)
    using std::atan;
    return chain(atan(x.value_), Scalar(1) / (Scalar(1) + x.value_ * x.value_), x);
  }
  KF_DUAL_INLINE friend dual sinh(const dual& x) {
    using std::cosh, std::sinh;
    return chain(sinh(x.value_), cosh(x.value_), x);
  }
  KF_DUAL_INLINE friend dual cosh(const dual& x) {
    using std::cosh, std::sinh;
    return chain(cosh(x.value_), sinh(x.value_), x);
  }
  KF_DUAL_INLINE friend dual tanh(const dual& x) {  // tanh' = 1 − tanh²
    using std::tanh;
    const Scalar t = tanh(x.value_);
    return chain(t, Scalar(1) - t * t, x);
  }
  KF_DUAL_INLINE friend dual exp(const dual& x) {
    using std::exp;
    const Scalar e = exp(x.value_);
    return chain(e, e, x);
  }
  KF_DUAL_INLINE friend dual expm1(const dual& x) {  // (eᵛ − 1)' = eᵛ
    using std::exp, std::expm1;
    return chain(expm1(x.value_), exp(x.value_), x);
  }
  KF_DUAL_INLINE friend dual log(const dual& x) {
    using std::log;
    return chain(log(x.value_), Scalar(1) / x.value_, x);
  }
  KF_DUAL_INLINE friend dual log1p(const dual& x) {
    using std::log1p;
    return chain(log1p(x.value_), Scalar(1) / (Scalar(1) + x.value_), x);
  }
  KF_DUAL_INLINE friend dual log10(const dual& x) {  // log₁₀' = 1/(v ln 10)
    using std::log, std::log10;
    return chain(log10(x.value_), Scalar(1) / (x.value_ * log(Scalar(10))), x);
  }
  KF_DUAL_INLINE friend dual sqrt(const dual& x) {  // √' = 1/(2√v)
    using std::sqrt;
    const Scalar s = sqrt(x.value_);
    if (s == Scalar(0)) return vertical_slope(s, x);
    return chain(s, Scalar(0.5) / s, x);
  }
  KF_DUAL_INLINE friend dual cbrt(const dual& x) {  // ∛' = 1/(3∛v²)
    using std::cbrt;
    const Scalar c = cbrt(x.value_);
    if (c == Scalar(0)) return vertical_slope(c, x);
    return chain(c, Scalar(1) / (Scalar(3) * c * c), x);
  }

  /// |x|. At v = 0 the gradient is 0, the minimal-norm subgradient, rather than an arbitrary side.
  KF_DUAL_INLINE friend dual abs(const dual& x) {
    using std::abs;
    const Scalar sign = x.value_ > Scalar(0)   ? Scalar(1)
                        : x.value_ < Scalar(0) ? Scalar(-1)
                                               : Scalar(0);
    return chain(abs(x.value_), sign, x);
  }
  /// abs(x), under its C name.
  KF_DUAL_INLINE friend dual fabs(const dual& x) { return abs(x); }

  /// xᵖ for a constant p: p xᵖ⁻¹ x'. p·pow(v, p − 1) rather than p·xᵖ/v keeps x = 0 finite for
  /// p ≥ 1, and p = 0 gives the constant 1 (not 0·∞).
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual pow(const dual& x, A p) {
    using std::pow;
    const Scalar e = static_cast<Scalar>(p);
    if (e == Scalar(0)) return dual(Scalar(1));
    return chain(pow(x.value_, e), e * pow(x.value_, e - Scalar(1)), x);
  }
  /// xʸ: y xʸ⁻¹ x' + xʸ ln(x) y'. At x = 0 the ln term is dropped: ∂(0ʸ)/∂y = 0 for y > 0.
  KF_DUAL_INLINE friend dual pow(const dual& x, const dual& y) {
    using std::log, std::pow;
    const Scalar r = pow(x.value_, y.value_);
    const Scalar dx =
        y.value_ == Scalar(0) ? Scalar(0) : y.value_ * pow(x.value_, y.value_ - Scalar(1));
    const Scalar dy = x.value_ == Scalar(0) ? Scalar(0) : r * log(x.value_);
    return chain(r, dx, x, dy, y);
  }
  /// bʸ for a constant base: bʸ ln(b) y' (0 for b = 0, the limit from y > 0).
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual pow(A base, const dual& y) {
    using std::log, std::pow;
    const Scalar b = static_cast<Scalar>(base);
    const Scalar r = pow(b, y.value_);
    return chain(r, b == Scalar(0) ? Scalar(0) : r * log(b), y);
  }

  /// atan2(y, x): (x y' − y x') / (x² + y²).
  KF_DUAL_INLINE friend dual atan2(const dual& y, const dual& x) {
    using std::atan2;
    const Scalar inv = Scalar(1) / (x.value_ * x.value_ + y.value_ * y.value_);
    return chain(atan2(y.value_, x.value_), x.value_ * inv, y, -y.value_ * inv, x);
  }
  /// atan2(y, x) for a constant x.
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual atan2(const dual& y, A x_) {
    using std::atan2;
    const Scalar x = static_cast<Scalar>(x_);
    return chain(atan2(y.value_, x), x / (x * x + y.value_ * y.value_), y);
  }
  /// atan2(y, x) for a constant y.
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual atan2(A y_, const dual& x) {
    using std::atan2;
    const Scalar y = static_cast<Scalar>(y_);
    return chain(atan2(y, x.value_), -y / (x.value_ * x.value_ + y * y), x);
  }

  /// hypot(x, y) = √(x² + y²) without overflow: (x x' + y y') / r; gradient 0 at the origin
  /// (the minimal-norm subgradient, as for abs).
  KF_DUAL_INLINE friend dual hypot(const dual& x, const dual& y) {
    using std::hypot;
    const Scalar r = hypot(x.value_, y.value_);
    if (r == Scalar(0)) return dual(r);
    return chain(r, x.value_ / r, x, y.value_ / r, y);
  }
  /// hypot(x, y) for a constant y.
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual hypot(const dual& x, A y_) {
    using std::hypot;
    const Scalar y = static_cast<Scalar>(y_);
    const Scalar r = hypot(x.value_, y);
    if (r == Scalar(0)) return dual(r);
    return chain(r, x.value_ / r, x);
  }
  /// hypot(x, y) for a constant x.
  template <detail::dual_operand A>
  KF_DUAL_INLINE friend dual hypot(A x, const dual& y) {
    return hypot(y, x);
  }
  ///@}

  // -------------------------------------------------------------------------------------------
  // Classification of the whole number: a Jacobian with a NaN entry is as unusable as a NaN
  // value, so these look at the value and every gradient component (isfinite = !isnan && !isinf).

  /// True when the value or a derivative is NaN.
  friend bool isnan(const dual& x) {
    using std::isnan;
    return isnan(x.value_) || x.gradient_.hasNaN();
  }
  /// True when the value or a derivative is ±∞.
  friend bool isinf(const dual& x) {
    using std::isinf;
    return isinf(x.value_) ||
           (x.gradient_.array().abs() == std::numeric_limits<Scalar>::infinity()).any();
  }
  /// True when the value and every derivative are finite.
  friend bool isfinite(const dual& x) {
    using std::isfinite;
    return isfinite(x.value_) && x.gradient_.allFinite();
  }

  /// Prints "v [g₀ g₁ …]" so Eigen can print matrices of duals.
  friend std::ostream& operator<<(std::ostream& os, const dual& x) {
    os << x.value_ << " [";
    for (int i = 0; i < N; ++i) os << (i ? " " : "") << x.gradient_[i];
    return os << ']';
  }

 private:
  struct uninitialized {};
  /// The value only; the gradient is left for the caller to fill (every caller fills all of it).
  KF_DUAL_INLINE dual(uninitialized, Scalar v) : value_(v) {}

  // The slope of √ or ∛ at 0 is vertical: ±∞ along directions that move v, 0 along the ones that
  // do not (a constant argument must stay constant, not become 0·∞ = NaN).
  static dual vertical_slope(Scalar v, const dual& x) {
    constexpr Scalar inf = std::numeric_limits<Scalar>::infinity();
    dual r(uninitialized{}, v);
    for (int i = 0; i < N; ++i) {
      const Scalar gi = x.gradient_[i];
      r.gradient_[i] = gi == Scalar(0) ? Scalar(0) : gi * inf;
    }
    return r;
  }

  Scalar value_;
  gradient_type gradient_;
};

#undef KF_DUAL_INLINE

namespace detail {
template <class T>
struct is_dual : std::false_type {};
template <class Scalar, int N>
struct is_dual<dual<Scalar, N>> : std::true_type {};
}  // namespace detail

/// True for kf::dual<Scalar, N>.
template <class T>
concept dual_number = detail::is_dual<std::remove_cvref_t<T>>::value;

}  // namespace kf

namespace Eigen {

/// Lets Eigen store and compute with duals: Real is the dual itself (so norm() and squaredNorm()
/// keep their derivatives), Literal the underlying scalar (so `2.0 * m` stays a scalar product).
template <class S, int N>
struct NumTraits<kf::dual<S, N>> : GenericNumTraits<kf::dual<S, N>> {
  using Real = kf::dual<S, N>;                     ///< the dual itself (see above)
  using NonInteger = kf::dual<S, N>;               ///< the dual itself: it is not an integer
  using Nested = kf::dual<S, N>;                   ///< expressions hold a dual by value
  using Literal = typename NumTraits<S>::Literal;  ///< S's (see above)
  /// What Eigen asks of a scalar type: a dual is real and signed, needs initialising, and costs
  /// N + 1 scalars' work per operation (a product 2N + 1 multiplies and N adds).
  enum {
    IsComplex = 0,
    IsInteger = 0,
    IsSigned = 1,
    RequireInitialization = 1,
    // A dual operation is one scalar operation on the value and N on the gradient (a product
    // costs two multiplies and an add per component).
    ReadCost = (N + 1) * NumTraits<S>::ReadCost,
    AddCost = (N + 1) * NumTraits<S>::AddCost,
    MulCost = (2 * N + 1) * NumTraits<S>::MulCost + N * NumTraits<S>::AddCost,
  };
  ///@{

  /// S's limit as a constant dual (zero gradient).
  static inline Real epsilon() { return Real(NumTraits<S>::epsilon()); }
  static inline Real dummy_precision() { return Real(NumTraits<S>::dummy_precision()); }
  static inline Real highest() { return Real(NumTraits<S>::highest()); }
  static inline Real lowest() { return Real(NumTraits<S>::lowest()); }
  static inline Real infinity() { return Real(NumTraits<S>::infinity()); }
  static inline Real quiet_NaN() { return Real(NumTraits<S>::quiet_NaN()); }
  ///@}

  ///@{

  /// S's precision: a dual is as precise as its scalar.
  static inline int digits10() { return NumTraits<S>::digits10(); }
  static inline int digits() { return NumTraits<S>::digits(); }
  static inline int max_digits10() { return NumTraits<S>::max_digits10(); }
  ///@}
};

/// dual ∘ S and S ∘ dual are duals: a plain matrix times a dual vector is a dual vector.
template <class S, int N, class BinaryOp>
struct ScalarBinaryOpTraits<kf::dual<S, N>, S, BinaryOp> {
  using ReturnType = kf::dual<S, N>;  ///< the dual
};
/// S ∘ dual is a dual (the mirror of the above).
template <class S, int N, class BinaryOp>
struct ScalarBinaryOpTraits<S, kf::dual<S, N>, BinaryOp> {
  using ReturnType = kf::dual<S, N>;  ///< the dual
};

namespace internal {

/// Products with a dual operand are evaluated coefficient by coefficient. Eigen's blocked
/// GEMM/GEMV kernels for mixed scalars assume complex × real: they convert the scale factor α to
/// the real operand's type, which does not compile for a dual times a double (and would silently
/// drop α's gradient if it did). For the fixed sizes kf uses, the coefficient-based product is
/// also heap-free and as fast. Other product kinds (inner, outer, small) keep Eigen's choice.
template <class Lhs, class Rhs>
requires(
    kf::dual_number<typename traits<typename remove_all<Lhs>::type>::Scalar> ||
    kf::dual_number<
        typename traits<typename remove_all<Rhs>::type>::Scalar>) struct product_type<Lhs, Rhs> {
 private:
  using lhs_traits = traits<typename remove_all<Lhs>::type>;
  using rhs_traits = traits<typename remove_all<Rhs>::type>;
  static constexpr int rows =
      product_size_category<lhs_traits::RowsAtCompileTime, lhs_traits::MaxRowsAtCompileTime>::value;
  static constexpr int cols =
      product_size_category<rhs_traits::ColsAtCompileTime, rhs_traits::MaxColsAtCompileTime>::value;
  static constexpr int depth =
      product_size_category<EIGEN_SIZE_MIN_PREFER_FIXED(lhs_traits::ColsAtCompileTime,
                                                        rhs_traits::RowsAtCompileTime),
                            EIGEN_SIZE_MIN_PREFER_FIXED(lhs_traits::MaxColsAtCompileTime,
                                                        rhs_traits::MaxRowsAtCompileTime)>::value;
  static constexpr int eigen_choice = product_type_selector<rows, cols, depth>::ret;

 public:
  /// CoeffBasedProductMode where Eigen would choose GEMM or GEMV, Eigen's choice otherwise.
  static constexpr int value =
      (eigen_choice == int{GemmProduct} || eigen_choice == int{GemvProduct})
          ? int{CoeffBasedProductMode}
          : eigen_choice;
  static constexpr int ret = value;  ///< the same: Eigen reads both names
};

}  // namespace internal

}  // namespace Eigen
