// SPDX-License-Identifier: MIT
// libFuzzer target: the four filters driven by arbitrary bytes (docs/fuzzing.md). The bytes are
// decoded into a small program: which filters (a mask; none means all four), which model, the
// model's parameters, x0, P0, the options (sequential updates, gate, conditioning guard, the
// sr_ukf update form, the merwe_scaled parameters), then up to 64 predicts, updates (absolute or
// near the prediction) and parameter changes. Each double is a special value (±0, ±1, NaN, ±Inf,
// denormals, the extremes), a moderate one or any bit pattern. Every call is checked against
// kf's contract:
//
// - a constructor throws std::invalid_argument, and nothing else, when x0 is not finite, P0 is
//   not symmetric positive definite or an option is out of range, and accepts a clearly valid
//   start (well-scaled diagonal P0, options in range);
// - predict and update never throw; a non-finite or non-positive dt gives
//   status::invalid_time_step, a non-finite input or z status::non_finite_input;
// - on `accepted`: x is finite and P (for the square-root filters their factor S and P = S Sᵀ) is
//   finite and symmetric with a positive diagonal; S is lower-triangular with a non-negative
//   diagonal; an update's innovation and S_y are finite and its NIS is not NaN;
// - on any other status: x and P (the square-root filters: sqrt_P) are bitwise unchanged;
//   `gated` only with a gate, `ill_conditioned` only with a positive min_innovation_rcond.
//
// A violated invariant prints its line and calls __builtin_trap(), which libFuzzer reports as a
// crash with the input; the address and undefined-behaviour sanitizers catch the rest.
// KF_FUZZ_TRACE=1 in the environment prints every call with its status, x and P (the replay of an
// input). The seeds fuzz/corpus/filters_fuzz/finding_* are the inputs of the seven library defects
// this target found (docs/fuzzing.md); every run replays them first.
//
// Two models keep the instantiations few: a linear constant-velocity model (analytic F, one
// template h and one analytic H with a full R) and a damped pendulum with a torque input, a
// wrapped angle (⊞/⊖) and measurements through automatic differentiation (an angle with a
// wrapping residual, the bob's position with a diagonal R, which takes the sequential path).
#include <bit>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <numbers>
#include <optional>
#include <stdexcept>
#include <type_traits>
#include <utility>

#include "kf/ekf.hpp"
#include "kf/sr_ekf.hpp"
#include "kf/sr_ukf.hpp"
#include "kf/ukf.hpp"

namespace {

// ---------------------------------------------------------------------------------------------
// Decoding bytes.

/// Reads the fuzzer's bytes front to back; past the end every read returns zeros.
class byte_source {
 public:
  byte_source(const std::uint8_t* data, std::size_t size) : data_(data), size_(size) {}

  bool empty() const { return pos_ >= size_; }

  std::uint8_t byte() { return pos_ < size_ ? data_[pos_++] : std::uint8_t{0}; }

  std::uint64_t bits64() {
    std::uint64_t v = 0;
    for (int i = 0; i < 8; ++i) v |= std::uint64_t{byte()} << (8 * i);
    return v;
  }

  /// A double: one tag byte picks a special value (zeros, ±1, NaN, ±Inf, denormals, the extremes),
  /// a moderate value (a 16-bit mantissa scaled by 2^-13 ... 2^12) or an arbitrary bit pattern.
  double real() { return real_and_kind().first; }

  /// A double for a scale (a variance, a time step): real(), made positive when it is a moderate
  /// value, so that most programs reach the filters' accepting paths, while the special values and
  /// bit patterns keep their sign (a negative or zero variance stays reachable).
  double magnitude() {
    const auto [v, moderate] = real_and_kind();
    return moderate ? std::abs(v) : v;
  }

 private:
  static constexpr double specials[] = {0.0,
                                        -0.0,
                                        1.0,
                                        -1.0,
                                        0.5,
                                        2.0,
                                        std::numeric_limits<double>::quiet_NaN(),
                                        std::numeric_limits<double>::infinity(),
                                        -std::numeric_limits<double>::infinity(),
                                        std::numeric_limits<double>::denorm_min(),
                                        -std::numeric_limits<double>::denorm_min(),
                                        std::numeric_limits<double>::min(),
                                        std::numeric_limits<double>::max(),
                                        -std::numeric_limits<double>::max(),
                                        std::numeric_limits<double>::epsilon(),
                                        1e-300,
                                        1e300,
                                        1e-154,
                                        1e154,
                                        std::numbers::pi};
  static constexpr unsigned n_specials = sizeof specials / sizeof specials[0];
  static constexpr unsigned first_raw_tag = 232;  ///< tags from here on: 8 raw bytes

  /// The value and whether it is a moderate one.
  std::pair<double, bool> real_and_kind() {
    const unsigned tag = byte();
    if (tag < n_specials) return {specials[tag], false};
    if (tag < first_raw_tag) {
      const unsigned low = byte();
      const unsigned high = byte();
      const auto mantissa = static_cast<std::int16_t>(low | (high << 8));
      const int exponent = static_cast<int>((tag - n_specials) % 26) - 13;
      return {std::ldexp(mantissa / 4096.0, exponent), true};
    }
    return {std::bit_cast<double>(bits64()), false};
  }

  const std::uint8_t* data_;
  std::size_t size_;
  std::size_t pos_ = 0;
};

/// A violated invariant: names the check (its line in this file), then traps, which libFuzzer
/// reports as a crash and saves the input.
void require(bool condition, int line = __builtin_LINE()) {
  if (condition) return;
  std::fprintf(stderr, "filters_fuzz: invariant violated at fuzz/filters_fuzz.cpp:%d\n", line);
  __builtin_trap();
}

/// KF_FUZZ_TRACE set in the environment: every call is printed (the replay of a crash input).
const bool tracing = std::getenv("KF_FUZZ_TRACE") != nullptr;

template <class Derived>
void trace_values(const char* label, const Eigen::MatrixBase<Derived>& A) {
  std::fprintf(stderr, " %s [", label);
  for (Eigen::Index i = 0; i < A.rows(); ++i)
    for (Eigen::Index j = 0; j < A.cols(); ++j)
      std::fprintf(stderr, "%s%.17g", i + j > 0 ? (j == 0 ? "; " : " ") : "", A(i, j));
  std::fprintf(stderr, "]");
}

template <class Filter>
void trace_filter(const Filter& f) {
  trace_values("x", f.x());
  trace_values("P", f.P());
  std::fprintf(stderr, "\n");
}

template <class Derived>
bool all_finite(const Eigen::MatrixBase<Derived>& A) {
  for (Eigen::Index j = 0; j < A.cols(); ++j)
    for (Eigen::Index i = 0; i < A.rows(); ++i)
      if (!std::isfinite(A(i, j))) return false;
  return true;
}

template <class Matrix>
bool bitwise_equal(const Matrix& a, const Matrix& b) {
  return std::memcmp(a.data(), b.data(), sizeof(typename Matrix::Scalar) * a.size()) == 0;
}

// ---------------------------------------------------------------------------------------------
// Models. Their parameters are run-time values from the bytes (a variance may be negative, NaN
// or Inf) and may change between steps.

/// Constant velocity, state [position, velocity], with its own Jacobian F.
struct constant_velocity {
  using state = kf::vector<2>;
  double q = 0.1;

  state f(const state& x, double dt) const { return {x[0] + dt * x[1], x[1]}; }
  kf::matrix<2, 2> F(const state&, double dt) const { return kf::matrix<2, 2>{{1, dt}, {0, 1}}; }
  kf::matrix<2, 2> Q(const state&, double dt) const {
    return q * kf::matrix<2, 2>{{dt * dt * dt / 3, dt * dt / 2}, {dt * dt / 2, dt}};
  }
};

/// A position fix (template h: automatic differentiation).
struct position_fix {
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  double r = 0.25;

  template <class T>
  kf::vector<1, T> h(const kf::vector<2, T>& x) const {
    return kf::vector<1, T>{x[0]};
  }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>{{r}}; }
};

/// Position and velocity with a full R (its own Jacobian H).
struct position_velocity_fix {
  using state = kf::vector<2>;
  using measurement = kf::vector<2>;
  double r_p = 0.25, r_v = 0.04, r_pv = 0.0;

  measurement h(const state& x) const { return x; }
  kf::matrix<2, 2> H(const state&) const { return kf::matrix<2, 2>::Identity(); }
  kf::matrix<2, 2> R(const state&) const { return kf::matrix<2, 2>{{r_p, r_pv}, {r_pv, r_v}}; }
};

/// A damped pendulum driven by a torque, state [angle, rate]; the angle wraps to [-π, π].
struct pendulum {
  using state = kf::vector<2>;
  using input = double;
  double g_over_l = 9.81, damping = 0.1, q = 0.01;

  template <class T>
  kf::vector<2, T> f(const kf::vector<2, T>& x, const input& u, double dt) const {
    using std::sin;
    return {x[0] + dt * x[1], x[1] + dt * (u - g_over_l * sin(x[0]) - damping * x[1])};
  }
  kf::matrix<2, 2> Q(const state&, const input&, double dt) const {
    return q * kf::matrix<2, 2>{{dt * dt * dt / 3, dt * dt / 2}, {dt * dt / 2, dt}};
  }
  state boxplus(const state& x, const state& dx) const {
    return {std::remainder(x[0] + dx[0], 2 * std::numbers::pi), x[1] + dx[1]};
  }
  state boxminus(const state& a, const state& b) const {
    return {std::remainder(a[0] - b[0], 2 * std::numbers::pi), a[1] - b[1]};
  }
};

/// The pendulum's angle, with a residual that wraps.
struct angle_fix {
  using state = kf::vector<2>;
  using measurement = kf::vector<1>;
  double r = 1e-4;

  template <class T>
  kf::vector<1, T> h(const kf::vector<2, T>& x) const {
    return kf::vector<1, T>{x[0]};
  }
  kf::matrix<1, 1> R(const state&) const { return kf::matrix<1, 1>{{r}}; }
  measurement residual(const measurement& z, const measurement& zhat) const {
    return measurement{std::remainder(z[0] - zhat[0], 2 * std::numbers::pi)};
  }
};

/// The bob's position (x, y) on a rod of length l, with a diagonal R.
struct bob_position {
  using state = kf::vector<2>;
  using measurement = kf::vector<2>;
  double length = 1.0, r = 1e-2;

  template <class T>
  kf::vector<2, T> h(const kf::vector<2, T>& x) const {
    using std::cos;
    using std::sin;
    return {length * sin(x[0]), -length * cos(x[0])};
  }
  kf::matrix<2, 2> R(const state&) const { return kf::vector<2>{r, r}.asDiagonal(); }
};

// ---------------------------------------------------------------------------------------------
// The program decoded from the bytes.

struct linear_system {
  using process = constant_velocity;
  process model;
  position_fix first;
  position_velocity_fix second;

  void decode(byte_source& in) {
    model.q = in.magnitude();
    first.r = in.magnitude();
    second.r_p = in.magnitude();
    second.r_v = in.magnitude();
    second.r_pv = (in.byte() & 1) ? in.real() : 0.0;
  }
  void set_parameter(unsigned which, double v) {
    switch (which % 5) {
      case 0:
        model.q = v;
        break;
      case 1:
        first.r = v;
        break;
      case 2:
        second.r_p = v;
        break;
      case 3:
        second.r_v = v;
        break;
      default:
        second.r_pv = v;
        break;
    }
  }
};

struct pendulum_system {
  using process = pendulum;
  process model;
  angle_fix first;
  bob_position second;

  void decode(byte_source& in) {
    model.g_over_l = in.real();
    model.damping = in.real();
    model.q = in.magnitude();
    first.r = in.magnitude();
    second.length = in.real();
    second.r = in.magnitude();
  }
  void set_parameter(unsigned which, double v) {
    switch (which % 6) {
      case 0:
        model.g_over_l = v;
        break;
      case 1:
        model.damping = v;
        break;
      case 2:
        model.q = v;
        break;
      case 3:
        first.r = v;
        break;
      case 4:
        second.length = v;
        break;
      default:
        second.r = v;
        break;
    }
  }
};

/// The start and the options, and whether they are clearly valid (the constructor must accept
/// them) or clearly invalid (it must throw).
struct start {
  kf::vector<2> x0;
  kf::matrix<2, 2> P0;
  kf::filter_options options;
  kf::merwe_scaled scheme;
  kf::sr_update_form form = kf::sr_update_form::joint;
  bool options_valid = true;
  bool scheme_valid = true;
  bool form_valid = true;
  bool clearly_spd = false;
  bool clearly_not_spd = false;

  void decode(byte_source& in) {
    x0 = {in.real(), in.real()};
    const double p00 = in.magnitude(), p11 = in.magnitude();
    const unsigned shape = in.byte();
    double p01 = 0, p10 = 0;
    if (shape & 1) p01 = p10 = in.real();
    if (shape & 2) p10 = in.real();  // possibly not symmetric
    P0 = kf::matrix<2, 2>{{p00, p01}, {p10, p11}};
    // Diagonal with well-scaled positive entries: SPD beyond any doubt. A non-finite entry, a
    // diagonal entry ≤ 0 or a determinant clearly negative: not SPD at all.
    const auto normal_positive = [](double v) { return v > 1e-150 && v < 1e150; };
    clearly_spd = p01 == 0 && p10 == 0 && normal_positive(p00) && normal_positive(p11);
    clearly_not_spd = !all_finite(P0) || !(p00 > 0) || !(p11 > 0) ||
                      (p01 == p10 && std::abs(p01) < 1e150 && p00 < 1e150 && p11 < 1e150 &&
                       p01 * p01 > 2 * p00 * p11);

    const unsigned flags = in.byte();
    options.sequential_updates = (flags & 1) != 0;
    if (flags & 2) options.gate_probability = in.real();
    if (flags & 4) options.min_innovation_rcond = in.real();
    if (flags & 8) form = kf::sr_update_form::downdate;
    if (flags & 64) form = kf::sr_update_form::joseph;
    if (flags & 16) {
      form = static_cast<kf::sr_update_form>(3 + (in.byte() & 7));
      form_valid = false;
    }
    if (flags & 32) scheme = kf::merwe_scaled{in.real(), in.real(), in.real()};
    const double g = options.gate_probability,
                 rc = kf::detail::min_innovation_rcond<double>(options);
    options_valid = (g == 0 || (g > 0 && g < 1)) && (rc >= 0 && rc < 1);
    // In range, and with weights that are finite numbers: α²(N + κ) may underflow (α = 1e-200)
    // or be so small that 1/(α²(N + κ)) overflows.
    const double n_plus_lambda = scheme.alpha * scheme.alpha * (2 + scheme.kappa);
    const double Wm0 = (n_plus_lambda - 2) / n_plus_lambda;
    scheme_valid = scheme.alpha > 0 && scheme.alpha <= 1 && std::isfinite(scheme.beta) &&
                   scheme.beta >= 0 && std::isfinite(scheme.kappa) && 2 + scheme.kappa > 0 &&
                   n_plus_lambda > 0 && std::isfinite(Wm0) && std::isfinite(0.5 / n_plus_lambda) &&
                   std::isfinite(Wm0 + 1 - scheme.alpha * scheme.alpha + scheme.beta);
  }
};

// ---------------------------------------------------------------------------------------------
// The invariants.

template <class Filter>
constexpr bool is_square_root = kf::square_root_filter<Filter>;

/// What a rejected step must leave bitwise unchanged: x and P, or x and the factor S.
template <class Filter>
struct snapshot {
  kf::vector<2> x;
  kf::matrix<2, 2> stored;

  explicit snapshot(const Filter& f) : x(f.x()) {
    if constexpr (is_square_root<Filter>)
      stored = f.sqrt_P();
    else
      stored = f.P();
  }
  bool unchanged(const Filter& f) const {
    if constexpr (is_square_root<Filter>)
      return bitwise_equal(x, f.x()) && bitwise_equal(stored, f.sqrt_P());
    else
      return bitwise_equal(x, f.x()) && bitwise_equal(stored, f.P());
  }
};

/// After an accepted step: x finite, P finite and symmetric with a positive diagonal, and for the
/// square-root filters a finite lower-triangular factor with a positive diagonal.
template <class Filter>
void check_state(const Filter& f) {
  require(all_finite(f.x()));
  const kf::matrix<2, 2> P = f.P();
  require(all_finite(P));
  if constexpr (is_square_root<Filter>) {
    const kf::matrix<2, 2>& S = f.sqrt_P();
    require(all_finite(S));
    require(S(0, 1) == 0.0);
    require(S(0, 0) > 0.0 && S(1, 1) > 0.0);
    // S Sᵀ is symmetric up to the rounding of its two off-diagonal dot products, and its diagonal
    // is positive where S's pivot is, unless the square of the pivot underflows.
    const double tol = 4 * std::numeric_limits<double>::epsilon() *
                       (std::abs(S(1, 0) * S(0, 0)) + std::abs(S(1, 1) * S(0, 1)));
    require(std::abs(P(0, 1) - P(1, 0)) <= tol);
    for (int i = 0; i < 2; ++i) require(P(i, i) >= 0.0 && (S(i, i) < 1e-154 || P(i, i) > 0.0));
  } else {
    require(P(0, 1) == P(1, 0));
    require(P(0, 0) > 0.0 && P(1, 1) > 0.0);
  }
}

/// A rejection names one of kf::status's values, and a reason that the options allow.
void check_rejection_reason(kf::status s, const kf::filter_options& o) {
  require(kf::to_string(s) != "unknown");
  if (s == kf::status::gated) require(o.gate_probability > 0);
  if (s == kf::status::ill_conditioned) require(kf::detail::min_innovation_rcond<double>(o) > 0);
}

template <class Filter, class Input>
void checked_predict(Filter& f, const Input& u, double dt) {
  const snapshot<Filter> before(f);
  kf::predict_result r;
  if constexpr (std::is_same_v<Input, kf::no_input>)
    r = f.predict(dt);
  else
    r = f.predict(u, dt);
  if (tracing) {
    std::fprintf(stderr, "predict dt %.17g", dt);
    if constexpr (std::is_arithmetic_v<Input>) std::fprintf(stderr, " u %.17g", u);
    std::fprintf(stderr, ": %s\n ", kf::to_string(r.status).data());
    trace_filter(f);
  }
  const bool bad_dt = !(std::isfinite(dt) && dt > 0);
  bool bad_u = false;
  if constexpr (std::is_arithmetic_v<Input>) bad_u = !std::isfinite(u);
  if (bad_dt) require(r.status == kf::status::invalid_time_step);
  if (!bad_dt && bad_u) require(r.status == kf::status::non_finite_input);
  if (r.status != kf::status::accepted) {
    check_rejection_reason(r.status, f.options());
    require(before.unchanged(f));
    return;
  }
  check_state(f);
}

template <class Filter, class Measurement>
void checked_update(Filter& f, const Measurement& model,
                    const typename Measurement::measurement& z) {
  const snapshot<Filter> before(f);
  const auto r = f.update(model, z);
  if (tracing) {
    std::fprintf(stderr, "update");
    trace_values("z", z);
    std::fprintf(stderr, ": %s nis %.17g\n ", kf::to_string(r.status).data(), r.nis);
    trace_filter(f);
  }
  if (!all_finite(z)) require(r.status == kf::status::non_finite_input);
  if (r.status != kf::status::accepted) {
    check_rejection_reason(r.status, f.options());
    require(before.unchanged(f));
    return;
  }
  check_state(f);
  require(all_finite(r.innovation));
  require(all_finite(r.innovation_covariance));
  for (int i = 0; i < r.innovation_covariance.rows(); ++i)
    require(r.innovation_covariance(i, i) > 0);
  // The NIS of an accepted update is a number (+Inf when a finite innovation is too large to
  // square), never NaN: NaN is reserved for an S that could not be factored.
  require(r.nis >= 0);
}

// ---------------------------------------------------------------------------------------------
// Running a program on one filter.

template <class System>
auto input_for(byte_source& in) {
  if constexpr (kf::declares_input<typename System::process>)
    return typename System::process::input{in.real()};
  else
    return kf::no_input{};
}

template <class Filter, class System>
void run_steps(Filter& filter, System system, byte_source in) {
  for (int step = 0; step < 64 && !in.empty(); ++step) {
    const unsigned op = in.byte();
    switch (op % 6) {
      case 0:
      case 1: {
        const auto u = input_for<System>(in);
        checked_predict(filter, u, in.magnitude());
        break;
      }
      case 2: {  // the first measurement, absolute
        checked_update(filter, system.first, kf::vector<1>{in.real()});
        break;
      }
      case 3: {  // the first measurement, near the prediction
        const kf::vector<1> zhat = system.first.h(filter.x());
        checked_update(filter, system.first, kf::vector<1>{zhat[0] + in.real()});
        break;
      }
      case 4: {  // the second measurement, absolute (op & 8 clear) or near the prediction
        kf::vector<2> z{in.real(), in.real()};
        if (op & 8) z += system.second.h(filter.x());
        checked_update(filter, system.second, z);
        break;
      }
      default: {  // a model parameter changes; the filter's copy of the process model too
        const unsigned which = in.byte();
        const double v = in.real();
        system.set_parameter(which, v);
        filter.model() = system.model;
        if (tracing) std::fprintf(stderr, "parameter %u = %.17g\n", which, v);
        break;
      }
    }
  }
}

/// Constructs the filter from (model, x0, P0, extra...) and runs the steps. `valid_options`: the
/// options (and, for the unscented filters, the scheme and the update form) are in range.
template <class Filter, class System, class... Extra>
void run_filter(const char* name, const System& system, const start& s, const byte_source& steps,
                bool valid_options, Extra... extra) {
  const bool must_accept = valid_options && all_finite(s.x0) && s.clearly_spd;
  const bool must_reject = !valid_options || !all_finite(s.x0) || s.clearly_not_spd;
  if (tracing) {
    std::fprintf(stderr, "%s", name);
    trace_values("x0", s.x0);
    trace_values("P0", s.P0);
    std::fprintf(stderr, " gate %.17g sequential %d rcond %.17g\n", s.options.gate_probability,
                 s.options.sequential_updates ? 1 : 0,
                 kf::detail::min_innovation_rcond<double>(s.options));
  }
  std::optional<Filter> filter;
  try {
    filter.emplace(system.model, s.x0, s.P0, extra...);
  } catch (const std::invalid_argument& e) {
    if (tracing) std::fprintf(stderr, "  constructor: invalid_argument: %s\n", e.what());
    require(!must_accept);
    return;
  }
  require(!must_reject);
  require(bitwise_equal(filter->x(), s.x0));
  if constexpr (requires { filter->weights(); }) {
    // A scheme that passed validation has finite weights (α = 1e-200 makes α²(N + κ) underflow
    // and must be rejected by the constructor).
    const auto& w = filter->weights();
    require(all_finite(w.Wm) && all_finite(w.Wc) && std::isfinite(w.gamma));
  }
  run_steps(*filter, system, steps);
}

template <class System>
void run_system(byte_source& in, unsigned variants) {
  System system;
  system.decode(in);
  start s;
  s.decode(in);
  using process = typename System::process;
  const byte_source steps = in;  // every filter runs the same steps
  const bool options = s.options_valid;
  const bool unscented = options && s.scheme_valid;
  if (variants & 1) run_filter<kf::ekf<process>>("ekf", system, s, steps, options, s.options);
  if (variants & 2)
    run_filter<kf::ukf<process>>("ukf", system, s, steps, unscented, s.scheme, s.options);
  if (variants & 4) run_filter<kf::sr_ekf<process>>("sr_ekf", system, s, steps, options, s.options);
  if (variants & 8)
    run_filter<kf::sr_ukf<process>>("sr_ukf", system, s, steps, unscented && s.form_valid, s.scheme,
                                    s.options, s.form);
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  byte_source in(data, size);
  const unsigned head = in.byte();
  const unsigned variants = (head & 15) != 0 ? head & 15 : 15;
  if (head & 16)
    run_system<pendulum_system>(in, variants);
  else
    run_system<linear_system>(in, variants);
  return 0;
}
