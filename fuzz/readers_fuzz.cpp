// SPDX-License-Identifier: MIT
// libFuzzer target: kf-gnss-ins's strict readers of real recordings (examples/gnss_ins/data/
// readers.hpp) on arbitrary text. The first byte picks the reader (even: the RTKLIB .pos file,
// odd: the IMU .csv); the rest is the file's text. The contract checked on every input:
// - the reader returns or throws gnss_ins::data::read_error, nothing else, and never crashes;
// - a read_error names the file and, for a bad line, the 1-based line: "fuzz.pos:7: ..." with
//   7 a line the text has, or "fuzz.pos: ..." for the file as a whole;
// - what it returns is what its documentation promises: every value finite, the times strictly
//   increasing, and for .pos the latitude, longitude, fix quality, satellite count and sigmas in
//   their ranges.
#include <algorithm>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <string>
#include <string_view>

#include "gnss_ins/data/readers.hpp"

namespace {

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "readers_fuzz: contract violated: %s\n", what);
    std::abort();
  }
}

/// "NAME:LINE: ..." with 1 <= LINE <= the text's line count, or "NAME: ...".
void check_message(const std::string& message, const std::string& name, const std::string& text) {
  require(message.rfind(name + ":", 0) == 0, "the error does not start with the file's name");
  const std::string_view rest = std::string_view(message).substr(name.size() + 1);
  if (!rest.empty() && rest[0] == ' ') return;  // the file as a whole
  std::size_t digits = 0;
  long long line = 0;
  while (digits < rest.size() && rest[digits] >= '0' && rest[digits] <= '9' && digits < 18)
    line = line * 10 + (rest[digits++] - '0');
  require(digits > 0 && digits < rest.size() && rest[digits] == ':',
          "the error names neither the file alone nor a line of it");
  const long long lines = static_cast<long long>(std::count(text.begin(), text.end(), '\n')) + 1;
  require(line >= 1 && line <= lines, "the error names a line the text does not have");
}

void check_pos(const std::vector<gnss_ins::data::gnss_epoch>& epochs) {
  for (std::size_t k = 0; k < epochs.size(); ++k) {
    const auto& e = epochs[k];
    require(std::isfinite(e.t) && (k == 0 || e.t > epochs[k - 1].t), ".pos times not increasing");
    require(e.lat_deg >= -90 && e.lat_deg <= 90 && e.lon_deg >= -180 && e.lon_deg <= 180,
            ".pos latitude or longitude out of range");
    require(std::isfinite(e.height_m) && std::isfinite(e.vn) && std::isfinite(e.ve) &&
                std::isfinite(e.vu),
            ".pos value not finite");
    require(e.q >= 1 && e.q <= 6 && e.ns >= 0, ".pos fix quality or satellite count out of range");
    for (const double s : {e.sdn, e.sde, e.sdu, e.sdvn, e.sdve, e.sdvu})
      require(std::isfinite(s) && s >= 0, ".pos sigma negative or not finite");
  }
}

void check_imu(const std::vector<gnss_ins::data::imu_sample>& samples) {
  for (std::size_t k = 0; k < samples.size(); ++k) {
    const auto& s = samples[k];
    require(std::isfinite(s.t) && (k == 0 || s.t > samples[k - 1].t), "IMU times not increasing");
    for (int i = 0; i < 3; ++i)
      require(std::isfinite(s.accel_g[static_cast<std::size_t>(i)]) &&
                  std::isfinite(s.gyro_rad_s[static_cast<std::size_t>(i)]),
              "IMU value not finite");
  }
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  if (size == 0) return 0;
  const bool pos = (data[0] & 1) == 0;
  const std::string text(reinterpret_cast<const char*>(data + 1), size - 1);
  const std::string name = pos ? "fuzz.pos" : "fuzz.csv";
  try {
    if (pos)
      check_pos(gnss_ins::data::parse_pos(text, name));
    else
      check_imu(gnss_ins::data::parse_imu(text, name));
  } catch (const gnss_ins::data::read_error& e) {
    check_message(e.what(), name, text);
  }
  return 0;
}
