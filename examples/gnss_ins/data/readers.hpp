// SPDX-License-Identifier: MIT
// Strict readers of the GNSS/INS example's real recordings (data/gnss-imu/README.md is their data
// card): the RTKLIB solution file `gnss_*.pos` and the IMU file `imu_*.csv`. They refuse rather
// than guess: a wrong field count, a field that is not completely a number, a non-finite value, an
// out-of-range fix quality, sigma or coordinate, or a time that does not increase is an error that
// names the file and the 1-based line, so that a damaged or different recording cannot silently
// become a wrong result. Both files' times come out on one scale: the .pos file's GPST calendar
// date and time read as if they were UTC, as POSIX seconds, which is what the IMU file's column 0
// already holds.
#pragma once

#include <algorithm>
#include <array>
#include <cerrno>
#include <charconv>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <initializer_list>
#include <ios>
#include <limits>
#include <stdexcept>
#include <string>
#include <string_view>
#include <system_error>
#include <utility>
#include <vector>

namespace gnss_ins::data {

/// The error of every reader here. Its message is `<file>:<line>: <what>` for a bad line (line
/// 1-based), `<file>: <what>` for the file as a whole and `<dir>: <what>` for find_recording.
struct read_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// One epoch (one data line) of an RTKLIB .pos solution file. The fields sdne, sdeu, sdun, age,
/// ratio, sdvne, sdveu and sdvun are checked to be finite numbers but not kept.
struct gnss_epoch {
  /// POSIX seconds of `date` and `time` read as if they were UTC (they are GPST): the IMU file's
  /// time scale.
  double t;
  /// The date field verbatim, `YYYY/MM/DD`.
  std::string date;
  /// The time field verbatim, `HH:MM:SS.sss` (GPST).
  std::string time;
  /// Latitude in degrees, in [-90, 90].
  double lat_deg;
  /// Longitude in degrees, in [-180, 180].
  double lon_deg;
  /// Height in metres as written (above mean sea level in these recordings, see the data card).
  double height_m;
  /// Fix quality 1..6: 1 fixed RTK, 2 float, 3 SBAS, 4 DGPS, 5 single, 6 PPP.
  int q;
  /// Number of satellites used, >= 0.
  int ns;
  /// Position 1-sigma north in metres, >= 0.
  double sdn;
  /// Position 1-sigma east in metres, >= 0.
  double sde;
  /// Position 1-sigma up in metres, >= 0.
  double sdu;
  /// Velocity north in m/s.
  double vn;
  /// Velocity east in m/s.
  double ve;
  /// Velocity up in m/s.
  double vu;
  /// Velocity 1-sigma north in m/s, >= 0.
  double sdvn;
  /// Velocity 1-sigma east in m/s, >= 0.
  double sdve;
  /// Velocity 1-sigma up in m/s, >= 0.
  double sdvu;
};

/// One row of the IMU file, in the sensor's own axes (z up; the data card gives the mounting).
/// Columns 7-10 (all zero, no magnetometer) are checked to be finite numbers but not kept.
struct imu_sample {
  /// POSIX seconds (column 0), on the scale of gnss_epoch::t. Not corrected for the drive's
  /// logging latency (the data card's -0.125 s): that is the caller's choice.
  double t;
  /// Specific force x, y, z in g (columns 1-3).
  std::array<double, 3> accel_g;
  /// Angular rate x, y, z in rad/s (columns 4-6).
  std::array<double, 3> gyro_rad_s;
};

/// The two files of one recording directory.
struct recording_files {
  /// The RTKLIB solution file `gnss_*.pos`.
  std::filesystem::path pos;
  /// The IMU file `imu_*.csv`.
  std::filesystem::path imu;
};

/// Implementation details of the readers; not part of the interface.
namespace detail {

/// Days from 1970-01-01 to the proleptic Gregorian date y-m-d (negative before it), for m in
/// 1..12 and d in 1..31. Counts in years that start on 1 March, so that the leap day is the last
/// day of its year: whole 400-year eras of 146097 days, then 365 days a year plus the leap days
/// of the earlier years of the era, then the day of the March-based year, in which the month
/// numbered k from March (0) starts on day (153 * k + 2) / 5 (0, 31, 61, 92, ..., 337).
constexpr long long days_from_civil(long long y, unsigned m, unsigned d) noexcept {
  if (m <= 2) y -= 1;                                  // January, February: previous year
  const long long era = (y >= 0 ? y : y - 399) / 400;  // floor(y / 400)
  const auto year_of_era = static_cast<unsigned>(y - era * 400);          // 0..399
  const unsigned month_from_march = m > 2 ? m - 3 : m + 9;                // March 0 .. February 11
  const unsigned day_of_year = (153 * month_from_march + 2) / 5 + d - 1;  // 0..365
  const unsigned day_of_era =
      year_of_era * 365 + year_of_era / 4 - year_of_era / 100 + day_of_year;  // 0..146096
  return era * 146097 + static_cast<long long>(day_of_era) - 719468;  // 719468: 0000-03-01 to 1970
}

static_assert(days_from_civil(1970, 1, 1) == 0);
static_assert(days_from_civil(1969, 12, 31) == -1);
static_assert(days_from_civil(2000, 3, 1) == 11017);
static_assert(days_from_civil(2025, 7, 8) == 20277);

/// True for a leap year of the Gregorian calendar.
constexpr bool is_leap_year(long long y) noexcept {
  return y % 4 == 0 && (y % 100 != 0 || y % 400 == 0);
}

/// Days in month m (1..12) of year y.
constexpr unsigned days_in_month(long long y, unsigned m) noexcept {
  constexpr unsigned days[12] = {31, 28, 31, 30, 31, 30, 31, 31, 30, 31, 30, 31};
  return m == 2 && is_leap_year(y) ? 29u : days[m - 1];
}

/// `s` in double quotes, for messages.
inline std::string quoted(std::string_view s) {
  std::string out;
  out.reserve(s.size() + 2);
  out += '"';
  out += s;
  out += '"';
  return out;
}

/// The shortest decimal text that reads back as `x` (e.g. 1752003258.499), for messages.
inline std::string format_number(double x) {
  char buf[64];
  const auto r = std::to_chars(buf, buf + sizeof buf, x);
  return std::string(buf, r.ptr);
}

/// The place of one line in one file, to build the messages of its errors.
struct line_context {
  /// The file being read.
  const std::filesystem::path& file;
  /// The 1-based line number.
  std::size_t line;

  /// Throws read_error `<file>:<line>: <what>`.
  [[noreturn]] void fail(const std::string& what) const {
    throw read_error(file.string() + ':' + std::to_string(line) + ": " + what);
  }
};

/// The name of a field for messages: `field <number> (<name>)`, number 1-based.
inline std::string field_label(int number, const char* name) {
  return "field " + std::to_string(number) + " (" + name + ')';
}

/// Parses all of `text` as a finite double with std::from_chars (no leading space, no '+', no
/// trailing characters); otherwise fails naming the field.
inline double parse_number(std::string_view text, const line_context& where, int number,
                           const char* name) {
  double value = 0.0;
  const char* const first = text.data();
  const char* const last = first + text.size();
  const auto [ptr, ec] = std::from_chars(first, last, value);
  if (ec == std::errc::result_out_of_range && ptr == last)
    where.fail(field_label(number, name) + " is out of range: " + quoted(text));
  if (ec != std::errc{} || ptr != last || text.empty())
    where.fail(field_label(number, name) + " is not a number: " + quoted(text));
  if (!std::isfinite(value)) where.fail(field_label(number, name) + " is not finite");
  return value;
}

/// Parses exactly `count` decimal digits from `s` at `pos`; false if any is not a digit.
inline bool parse_digits(std::string_view s, std::size_t pos, std::size_t count, unsigned& out) {
  if (pos + count > s.size()) return false;
  unsigned v = 0;
  for (std::size_t i = pos; i < pos + count; ++i) {
    if (s[i] < '0' || s[i] > '9') return false;
    v = v * 10 + static_cast<unsigned>(s[i] - '0');
  }
  out = v;
  return true;
}

/// Days since 1970-01-01 of a strict `YYYY/MM/DD` date (a real calendar date); fails otherwise.
inline long long parse_date(std::string_view s, const line_context& where) {
  unsigned y = 0, m = 0, d = 0;
  const bool shape = s.size() == 10 && s[4] == '/' && s[7] == '/' && parse_digits(s, 0, 4, y) &&
                     parse_digits(s, 5, 2, m) && parse_digits(s, 8, 2, d);
  if (!shape) where.fail(field_label(1, "date") + " is not a date YYYY/MM/DD: " + quoted(s));
  if (m < 1 || m > 12 || d < 1 || d > days_in_month(y, m))
    where.fail(field_label(1, "date") + " is not a calendar date: " + quoted(s));
  return days_from_civil(y, m, d);
}

/// Seconds since midnight of a strict `HH:MM:SS` or `HH:MM:SS.f` time (f: 1 to 9 digits, hours
/// 00-23, minutes and seconds 00-59), as whole seconds and the fraction's digits; fails otherwise.
inline void parse_time_of_day(std::string_view s, const line_context& where, long long& whole,
                              std::string_view& fraction) {
  unsigned h = 0, min = 0, sec = 0;
  const bool shape = s.size() >= 8 && s[2] == ':' && s[5] == ':' && parse_digits(s, 0, 2, h) &&
                     parse_digits(s, 3, 2, min) && parse_digits(s, 6, 2, sec);
  fraction = s.size() > 9 ? s.substr(9) : std::string_view{};
  const bool fraction_ok =
      s.size() == 8 || (s.size() >= 10 && s.size() <= 18 && s[8] == '.' &&
                        fraction.find_first_not_of("0123456789") == std::string_view::npos);
  if (!shape || !fraction_ok)
    where.fail(field_label(2, "time") + " is not a time HH:MM:SS.sss: " + quoted(s));
  if (h > 23 || min > 59 || sec > 59)
    where.fail(field_label(2, "time") + " is not a time of day: " + quoted(s));
  whole = static_cast<long long>(h) * 3600 + min * 60 + sec;
}

/// POSIX seconds of a .pos date and time read as UTC. The value is the double nearest to the
/// exact decimal time, as if that decimal had been written out and read (the way the IMU file's
/// column 0 is read), so equal times in the two files compare equal.
inline double posix_seconds(std::string_view date, std::string_view time,
                            const line_context& where) {
  const long long days = parse_date(date, where);
  long long of_day = 0;
  std::string_view fraction;
  parse_time_of_day(time, where, of_day, fraction);
  const long long whole = days * 86400 + of_day;
  if (fraction.empty()) return static_cast<double>(whole);
  if (whole < 0) {  // before 1970: "-12.5" would read as -(12 + 0.5), so add the fraction instead
    double f = 0.0;
    const std::string text = "0." + std::string(fraction);
    std::from_chars(text.data(), text.data() + text.size(), f);
    return static_cast<double>(whole) + f;
  }
  std::string text = std::to_string(whole);
  text += '.';
  text += fraction;
  double t = 0.0;
  std::from_chars(text.data(), text.data() + text.size(), t);
  return t;
}

/// The whole content of `file`; throws read_error `<file>: cannot open (reason)` or
/// `<file>: cannot read (reason)`.
inline std::string read_whole_file(const std::filesystem::path& file) {
  std::error_code ec;
  if (std::filesystem::is_directory(file, ec))
    throw read_error(file.string() + ": cannot open (is a directory)");
  errno = 0;
  std::ifstream in(file, std::ios::binary);
  if (!in) {
    const std::string reason =
        errno != 0 ? std::generic_category().message(errno) : std::string("unknown reason");
    throw read_error(file.string() + ": cannot open (" + reason + ')');
  }
  std::string text;
  const auto size = std::filesystem::file_size(file, ec);
  if (!ec) text.reserve(static_cast<std::size_t>(size));
  char buf[1 << 16];
  while (in.read(buf, static_cast<std::streamsize>(sizeof buf)) || in.gcount() > 0)
    text.append(buf, static_cast<std::size_t>(in.gcount()));
  if (in.bad()) throw read_error(file.string() + ": cannot read (I/O error)");
  return text;
}

/// True for a line of nothing but spaces and tabs (or nothing).
inline bool is_blank(std::string_view line) noexcept {
  return line.find_first_not_of(" \t") == std::string_view::npos;
}

/// Calls `on_data(line, context)` for every data line of `text`, in order. Lines end at '\n' (a
/// '\r' before it is dropped; the last line needs no '\n'). Lines starting with `comment` (when
/// it is not '\0') may come only before the first data line; blank lines only after the last.
/// Throws read_error `<file>: no data lines` when there is none.
template <class OnData>
void for_each_data_line(const std::string& text, const std::filesystem::path& file, char comment,
                        OnData&& on_data) {
  std::size_t number = 0;
  std::size_t data_lines = 0;
  std::size_t first_blank = 0;  // line number of a blank line with no data after it yet, or 0
  std::size_t begin = 0;
  while (begin < text.size()) {
    std::size_t end = text.find('\n', begin);
    const std::size_t next = end == std::string::npos ? text.size() : end + 1;
    if (end == std::string::npos) end = text.size();
    std::string_view line(text.data() + begin, end - begin);
    if (!line.empty() && line.back() == '\r') line.remove_suffix(1);
    begin = next;
    const line_context where{file, ++number};
    if (is_blank(line)) {
      if (first_blank == 0) first_blank = number;
      continue;
    }
    if (first_blank != 0)
      line_context{file, first_blank}.fail("blank line before line " + std::to_string(number));
    if (comment != '\0' && line.front() == comment) {
      if (data_lines > 0) where.fail("comment line after the first data line");
      continue;
    }
    on_data(line, where);
    ++data_lines;
  }
  if (data_lines == 0) throw read_error(file.string() + ": no data lines");
}

/// Fails with `<n> fields, expected <count>` (`1 field`) unless `n == count`.
inline void check_field_count(std::size_t n, std::size_t count, const line_context& where) {
  if (n != count)
    where.fail(std::to_string(n) + (n == 1 ? " field" : " fields") + ", expected " +
               std::to_string(count));
}

/// Fails unless `t` is after `previous` (when there is a previous line).
inline void check_increasing(double t, const double* previous, const line_context& where) {
  if (previous != nullptr && !(t > *previous))
    where.fail("time " + format_number(t) + " s is not after the previous line's " +
               format_number(*previous) + " s");
}

/// The field names of a .pos data line, in order (the data card's).
inline constexpr std::array<const char*, 24> pos_field_names = {
    "date", "time", "lat",  "lon",  "height", "Q",     "ns",    "sdn",
    "sde",  "sdu",  "sdne", "sdeu", "sdun",   "age",   "ratio", "vn",
    "ve",   "vu",   "sdvn", "sdve", "sdvu",   "sdvne", "sdveu", "sdvun"};

/// The field names of an IMU data line, in order.
inline constexpr std::array<const char*, 11> imu_field_names = {
    "time",   "accel x", "accel y", "accel z", "gyro x", "gyro y",
    "gyro z", "unused",  "unused",  "unused",  "unused"};

}  // namespace detail

/// Reads an RTKLIB solution file (the data card's 24-field .pos lines). Lines starting with '%'
/// are the header and may come only before the first data line; blank lines only at the end.
/// Every data line has exactly 24 whitespace-separated fields: a strict `YYYY/MM/DD` date, a strict
/// `HH:MM:SS[.f]` time, then 22 numbers each parsed completely and finite, with Q an integer in
/// 1..6, ns an integer >= 0, the six sigmas >= 0, lat in [-90, 90], lon in [-180, 180], and each
/// line's time after the previous line's. Throws read_error naming the file and line otherwise.
inline std::vector<gnss_epoch> parse_pos(const std::string& text,
                                         const std::filesystem::path& file);
inline std::vector<gnss_epoch> read_pos(const std::filesystem::path& file) {
  return parse_pos(detail::read_whole_file(file), file);
}

/// read_pos on a file's text; `file` names it in messages (the fuzzer's entry point).
inline std::vector<gnss_epoch> parse_pos(const std::string& text,
                                         const std::filesystem::path& file) {
  std::vector<gnss_epoch> epochs;
  epochs.reserve(text.size() / 240 + 1);
  detail::for_each_data_line(
      text, file, '%', [&](std::string_view line, const detail::line_context& where) {
        constexpr std::size_t count = detail::pos_field_names.size();
        std::array<std::string_view, count> fields;
        std::size_t n = 0;
        for (std::size_t i = 0; i < line.size();) {
          const std::size_t start = line.find_first_not_of(" \t", i);
          if (start == std::string_view::npos) break;
          std::size_t stop = line.find_first_of(" \t", start);
          if (stop == std::string_view::npos) stop = line.size();
          if (n < count) fields[n] = line.substr(start, stop - start);
          ++n;
          i = stop;
        }
        detail::check_field_count(n, count, where);

        gnss_epoch e{};
        e.t = detail::posix_seconds(fields[0], fields[1], where);
        std::array<double, count> v{};
        for (std::size_t i = 2; i < count; ++i)
          v[i] = detail::parse_number(fields[i], where, static_cast<int>(i + 1),
                                      detail::pos_field_names[i]);
        const auto in_range = [&](std::size_t i, double lo, double hi) {
          if (!(v[i] >= lo && v[i] <= hi))
            where.fail(detail::field_label(static_cast<int>(i + 1), detail::pos_field_names[i]) +
                       ' ' + detail::format_number(v[i]) + " is not in [" +
                       detail::format_number(lo) + ", " + detail::format_number(hi) + ']');
        };
        in_range(2, -90.0, 90.0);
        in_range(3, -180.0, 180.0);
        if (!(v[5] >= 1.0 && v[5] <= 6.0 && v[5] == std::floor(v[5])))
          where.fail(detail::field_label(6, "Q") + ' ' + detail::format_number(v[5]) +
                     " is not an integer in 1..6");
        if (!(v[6] >= 0.0 && v[6] <= std::numeric_limits<int>::max() && v[6] == std::floor(v[6])))
          where.fail(detail::field_label(7, "ns") + ' ' + detail::format_number(v[6]) +
                     " is not an integer >= 0");
        for (const std::size_t i : {7u, 8u, 9u, 18u, 19u, 20u})
          if (v[i] < 0.0)
            where.fail(detail::field_label(static_cast<int>(i + 1), detail::pos_field_names[i]) +
                       ' ' + detail::format_number(v[i]) + " is negative");

        detail::check_increasing(e.t, epochs.empty() ? nullptr : &epochs.back().t, where);
        e.date = std::string(fields[0]);
        e.time = std::string(fields[1]);
        e.lat_deg = v[2];
        e.lon_deg = v[3];
        e.height_m = v[4];
        e.q = static_cast<int>(v[5]);
        e.ns = static_cast<int>(v[6]);
        e.sdn = v[7];
        e.sde = v[8];
        e.sdu = v[9];
        e.vn = v[15];
        e.ve = v[16];
        e.vu = v[17];
        e.sdvn = v[18];
        e.sdve = v[19];
        e.sdvu = v[20];
        epochs.push_back(std::move(e));
      });
  return epochs;
}

/// Reads an IMU file: no header, blank lines only at the end, every line exactly 11
/// comma-separated numbers (no spaces), each parsed completely and finite (columns 7-10 too,
/// though they are not kept), and each line's time after the previous line's. Throws read_error
/// naming the file and line otherwise.
inline std::vector<imu_sample> parse_imu(const std::string& text,
                                         const std::filesystem::path& file);
inline std::vector<imu_sample> read_imu(const std::filesystem::path& file) {
  return parse_imu(detail::read_whole_file(file), file);
}

/// read_imu on a file's text; `file` names it in messages (the fuzzer's entry point).
inline std::vector<imu_sample> parse_imu(const std::string& text,
                                         const std::filesystem::path& file) {
  std::vector<imu_sample> samples;
  samples.reserve(text.size() / 110 + 1);
  detail::for_each_data_line(
      text, file, '\0', [&](std::string_view line, const detail::line_context& where) {
        constexpr std::size_t count = detail::imu_field_names.size();
        const auto n = static_cast<std::size_t>(std::count(line.begin(), line.end(), ',')) + 1;
        detail::check_field_count(n, count, where);
        std::array<double, count> v{};
        std::size_t start = 0;
        for (std::size_t i = 0; i < count; ++i) {
          std::size_t stop = line.find(',', start);
          if (stop == std::string_view::npos) stop = line.size();
          v[i] = detail::parse_number(line.substr(start, stop - start), where,
                                      static_cast<int>(i + 1), detail::imu_field_names[i]);
          start = stop + 1;
        }
        detail::check_increasing(v[0], samples.empty() ? nullptr : &samples.back().t, where);
        samples.push_back(imu_sample{v[0], {v[1], v[2], v[3]}, {v[4], v[5], v[6]}});
      });
  return samples;
}

/// Finds the recording in `dir`: exactly one regular file `gnss_*.pos` and exactly one
/// `imu_*.csv`. Throws read_error `<dir>: ...` naming what was found otherwise.
inline recording_files find_recording(const std::filesystem::path& dir) {
  namespace fs = std::filesystem;
  std::vector<fs::path> pos, imu;
  std::error_code ec;
  if (!fs::is_directory(dir, ec)) throw read_error(dir.string() + ": not a directory");
  fs::directory_iterator it(dir, ec);
  for (; !ec && it != fs::directory_iterator(); it.increment(ec)) {
    std::error_code type_ec;
    if (!it->is_regular_file(type_ec)) continue;
    const std::string name = it->path().filename().string();
    const auto matches = [&](std::string_view prefix, std::string_view suffix) {
      return name.size() > prefix.size() + suffix.size() && name.starts_with(prefix) &&
             name.ends_with(suffix);
    };
    if (matches("gnss_", ".pos")) pos.push_back(it->path());
    if (matches("imu_", ".csv")) imu.push_back(it->path());
  }
  if (ec) throw read_error(dir.string() + ": cannot list (" + ec.message() + ')');
  std::string problems;
  const auto check = [&](std::vector<fs::path>& found, const char* pattern) {
    if (found.size() == 1) return;
    std::sort(found.begin(), found.end());
    if (!problems.empty()) problems += "; ";
    problems += "expected exactly one " + std::string(pattern) + ", found ";
    if (found.empty()) problems += "none";
    for (std::size_t i = 0; i < found.size(); ++i)
      problems += (i == 0 ? std::to_string(found.size()) + ": " : std::string(", ")) +
                  found[i].filename().string();
  };
  check(pos, "gnss_*.pos");
  check(imu, "imu_*.csv");
  if (!problems.empty()) throw read_error(dir.string() + ": " + problems);
  return {pos.front(), imu.front()};
}

}  // namespace gnss_ins::data
