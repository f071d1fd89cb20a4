// SPDX-License-Identifier: MIT
// Tests of the GNSS/INS example's strict file readers (examples/gnss_ins/data/readers.hpp): the
// two real recordings read with the counts of their data card (data/gnss-imu/README.md), the .pos
// times land on the IMU file's POSIX scale, and every kind of damaged line or file is refused with
// a read_error naming the file and the line.
#include <doctest/doctest.h>

#include <algorithm>
#include <array>
#include <cerrno>
#include <cmath>
#include <cstddef>
#include <filesystem>
#include <fstream>
#include <ios>
#include <string>
#include <system_error>
#include <utility>
#include <vector>

#include "gnss_ins/data/readers.hpp"

#ifdef _WIN32
#include <process.h>
#define KF_TEST_GETPID _getpid
#else
#include <unistd.h>
#define KF_TEST_GETPID getpid
#endif

namespace {

namespace fs = std::filesystem;
using gnss_ins::data::find_recording;
using gnss_ins::data::gnss_epoch;
using gnss_ins::data::imu_sample;
using gnss_ins::data::read_error;
using gnss_ins::data::read_imu;
using gnss_ins::data::read_pos;

const fs::path data_dir = fs::path(KF_SOURCE_DIR) / "data" / "gnss-imu";

/// A scratch directory under the system's temporary directory, unique to this test process and
/// test case, removed with everything in it at the end of the test case.
struct scratch_dir {
  fs::path path;

  explicit scratch_dir(const std::string& name)
      : path(fs::temp_directory_path() /
             ("kf_gnss_ins_data_test_" + std::to_string(KF_TEST_GETPID()) + '_' + name)) {
    fs::remove_all(path);
    fs::create_directories(path);
  }
  ~scratch_dir() {
    std::error_code ec;
    fs::remove_all(path, ec);
  }
  scratch_dir(const scratch_dir&) = delete;
  scratch_dir& operator=(const scratch_dir&) = delete;

  /// Writes `content` byte for byte to the file `name` in the directory and returns its path.
  fs::path write(const std::string& name, const std::string& content) const {
    const fs::path file = path / name;
    std::ofstream out(file, std::ios::binary);
    out << content;
    REQUIRE(out.good());
    return file;
  }
};

/// The message of the read_error that `read` throws, or a note that it threw none.
template <class Read>
std::string refusal(Read&& read) {
  try {
    read();
  } catch (const read_error& e) {
    return e.what();
  }
  return "(no read_error thrown)";
}

/// The header line of the recordings' .pos files.
const std::string pos_header =
    "%  GPST            latitude(deg) longitude(deg) height(m) Q         ns        sdn(m)    "
    "sde(m)    sdu(m)    sdne(m)   sdeu(m)   sdun(m)  age(s)     ratio     vn(m/s)   ve(m/s)    "
    "vu(m/s)    sdvn      sdve     sdvu       sdvne    sdveu      sdvun\n";

/// A valid .pos data line (the drive's first, at another time of day), without its newline.
std::string pos_line(const std::string& time) {
  return "2025/07/08 " + time +
         " 40.0966268 -105.1474483 1601.4740000 1.0000000 21.0000000 0.0098995 0.0098995 "
         "0.0100000 0.0000000 0.0000000 0.0000000 0.0000000 0.0000000 0.0100000 -0.0020000 "
         "0.0090000 0.0586899 0.0586899 0.0586899 0.0000000 0.0000000 0.0000000";
}

/// A valid IMU line (the drive's first, at another time), without its newline.
std::string imu_line(const std::string& t) {
  return t +
         ",0.1160984,0.0310099,0.9851191,-0.0063547,0.0168378,0.0029123,0.0000000,0.0000000,"
         "0.0000000,0.0000000";
}

/// `line` with its field `number` (1-based; fields separated by `separator`) replaced by `value`.
std::string with_field(const std::string& line, int number, const std::string& value,
                       char separator) {
  std::size_t begin = 0;
  for (int i = 1; i < number; ++i) begin = line.find(separator, begin) + 1;
  std::size_t end = line.find(separator, begin);
  if (end == std::string::npos) end = line.size();
  return line.substr(0, begin) + value + line.substr(end);
}

/// A .pos file of the header and three lines at 4 Hz, the third (line 4) with field `number`
/// replaced by `value`.
std::string pos_with_bad_field(int number, const std::string& value) {
  return pos_header + pos_line("19:34:18.499") + '\n' + pos_line("19:34:18.749") + '\n' +
         with_field(pos_line("19:34:18.999"), number, value, ' ') + '\n';
}

/// An IMU file of three lines, the second (line 2) with field `number` replaced by `value`.
std::string imu_with_bad_field(int number, const std::string& value) {
  return imu_line("100.00") + '\n' + with_field(imu_line("100.01"), number, value, ',') + '\n' +
         imu_line("100.02") + '\n';
}

/// The number of epochs of fix quality `q`.
std::ptrdiff_t count_q(const std::vector<gnss_epoch>& epochs, int q) {
  return std::count_if(epochs.begin(), epochs.end(), [q](const gnss_epoch& e) { return e.q == q; });
}

/// True when every step between consecutive epochs is `step` within `tolerance` seconds.
bool steps_are(const std::vector<gnss_epoch>& epochs, double step, double tolerance) {
  for (std::size_t i = 1; i < epochs.size(); ++i)
    if (std::abs(epochs[i].t - epochs[i - 1].t - step) > tolerance) return false;
  return true;
}

/// The smallest and largest step between consecutive IMU samples.
std::pair<double, double> step_range(const std::vector<imu_sample>& samples) {
  double lo = 1e300, hi = -1e300;
  for (std::size_t i = 1; i < samples.size(); ++i) {
    lo = std::min(lo, samples[i].t - samples[i - 1].t);
    hi = std::max(hi, samples[i].t - samples[i - 1].t);
  }
  return {lo, hi};
}

}  // namespace

TEST_SUITE("gnss_ins data readers") {
  TEST_CASE("find_recording finds the one .pos file and the one IMU file of each recording") {
    const auto drive = find_recording(data_dir / "drive_0708");
    CHECK(drive.pos == data_dir / "drive_0708" / "gnss_1934_sf.pos");
    CHECK(drive.imu == data_dir / "drive_0708" / "imu_1934_sf.csv");
    const auto walk = find_recording(data_dir / "walk_0827");
    CHECK(walk.pos == data_dir / "walk_0827" / "gnss_1730_sf.pos");
    CHECK(walk.imu == data_dir / "walk_0827" / "imu_1730_sf.csv");
  }

  TEST_CASE(
      "The drive reads as the data card says: 2197 epochs at 4 Hz over 549 s without gaps, 2189 "
      "of them fixed and 8 float between 42.5 and 44.25 s, and 54 858 IMU rows 8 to 11 ms apart") {
    const auto files = find_recording(data_dir / "drive_0708");
    const std::vector<gnss_epoch> gnss = read_pos(files.pos);
    REQUIRE(gnss.size() == 2197);
    CHECK(count_q(gnss, 1) == 2189);
    CHECK(count_q(gnss, 2) == 8);
    for (const gnss_epoch& e : gnss)
      if (e.q == 2) CHECK((e.t - gnss.front().t >= 42.5 && e.t - gnss.front().t <= 44.25));
    CHECK(steps_are(gnss, 0.25, 1e-5));
    CHECK(gnss.back().t - gnss.front().t == doctest::Approx(549.0).epsilon(1e-9));

    // The first line, field by field.
    const gnss_epoch& first = gnss.front();
    // `date -u -d '2025-07-08 19:34:18.499' +%s.%N` prints 1752003258.499000000.
    CHECK(first.t == 1752003258.499);
    CHECK(first.date == "2025/07/08");
    CHECK(first.time == "19:34:18.499");
    CHECK(first.lat_deg == 40.0966268);
    CHECK(first.lon_deg == -105.1474483);
    CHECK(first.height_m == 1601.474);
    CHECK(first.q == 1);
    CHECK(first.ns == 21);
    CHECK(first.sdn == 0.0098995);
    CHECK(first.sde == 0.0098995);
    CHECK(first.sdu == 0.01);
    CHECK(first.vn == 0.01);
    CHECK(first.ve == -0.002);
    CHECK(first.vu == 0.009);
    CHECK(first.sdvn == 0.0586899);
    CHECK(first.sdve == 0.0586899);
    CHECK(first.sdvu == 0.0586899);
    // `date -u -d '2025-07-08 19:43:27.499' +%s.%N` prints 1752003807.499000000.
    CHECK(gnss.back().time == "19:43:27.499");
    CHECK(gnss.back().t == 1752003807.499);

    const std::vector<imu_sample> imu = read_imu(files.imu);
    REQUIRE(imu.size() == 54858);
    CHECK(imu.front().t == 1752003261.8540001);
    CHECK(imu.front().accel_g == std::array<double, 3>{0.1160984, 0.0310099, 0.9851191});
    CHECK(imu.front().gyro_rad_s == std::array<double, 3>{-0.0063547, 0.0168378, 0.0029123});
    CHECK(imu.back().t == 1752003810.585);
    const auto [lo, hi] = step_range(imu);
    CHECK(lo > 0.0079);
    CHECK(hi < 0.0111);
    // The IMU covers the GNSS epochs but for the first 3.4 s (before the -0.125 s alignment).
    CHECK(imu.front().t - first.t == doctest::Approx(3.355).epsilon(1e-6));
  }

  TEST_CASE(
      "The walk reads as the data card says: 536 epochs at 4 Hz over 133.75 s without gaps, 349 "
      "of them fixed and 187 float, and 20 455 IMU rows 6 to 9 ms apart") {
    const auto files = find_recording(data_dir / "walk_0827");
    const std::vector<gnss_epoch> gnss = read_pos(files.pos);
    REQUIRE(gnss.size() == 536);
    CHECK(count_q(gnss, 1) == 349);
    CHECK(count_q(gnss, 2) == 187);
    CHECK(steps_are(gnss, 0.25, 1e-5));
    CHECK(gnss.back().t - gnss.front().t == doctest::Approx(133.75).epsilon(1e-9));
    // `date -u -d '2025-08-28 17:30:39.749' +%s.%N` prints 1756402239.749000000.
    CHECK(gnss.front().t == 1756402239.749);
    CHECK(gnss.front().date == "2025/08/28");
    CHECK(gnss.front().time == "17:30:39.749");

    const std::vector<imu_sample> imu = read_imu(files.imu);
    REQUIRE(imu.size() == 20455);
    CHECK(imu.front().t == 1756402240.961);
    CHECK(imu.back().t == 1756402375.2319999);
    const auto [lo, hi] = step_range(imu);
    CHECK(lo > 0.0059);
    CHECK(hi < 0.0091);
  }

  TEST_CASE(
      "A .pos epoch's t is the POSIX time of its date and time read as UTC, the same double as "
      "the IMU file's reading of that time written out in decimal") {
    const scratch_dir dir("posix_time");
    // Each value was checked with `date -u -d '<date> <time>' +%s.%N`, except the first, which
    // date prints as -1.250000000 (-1 s and then .25 s): 23:59:59.25 is 0.75 s before 1970.
    const fs::path file = dir.write(
        "times.pos", pos_header + with_field(pos_line("23:59:59.25"), 1, "1969/12/31", ' ') + '\n' +
                         with_field(pos_line("00:00:00.000"), 1, "1970/01/01", ' ') + '\n' +
                         with_field(pos_line("00:00:01"), 1, "1970/01/01", ' ') + '\n' +
                         with_field(pos_line("12:00:00.5"), 1, "2000/02/29", ' ') + '\n' +
                         with_field(pos_line("23:59:59.999"), 1, "2024/12/31", ' ') + '\n' +
                         pos_line("19:34:18.499") + '\n' + pos_line("19:34:18.623456789") + '\n');
    const std::vector<gnss_epoch> e = read_pos(file);
    REQUIRE(e.size() == 7);
    CHECK(e[0].t == -0.75);
    CHECK(e[1].t == 0.0);
    CHECK(e[2].t == 1.0);
    CHECK(e[3].t == 951825600.5);
    CHECK(e[4].t == 1735689599.999);
    CHECK(e[5].t == 1752003258.499);
    CHECK(e[6].t == 1752003258.623456789);
    CHECK(e[3].date == "2000/02/29");
    CHECK(e[6].time == "19:34:18.623456789");

    const fs::path imu = dir.write("imu.csv", imu_line("1752003258.499") + '\n');
    CHECK(read_imu(imu).front().t == e[5].t);
  }

  TEST_CASE(
      "A .pos file may have several '%' header lines, CRLF line ends, trailing blank lines and "
      "no newline after its last line") {
    const scratch_dir dir("pos_layout");
    const std::vector<gnss_epoch> crlf = read_pos(dir.write(
        "crlf.pos", "% program : RTKPOST\r\n% another header line\r\n" + pos_header +
                        pos_line("19:34:18.499") + "\r\n" + pos_line("19:34:18.749") + "\r\n"));
    REQUIRE(crlf.size() == 2);
    CHECK(crlf[1].time == "19:34:18.749");
    CHECK(crlf[1].sdvu == 0.0586899);
    CHECK(read_pos(dir.write("blank.pos", pos_header + pos_line("19:34:18.499") + "\n\n  \n"))
              .size() == 1);
    CHECK(read_pos(dir.write("no_newline.pos", pos_header + pos_line("19:34:18.499") + '\n' +
                                                   pos_line("19:34:18.749")))
              .size() == 2);
  }

  TEST_CASE("An IMU file may end without a newline or with blank lines") {
    const scratch_dir dir("imu_layout");
    const std::vector<imu_sample> s =
        read_imu(dir.write("no_newline.csv", imu_line("1.0") + '\n' + imu_line("1.01")));
    REQUIRE(s.size() == 2);
    CHECK(s[1].t == 1.01);
    CHECK(s[1].gyro_rad_s[2] == 0.0029123);
    CHECK(read_imu(dir.write("blank.csv", imu_line("1.0") + "\n\n")).size() == 1);
  }

  TEST_CASE(
      "A .pos line truncated in the middle of the row, or with a field too many, is refused as "
      "a field-count error on its line") {
    const scratch_dir dir("pos_field_count");
    const std::string full = pos_line("19:34:18.749");
    const fs::path truncated =
        dir.write("truncated.pos", pos_header + pos_line("19:34:18.499") + '\n' +
                                       full.substr(0, full.size() / 2) + '\n' +
                                       pos_line("19:34:18.999") + '\n');
    CHECK(refusal([&] { read_pos(truncated); }) ==
          truncated.string() + ":3: 12 fields, expected 24");
    const fs::path cut_last =
        dir.write("cut_last.pos", pos_header + pos_line("19:34:18.499") + '\n' + "2025/07/08 19");
    CHECK(refusal([&] { read_pos(cut_last); }) == cut_last.string() + ":3: 2 fields, expected 24");
    const fs::path extra = dir.write("extra.pos", pos_with_bad_field(24, "0.0000000 0.0"));
    CHECK(refusal([&] { read_pos(extra); }) == extra.string() + ":4: 25 fields, expected 24");
  }

  TEST_CASE("A .pos field that is not completely a number is refused, naming the field") {
    const scratch_dir dir("pos_not_number");
    const fs::path abc = dir.write("abc.pos", pos_with_bad_field(5, "abc"));
    CHECK(refusal([&] { read_pos(abc); }) ==
          abc.string() + ":4: field 5 (height) is not a number: \"abc\"");
    const fs::path suffix = dir.write("suffix.pos", pos_with_bad_field(3, "1.0x"));
    CHECK(refusal([&] { read_pos(suffix); }) ==
          suffix.string() + ":4: field 3 (lat) is not a number: \"1.0x\"");
    const fs::path plus = dir.write("plus.pos", pos_with_bad_field(16, "+0.01"));
    CHECK(refusal([&] { read_pos(plus); }) ==
          plus.string() + ":4: field 16 (vn) is not a number: \"+0.01\"");
    const fs::path comma = dir.write("comma.pos", pos_with_bad_field(14, "0,0"));
    CHECK(refusal([&] { read_pos(comma); }) ==
          comma.string() + ":4: field 14 (age) is not a number: \"0,0\"");
    const fs::path huge = dir.write("huge.pos", pos_with_bad_field(15, "1e999"));
    CHECK(refusal([&] { read_pos(huge); }) ==
          huge.string() + ":4: field 15 (ratio) is out of range: \"1e999\"");
  }

  TEST_CASE("NaN and infinity in any .pos field, kept or not, are refused as not finite") {
    const scratch_dir dir("pos_not_finite");
    const fs::path nan = dir.write("nan.pos", pos_with_bad_field(4, "nan"));
    CHECK(refusal([&] { read_pos(nan); }) == nan.string() + ":4: field 4 (lon) is not finite");
    const fs::path inf = dir.write("inf.pos", pos_with_bad_field(10, "inf"));
    CHECK(refusal([&] { read_pos(inf); }) == inf.string() + ":4: field 10 (sdu) is not finite");
    const fs::path minus_inf = dir.write("minus_inf.pos", pos_with_bad_field(24, "-infinity"));
    CHECK(refusal([&] { read_pos(minus_inf); }) ==
          minus_inf.string() + ":4: field 24 (sdvun) is not finite");
  }

  TEST_CASE("A .pos time that goes back or repeats the previous line's is refused") {
    const scratch_dir dir("pos_time_order");
    const fs::path back = dir.write("back.pos", pos_with_bad_field(2, "19:34:18.500"));
    CHECK(refusal([&] { read_pos(back); }) ==
          back.string() +
              ":4: time 1752003258.5 s is not after the previous line's 1752003258.749 s");
    const fs::path repeat = dir.write("repeat.pos", pos_with_bad_field(2, "19:34:18.749"));
    CHECK(refusal([&] { read_pos(repeat); }) ==
          repeat.string() +
              ":4: time 1752003258.749 s is not after the previous line's 1752003258.749 s");
    const fs::path day_back = dir.write("day_back.pos", pos_with_bad_field(1, "2025/07/07"));
    CHECK(refusal([&] { read_pos(day_back); }).starts_with(day_back.string() + ":4: time "));
  }

  TEST_CASE("A .pos date or time that is malformed or not on the calendar or clock is refused") {
    const scratch_dir dir("pos_date_time");
    const auto message = [&](const std::string& name, int number, const std::string& value) {
      const fs::path file = dir.write(name, pos_with_bad_field(number, value));
      const std::string m = refusal([&] { read_pos(file); });
      const std::string prefix = file.string() + ":4: ";
      return m.starts_with(prefix) ? m.substr(prefix.size()) : m;
    };
    CHECK(message("dashes.pos", 1, "2025-07-08") ==
          "field 1 (date) is not a date YYYY/MM/DD: \"2025-07-08\"");
    CHECK(message("short.pos", 1, "2025/7/08") ==
          "field 1 (date) is not a date YYYY/MM/DD: \"2025/7/08\"");
    CHECK(message("feb29.pos", 1, "2025/02/29") ==
          "field 1 (date) is not a calendar date: \"2025/02/29\"");
    CHECK(message("month13.pos", 1, "2025/13/01") ==
          "field 1 (date) is not a calendar date: \"2025/13/01\"");
    CHECK(message("day0.pos", 1, "2025/07/00") ==
          "field 1 (date) is not a calendar date: \"2025/07/00\"");
    CHECK(message("1900.pos", 1, "1900/02/29") ==
          "field 1 (date) is not a calendar date: \"1900/02/29\"");
    CHECK(message("hour.pos", 2, "24:00:00.000") ==
          "field 2 (time) is not a time of day: \"24:00:00.000\"");
    CHECK(message("second.pos", 2, "19:34:60.000") ==
          "field 2 (time) is not a time of day: \"19:34:60.000\"");
    CHECK(message("dot.pos", 2, "19:34:19.") ==
          "field 2 (time) is not a time HH:MM:SS.sss: \"19:34:19.\"");
    CHECK(message("letters.pos", 2, "19:34:19.9x9") ==
          "field 2 (time) is not a time HH:MM:SS.sss: \"19:34:19.9x9\"");
    CHECK(message("colon.pos", 2, "19.34.19.999") ==
          "field 2 (time) is not a time HH:MM:SS.sss: \"19.34.19.999\"");
    CHECK(message("ten_digits.pos", 2, "19:34:19.0000000000") ==
          "field 2 (time) is not a time HH:MM:SS.sss: \"19:34:19.0000000000\"");
  }

  TEST_CASE(
      "A .pos Q that is not an integer in 1..6, an ns that is negative or fractional, a negative "
      "sigma and a latitude or longitude out of range are refused") {
    const scratch_dir dir("pos_ranges");
    const auto message = [&](const std::string& name, int number, const std::string& value) {
      const fs::path file = dir.write(name, pos_with_bad_field(number, value));
      const std::string m = refusal([&] { read_pos(file); });
      const std::string prefix = file.string() + ":4: ";
      return m.starts_with(prefix) ? m.substr(prefix.size()) : m;
    };
    CHECK(message("q0.pos", 6, "0.0000000") == "field 6 (Q) 0 is not an integer in 1..6");
    CHECK(message("q7.pos", 6, "7") == "field 6 (Q) 7 is not an integer in 1..6");
    CHECK(message("q1.5.pos", 6, "1.5") == "field 6 (Q) 1.5 is not an integer in 1..6");
    CHECK(message("ns_negative.pos", 7, "-1") == "field 7 (ns) -1 is not an integer >= 0");
    CHECK(message("ns_fraction.pos", 7, "21.5") == "field 7 (ns) 21.5 is not an integer >= 0");
    CHECK(message("sdn.pos", 8, "-0.01") == "field 8 (sdn) -0.01 is negative");
    CHECK(message("sdu.pos", 10, "-0.01") == "field 10 (sdu) -0.01 is negative");
    CHECK(message("sdvu.pos", 21, "-0.05") == "field 21 (sdvu) -0.05 is negative");
    CHECK(message("lat.pos", 3, "90.5") == "field 3 (lat) 90.5 is not in [-90, 90]");
    CHECK(message("lon.pos", 4, "-180.25") == "field 4 (lon) -180.25 is not in [-180, 180]");
    // The covariance terms sdne, sdeu and sdun are signed in RTKLIB's output and may be negative.
    CHECK(read_pos(dir.write("sdne.pos", pos_with_bad_field(11, "-0.001"))).size() == 3);
    CHECK(read_pos(dir.write("q6.pos", pos_with_bad_field(6, "6"))).back().q == 6);
    CHECK(read_pos(dir.write("ns0.pos", pos_with_bad_field(7, "0"))).back().ns == 0);
  }

  TEST_CASE(
      "A '%' line after the first data line, and a blank line with data after it, are refused") {
    const scratch_dir dir("pos_structure");
    const fs::path comment =
        dir.write("comment.pos", pos_header + pos_line("19:34:18.499") + "\n% late comment\n" +
                                     pos_line("19:34:18.749") + '\n');
    CHECK(refusal([&] { read_pos(comment); }) ==
          comment.string() + ":3: comment line after the first data line");
    const fs::path blank = dir.write("blank.pos", pos_header + pos_line("19:34:18.499") + "\n\n" +
                                                      pos_line("19:34:18.749") + '\n');
    CHECK(refusal([&] { read_pos(blank); }) == blank.string() + ":3: blank line before line 4");
  }

  TEST_CASE(
      "An IMU line truncated in the middle of the row, or with a field too many, is refused as a "
      "field-count error on its line") {
    const scratch_dir dir("imu_field_count");
    const std::string full = imu_line("100.01");
    const fs::path truncated =
        dir.write("imu.csv", imu_line("100.00") + '\n' + imu_line("100.005") + '\n' +
                                 full.substr(0, 30) + '\n' + imu_line("100.02") + '\n');
    CHECK(refusal([&] { read_imu(truncated); }) ==
          truncated.string() + ":3: 4 fields, expected 11");
    const fs::path cut_last = dir.write("cut_last.csv", imu_line("100.00") + '\n' + "100.01,0.1");
    CHECK(refusal([&] { read_imu(cut_last); }) == cut_last.string() + ":2: 2 fields, expected 11");
    const fs::path extra = dir.write("extra.csv", imu_with_bad_field(11, "0.0,0.0"));
    CHECK(refusal([&] { read_imu(extra); }) == extra.string() + ":2: 12 fields, expected 11");
    const fs::path spaces = dir.write("spaces.csv", imu_line("1.0") + '\n' + "1.01 0.1 0.2\n");
    CHECK(refusal([&] { read_imu(spaces); }) == spaces.string() + ":2: 1 field, expected 11");
  }

  TEST_CASE(
      "An IMU field that is not completely a finite number is refused, naming the field, in the "
      "ignored columns 7-10 too") {
    const scratch_dir dir("imu_numbers");
    const auto message = [&](const std::string& name, int number, const std::string& value) {
      const fs::path file = dir.write(name, imu_with_bad_field(number, value));
      const std::string m = refusal([&] { read_imu(file); });
      const std::string prefix = file.string() + ":2: ";
      return m.starts_with(prefix) ? m.substr(prefix.size()) : m;
    };
    CHECK(message("abc.csv", 3, "abc") == "field 3 (accel y) is not a number: \"abc\"");
    CHECK(message("suffix.csv", 5, "1.0x") == "field 5 (gyro x) is not a number: \"1.0x\"");
    CHECK(message("empty.csv", 2, "") == "field 2 (accel x) is not a number: \"\"");
    CHECK(message("space.csv", 7, " 0.1") == "field 7 (gyro z) is not a number: \" 0.1\"");
    CHECK(message("nan.csv", 3, "nan") == "field 3 (accel y) is not finite");
    CHECK(message("inf.csv", 1, "inf") == "field 1 (time) is not finite");
    CHECK(message("ignored_nan.csv", 10, "NaN") == "field 10 (unused) is not finite");
    CHECK(message("ignored_text.csv", 8, "x") == "field 8 (unused) is not a number: \"x\"");
  }

  TEST_CASE("An IMU time that goes back or repeats the previous line's is refused") {
    const scratch_dir dir("imu_time_order");
    const fs::path back = dir.write("back.csv", imu_with_bad_field(1, "99.99"));
    CHECK(refusal([&] { read_imu(back); }) ==
          back.string() + ":2: time 99.99 s is not after the previous line's 100 s");
    const fs::path repeat = dir.write("repeat.csv", imu_line("1752003261.8540001") + '\n' +
                                                        imu_line("1752003261.8640029") + '\n' +
                                                        imu_line("1752003261.8640029") + '\n');
    CHECK(refusal([&] { read_imu(repeat); }) ==
          repeat.string() +
              ":3: time 1752003261.864003 s is not after the previous line's 1752003261.864003 s");
  }

  TEST_CASE(
      "A file that cannot be opened is refused with the reason, and an empty file or a .pos file "
      "of nothing but its header as having no data lines") {
    const scratch_dir dir("files");
    // The reason is the system's text for errno: "No such file or directory" here.
    const fs::path missing = dir.path / "missing.pos";
    CHECK(refusal([&] { read_pos(missing); }) ==
          missing.string() + ": cannot open (" + std::generic_category().message(ENOENT) + ')');
    const fs::path missing_imu = dir.path / "missing.csv";
    CHECK(refusal([&] { read_imu(missing_imu); }) ==
          missing_imu.string() + ": cannot open (" + std::generic_category().message(ENOENT) + ')');
    CHECK(refusal([&] { read_imu(dir.path); }) ==
          dir.path.string() + ": cannot open (is a directory)");
    const fs::path empty_pos = dir.write("empty.pos", "");
    CHECK(refusal([&] { read_pos(empty_pos); }) == empty_pos.string() + ": no data lines");
    const fs::path empty_imu = dir.write("empty.csv", "");
    CHECK(refusal([&] { read_imu(empty_imu); }) == empty_imu.string() + ": no data lines");
    const fs::path header_only = dir.write("header.pos", pos_header);
    CHECK(refusal([&] { read_pos(header_only); }) == header_only.string() + ": no data lines");
    const fs::path blank_imu = dir.write("blank.csv", "\n\n");
    CHECK(refusal([&] { read_imu(blank_imu); }) == blank_imu.string() + ": no data lines");
  }

  TEST_CASE(
      "find_recording refuses a directory without exactly one gnss_*.pos and one imu_*.csv, "
      "naming what it found, and a path that is not a directory") {
    const scratch_dir dir("find");
    dir.write("imu_1.csv", imu_line("1.0") + '\n');
    dir.write("notes.pos", "");
    CHECK(refusal([&] { find_recording(dir.path); }) ==
          dir.path.string() + ": expected exactly one gnss_*.pos, found none");
    dir.write("gnss_1.pos", "");
    dir.write("gnss_2.pos", "");
    CHECK(refusal([&] { find_recording(dir.path); }) ==
          dir.path.string() + ": expected exactly one gnss_*.pos, found 2: gnss_1.pos, gnss_2.pos");
    fs::remove(dir.path / "gnss_2.pos");
    fs::remove(dir.path / "imu_1.csv");
    fs::create_directory(dir.path / "imu_dir.csv");  // a directory is not a recording file
    CHECK(refusal([&] { find_recording(dir.path); }) ==
          dir.path.string() + ": expected exactly one imu_*.csv, found none");
    dir.write("imu_1.csv", imu_line("1.0") + '\n');
    const auto found = find_recording(dir.path);
    CHECK(found.pos == dir.path / "gnss_1.pos");
    CHECK(found.imu == dir.path / "imu_1.csv");
    const fs::path nowhere = dir.path / "nowhere";
    CHECK(refusal([&] { find_recording(nowhere); }) == nowhere.string() + ": not a directory");
  }
}
