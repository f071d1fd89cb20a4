// SPDX-License-Identifier: MIT
// The bad-input matrix of docs/robustness.md: every kind of bad input, bad model output and
// numerical breakdown, against each filter, in double and in float. Each case gets a typed status
// or, at construction, std::invalid_argument; whatever is not accepted leaves x and P bitwise
// unchanged. The outcomes are rendered as the page's tables and compared with them, so the page
// is the specification and the tests (filters_robustness_test.cpp for double,
// filters_robustness_float.cpp for float) prove it.
#pragma once

#include <cmath>
#include <fstream>
#include <iterator>
#include <kf/kf.hpp>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <type_traits>
#include <utility>

#include "support/filter_variants.hpp"

namespace kf::testing {

/// What a faulty model does wrong; `none` is a correct model.
enum class fault {
  none,
  f_nan,           ///< f returns NaN
  f_overflow,      ///< f scales the state so much that F P Fᵀ overflows
  collapse,        ///< f maps every state to the origin and Q = 0: P⁻ = 0
  Q_nan,           ///< Q holds a NaN
  Q_asymmetric,    ///< Q₀₁ ≠ Q₁₀
  Q_indefinite,    ///< Q symmetric with a negative eigenvalue
  h_nan,           ///< h returns NaN
  R_nan,           ///< R holds a NaN
  R_asymmetric,    ///< R₀₁ ≠ R₁₀
  R_indefinite,    ///< R symmetric with a negative eigenvalue
  R_zero,          ///< R = 0
  R_near_perfect,  ///< R = 1e-30 I next to P ≈ I: the posterior variance is 1e-30 of the prior
  f_throws,        ///< f throws model_error (so do Q, h and R below)
  Q_throws,
  h_throws,
  R_throws,
};

/// The numbers of the rows that depend on the scalar: each is the same event in double and in
/// float (an overflow, a variance beyond the scalar's resolution, weights that overflow).
template <class S>
struct bad_input_numbers;
template <>
struct bad_input_numbers<double> {
  static constexpr double overflow_gain = 1e200;  ///< finite itself, its square overflows
  static constexpr double huge_variance = 1e300;  ///< 1e300 next to 1: beyond any resolution
  static constexpr double tiny_alpha = 1e-200;    ///< merwe_scaled's 1/α² overflows
  static constexpr const char* name = "double";
};
template <>
struct bad_input_numbers<float> {
  static constexpr float overflow_gain = 1e30f;  ///< float's max is 3.4e38
  static constexpr float huge_variance = 1e30f;
  static constexpr float tiny_alpha = 1e-30f;
  static constexpr const char* name = "float";
};

/// What a model that fails by throwing throws.
struct model_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// Constant velocity driven by an acceleration input u, with a fault switched on at run time (one
/// model type per scalar, so each filter is instantiated once). f is a template: the EKFs
/// differentiate it.
template <class S>
struct faulty_process {
  using state = kf::vector<2, S>;
  using input = S;
  fault kind = fault::none;

  template <class T>
  kf::vector<2, T> f(const kf::vector<2, T>& x, const input& u, S dt) const {
    const S nan = std::numeric_limits<S>::quiet_NaN();
    const S gain = bad_input_numbers<S>::overflow_gain;
    if (kind == fault::f_nan) return {x[0] * nan, x[1]};
    if (kind == fault::f_overflow) return {gain * x[0], gain * x[1]};
    if (kind == fault::collapse) return {S(0) * x[0], S(0) * x[1]};
    if (kind == fault::f_throws) throw model_error("f");
    return {x[0] + dt * x[1] + S(0.5) * dt * dt * u, x[1] + dt * u};
  }
  kf::matrix<2, 2, S> Q(const state&, const input&, S dt) const {
    const S q = S(0.1);
    kf::matrix<2, 2, S> Q =
        q * kf::matrix<2, 2, S>{{dt * dt * dt / 3, dt * dt / 2}, {dt * dt / 2, dt}};
    if (kind == fault::collapse) Q.setZero();
    if (kind == fault::Q_nan) Q(1, 1) = std::numeric_limits<S>::quiet_NaN();
    if (kind == fault::Q_asymmetric) Q(0, 1) += S(0.5) * dt;
    if (kind == fault::Q_indefinite) Q = kf::matrix<2, 2, S>{{1, 2}, {2, 1}};
    if (kind == fault::Q_throws) throw model_error("Q");
    return Q;
  }
};

/// Position and velocity measured directly, with a fault switched on at run time.
template <class S>
struct faulty_fix {
  using state = kf::vector<2, S>;
  using measurement = kf::vector<2, S>;
  fault kind = fault::none;

  template <class T>
  kf::vector<2, T> h(const kf::vector<2, T>& x) const {
    if (kind == fault::h_nan) return {x[0] * std::numeric_limits<S>::quiet_NaN(), x[1]};
    if (kind == fault::h_throws) throw model_error("h");
    return x;
  }
  kf::matrix<2, 2, S> R(const state&) const {
    kf::matrix<2, 2, S> R{{S(0.25), 0}, {0, S(0.04)}};
    if (kind == fault::R_nan) R(0, 0) = std::numeric_limits<S>::quiet_NaN();
    if (kind == fault::R_asymmetric) R(0, 1) = S(0.05);
    if (kind == fault::R_indefinite) R = kf::matrix<2, 2, S>{{1, 2}, {2, 1}};
    if (kind == fault::R_zero) R.setZero();
    if (kind == fault::R_near_perfect) R = S(1e-30) * kf::matrix<2, 2, S>::Identity();
    if (kind == fault::R_throws) throw model_error("R");
    return R;
  }
};

/// The filter of a column, from (model, x0, P0, options): kf::sr_ukf in the column's update form.
template <class Filter, class S = typename Filter::scalar>
Filter make_filter(const kf::vector<2, S>& x0, const kf::matrix<2, 2, S>& P0,
                   const kf::filter_options& options = {}, bool downdate_form = false) {
  if constexpr (std::is_same_v<Filter, kf::sr_ukf<faulty_process<S>>>)
    return Filter(faulty_process<S>{}, x0, P0, options,
                  downdate_form ? kf::sr_update_form::downdate : kf::sr_update_form::joint);
  else
    return Filter(faulty_process<S>{}, x0, P0, options);
}

/// x and P (for the square-root filters, their factor) before a step.
template <class Filter>
struct before_step {
  using S = typename Filter::scalar;
  kf::vector<2, S> x;
  kf::matrix<2, 2, S> P;
  explicit before_step(const Filter& f) : x(f.x()), P(covariance_storage(f)) {}
  static kf::matrix<2, 2, S> covariance_storage(const Filter& f) {
    if constexpr (requires { f.sqrt_P(); })
      return f.sqrt_P();
    else
      return f.P();
  }
  bool unchanged(const Filter& f) const {
    return bitwise_equal(f.x(), x) && bitwise_equal(covariance_storage(f), P);
  }
};

/// The table's rows: a label (the first column of docs/robustness.md; its float form where a
/// number differs) and what it does.
enum class row_kind { construct, predict, update };
/// Rows whose check needs to know which they are.
enum class row_tag { plain, huge_z, huge_P0, gated };
/// The value of a row, in the scalar of the table: a number, or one of the scalar's limits.
enum class row_value { number, nan, plus_inf, minus_inf, minus_max };
struct bad_input_row {
  const char* label;
  const char* float_label;  ///< nullptr: the same as label
  row_kind kind;
  fault model_fault = fault::none;
  row_value value_kind = row_value::number;
  double value = 0.0;  ///< dt, or z₀, by kind
  row_value second_kind = row_value::number;
  double second = 0.0;  ///< u for a predict
  row_tag tag = row_tag::plain;
};

inline const bad_input_row bad_input_rows[] = {
    {"x0 holds an Inf", nullptr, row_kind::construct},
    {"P0 not symmetric", nullptr, row_kind::construct},
    {"P0 symmetric, indefinite", nullptr, row_kind::construct},
    {"P0 holds a NaN", nullptr, row_kind::construct},
    {"an option out of range (gate_probability = 1.5)", nullptr, row_kind::construct},
    {"a sigma-point scheme whose weights overflow (merwe_scaled α = 1e-200)",
     "a sigma-point scheme whose weights overflow (merwe_scaled α = 1e-30)", row_kind::construct},
    {"dt = NaN", nullptr, row_kind::predict, fault::none, row_value::nan},
    {"dt = +Inf", nullptr, row_kind::predict, fault::none, row_value::plus_inf},
    {"dt = 0", nullptr, row_kind::predict, fault::none, row_value::number, 0.0},
    {"dt < 0", nullptr, row_kind::predict, fault::none, row_value::number, -0.1},
    {"u = NaN", nullptr, row_kind::predict, fault::none, row_value::number, 0.1, row_value::nan},
    {"u = −Inf", nullptr, row_kind::predict, fault::none, row_value::number, 0.1,
     row_value::minus_inf},
    {"f returns NaN", nullptr, row_kind::predict, fault::f_nan, row_value::number, 0.1},
    {"f overflows P⁻ (F = 1e200 I)", "f overflows P⁻ (F = 1e30 I)", row_kind::predict,
     fault::f_overflow, row_value::number, 0.1},
    {"f collapses every point, Q = 0 (P⁻ = 0: no factor)", nullptr, row_kind::predict,
     fault::collapse, row_value::number, 0.1},
    {"Q holds a NaN", nullptr, row_kind::predict, fault::Q_nan, row_value::number, 0.1},
    {"Q not symmetric", nullptr, row_kind::predict, fault::Q_asymmetric, row_value::number, 0.1},
    {"Q symmetric, indefinite", nullptr, row_kind::predict, fault::Q_indefinite, row_value::number,
     0.1},
    {"z holds a NaN", nullptr, row_kind::update, fault::none, row_value::nan},
    {"z holds an Inf", nullptr, row_kind::update, fault::none, row_value::plus_inf},
    {"z = −DBL_MAX (the NIS overflows: +Inf)", "z = −FLT_MAX (the NIS overflows: +Inf)",
     row_kind::update, fault::none, row_value::minus_max, 0.0, row_value::number, 0.0,
     row_tag::huge_z},
    {"h returns NaN", nullptr, row_kind::update, fault::h_nan},
    {"R holds a NaN", nullptr, row_kind::update, fault::R_nan},
    {"R not symmetric", nullptr, row_kind::update, fault::R_asymmetric},
    {"R symmetric, indefinite", nullptr, row_kind::update, fault::R_indefinite},
    {"R = 0", nullptr, row_kind::update, fault::R_zero},
    {"R = 1e-30 I next to P ≈ I (a downdate to 1e-30)", nullptr, row_kind::update,
     fault::R_near_perfect, row_value::number, 0.3},
    {"P0 = diag(1e300, 1), then a fix (R = 0.25)", "P0 = diag(1e30, 1), then a fix (R = 0.25)",
     row_kind::update, fault::none, row_value::number, 0.3, row_value::number, 0.0,
     row_tag::huge_P0},
    {"a 50σ outlier with the gate at 0.999", nullptr, row_kind::update, fault::none,
     row_value::number, 50.0, row_value::number, 0.0, row_tag::gated},
};
inline constexpr int row_count = static_cast<int>(std::size(bad_input_rows));

/// A row's label in the table of scalar S.
template <class S>
std::string row_label(const bad_input_row& row) {
  return std::is_same_v<S, float> && row.float_label ? row.float_label : row.label;
}

/// A row's value in scalar S.
template <class S>
S row_number(row_value kind, double number) {
  switch (kind) {
    case row_value::nan:
      return std::numeric_limits<S>::quiet_NaN();
    case row_value::plus_inf:
      return std::numeric_limits<S>::infinity();
    case row_value::minus_inf:
      return -std::numeric_limits<S>::infinity();
    case row_value::minus_max:
      return -std::numeric_limits<S>::max();
    case row_value::number:
      break;
  }
  return static_cast<S>(number);
}

/// The outcome of one row for one filter: a status name, `invalid_argument`, or `—` (does not
/// apply). A rejected step is checked to have left the filter bitwise unchanged, and an accepted
/// one to have the right answer where the row has one.
template <class Filter>
std::string run_row(int index, bool downdate_form) {
  using S = typename Filter::scalar;
  using numbers = bad_input_numbers<S>;
  using vec = kf::vector<2, S>;
  using mat = kf::matrix<2, 2, S>;
  const S inf = std::numeric_limits<S>::infinity();
  const S nan = std::numeric_limits<S>::quiet_NaN();
  const bad_input_row& row = bad_input_rows[index];
  CAPTURE(row.label);
  const vec x0{1, 2};
  const mat P0{{2, S(0.3)}, {S(0.3), 1}};
  if (row.kind == row_kind::construct) {
    const auto throws = [](auto&& construct) -> std::string {
      try {
        construct();
      } catch (const std::invalid_argument&) {
        return "invalid_argument";
      }
      return "constructed";
    };
    switch (index) {
      case 0:
        return throws([&] { make_filter<Filter>(vec{1, inf}, P0, {}, downdate_form); });
      case 1:
        return throws([&] {
          make_filter<Filter>(x0, mat{{1, S(0.5)}, {S(0.1), 1}}, {}, downdate_form);
        });
      case 2:
        return throws([&] { make_filter<Filter>(x0, mat{{1, 2}, {2, 1}}, {}, downdate_form); });
      case 3:
        return throws([&] { make_filter<Filter>(x0, mat{{1, 0}, {0, nan}}, {}, downdate_form); });
      case 4:
        return throws([&] {
          make_filter<Filter>(x0, P0, kf::filter_options{.gate_probability = 1.5}, downdate_form);
        });
      default:
        if constexpr (requires { typename Filter::scheme_type; })
          return throws([&] {
            Filter(faulty_process<S>{}, x0, P0,
                   kf::merwe_scaled{static_cast<double>(numbers::tiny_alpha)});
          });
        else
          return "—";
    }
  }
  // With P0 = 0.25 I, S = diag(0.5, 0.29): y/√S₀₀ overflows, the path of the fuzzer's NaN NIS.
  const mat P_start = row.tag == row_tag::huge_P0  ? mat{{numbers::huge_variance, 0}, {0, 1}}
                      : row.tag == row_tag::huge_z ? mat(S(0.25) * mat::Identity())
                                                   : P0;
  Filter filter = make_filter<Filter>(
      x0, P_start, kf::filter_options{.gate_probability = row.tag == row_tag::gated ? 0.999 : 0.0},
      downdate_form);
  const before_step<Filter> before(filter);
  const S value = row_number<S>(row.value_kind, row.value);
  kf::status status;
  if (row.kind == row_kind::predict) {
    filter.model().kind = row.model_fault;
    status = filter.predict(row_number<S>(row.second_kind, row.second), value).status;
  } else {
    const faulty_fix<S> fix{row.model_fault};
    const vec z{value, 2};
    const auto result = filter.update(fix, z);
    status = result.status;
    if (result) {
      CHECK(result.nis >= 0);  // never NaN on an accepted update
      // Rounding of a few operations on numbers near 1, in the table's scalar.
      const double tol = 100 * static_cast<double>(std::numeric_limits<S>::epsilon());
      if (row.tag == row_tag::huge_z) {
        // H = I, P0 = 0.25 I, R₀₀ = 0.25: K₀₀ = 1/2, so x₀ = 1 + (z₀ − 1)/2 in every filter (the
        // square-root ones whiten the overflowing innovation after scaling it).
        CHECK(result.nis == inf);
        CHECK(near(static_cast<double>(filter.x()[0]), 1 + 0.5 * (static_cast<double>(value) - 1),
                   0, tol));
        CHECK(near(static_cast<double>(filter.x()[1]), 2.0, 0, tol));
      }
      if (row.tag == row_tag::huge_P0) {
        // The fix takes the position variance from huge_variance to R₀₀ = 0.25 (to a relative
        // 0.25/huge_variance in exact arithmetic): a filter that accepts it must have got there.
        CHECK(near(static_cast<double>(filter.P()(0, 0)), 0.25, 0, tol));
      }
    }
  }
  if (status != kf::status::accepted) CHECK(before.unchanged(filter));
  return std::string(kf::to_string(status));
}

/// The whole table for scalar S, as Markdown: one row per case, one column per filter.
template <class S>
std::string render_bad_input_table() {
  const char* const columns[] = {"`kf::ekf`", "`kf::ukf`", "`kf::sr_ekf`", "`kf::sr_ukf`",
                                 "`kf::sr_ukf`, downdate form"};
  std::string table = "| case |";
  for (const char* c : columns) table += std::string(" ") + c + " |";
  table += "\n|---|---|---|---|---|---|\n";
  for (int i = 0; i < row_count; ++i) {
    const std::string cells[] = {run_row<kf::ekf<faulty_process<S>>>(i, false),
                                 run_row<kf::ukf<faulty_process<S>>>(i, false),
                                 run_row<kf::sr_ekf<faulty_process<S>>>(i, false),
                                 run_row<kf::sr_ukf<faulty_process<S>>>(i, false),
                                 run_row<kf::sr_ukf<faulty_process<S>>>(i, true)};
    table += "| " + row_label<S>(bad_input_rows[i]) + " |";
    for (const std::string& c : cells)
      table += " " + (c == "accepted" || c == "—" ? c : "`" + c + "`") + " |";
    table += "\n";
  }
  return table;
}

/// The text of docs/robustness.md between the markers of the table of scalar S
/// (`<!-- bad-input-matrix: begin -->` for double, `<!-- bad-input-matrix float: begin -->`).
template <class S>
std::string documented_bad_input_table() {
  std::ifstream in(std::string(KF_SOURCE_DIR) + "/docs/robustness.md");
  const std::string text((std::istreambuf_iterator<char>(in)), std::istreambuf_iterator<char>());
  const std::string name = std::is_same_v<S, float> ? "bad-input-matrix float" : "bad-input-matrix";
  const std::string begin = "<!-- " + name + ": begin -->\n";
  const std::string end = "<!-- " + name + ": end -->";
  const auto b = text.find(begin);
  const auto e = text.find(end);
  if (b == std::string::npos || e == std::string::npos || e < b) return "(no table markers)";
  return text.substr(b + begin.size(), e - b - begin.size());
}

/// The rows whose outcome does not depend on the filter (nor on the scalar), stated here as well
/// as in the page: each must read the same status in every column.
inline void check_filter_independent_rows(const std::string& table) {
  for (const auto& row : {std::pair{"dt = NaN", "invalid_time_step"},
                          {"dt < 0", "invalid_time_step"},
                          {"u = NaN", "non_finite_input"},
                          {"z holds a NaN", "non_finite_input"},
                          {"h returns NaN", "non_finite_model"},
                          {"Q symmetric, indefinite", "not_positive_definite"},
                          {"R symmetric, indefinite", "not_positive_definite"}}) {
    // Named copies: doctest's CAPTURE is a lambda, which cannot capture a structured binding.
    const std::string label = row.first;
    const std::string cell = std::string(" `") + row.second + "` |";
    CAPTURE(label);
    CHECK(table.find("| " + label + " |" + cell + cell + cell + cell + cell) != std::string::npos);
  }
}

/// A model that throws, in each of f, Q, h and R: the exception reaches the caller as thrown, x and
/// P stay bitwise as they were (the strong guarantee), and the filter then goes on exactly as a
/// twin that never met the throw.
template <class Filter>
void check_throwing_model(bool downdate_form) {
  using S = typename Filter::scalar;
  const kf::vector<2, S> x0{1, 2};
  const kf::matrix<2, 2, S> P0{{2, S(0.3)}, {S(0.3), 1}};
  Filter filter = make_filter<Filter>(x0, P0, {}, downdate_form);
  Filter twin = make_filter<Filter>(x0, P0, {}, downdate_form);
  const faulty_fix<S> good_fix{};
  for (Filter* f : {&filter, &twin}) {  // a few ordinary steps first: x and P not the start's
    REQUIRE(f->predict(S(0.5), S(0.1)));
    REQUIRE(f->update(good_fix, kf::vector<2, S>{S(1.3), S(2.1)}));
  }
  for (const fault kind : {fault::f_throws, fault::Q_throws, fault::h_throws, fault::R_throws}) {
    CAPTURE(static_cast<int>(kind));
    const before_step<Filter> before(filter);
    if (kind == fault::f_throws || kind == fault::Q_throws) {
      filter.model().kind = kind;
      CHECK_THROWS_AS(static_cast<void>(filter.predict(S(0.5), S(0.1))), model_error);
      filter.model().kind = fault::none;
    } else {
      const faulty_fix<S> fix{kind};
      CHECK_THROWS_AS(static_cast<void>(filter.update(fix, kf::vector<2, S>{S(1.4), S(2)})),
                      model_error);
    }
    CHECK(before.unchanged(filter));
  }
  for (Filter* f : {&filter, &twin}) {
    REQUIRE(f->predict(S(-0.2), S(0.1)));
    REQUIRE(f->update(good_fix, kf::vector<2, S>{S(1.5), S(1.9)}));
  }
  CHECK(bitwise_equal(filter.x(), twin.x()));
  CHECK(bitwise_equal(before_step<Filter>::covariance_storage(filter),
                      before_step<Filter>::covariance_storage(twin)));
}

}  // namespace kf::testing
