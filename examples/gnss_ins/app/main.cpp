// SPDX-License-Identifier: MIT
// kf-gnss-ins: kf's four filters as a loosely coupled GNSS/INS on the real recordings of
// data/gnss-imu/ (a car drive and a walk), scored by the data card's standard test of simulated
// GNSS outages. docs/gnss-ins.md describes the system and its results; examples/gnss_ins/README.md
// how to run it and what it writes.
//
//   kf-gnss-ins --data drive --filter all --smooth --out results/gnss-drive
//
// Exit status: 0 done; 2 a bad command line, an unreadable recording (the message names the file
// and line) or an unusable output folder, with nothing written; 1 a filter that could not go on.
#include <unistd.h>

#include <CLI/CLI.hpp>
#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <exception>
#include <filesystem>
#include <fstream>
#include <future>
#include <kf/version.hpp>
#include <map>
#include <mutex>
#include <nlohmann/json.hpp>
#include <sstream>
#include <string>
#include <vector>

#include "common/result_folder.hpp"
#include "gnss_ins/app/report.hpp"
#include "gnss_ins/app/usage_error.hpp"
#include "gnss_ins/data/readers.hpp"
#include "gnss_ins/data/recording.hpp"
#include "gnss_ins/runs/pass.hpp"
#include "gnss_ins/runs/run_filter.hpp"

#ifndef KF_GNSS_DATA_DIR
#error \
    "KF_GNSS_DATA_DIR must name data/gnss-imu of the source tree (examples/gnss_ins/CMakeLists.txt)"
#endif

namespace {

using namespace gnss_ins;

/// "standard", "none", or windows "START:LENGTH,START:LENGTH,..." in seconds from the first
/// epoch.
std::vector<runs::outage> parse_outages(const std::string& text, const data::recording& r) {
  if (text == "standard") return runs::standard_outages(r);
  if (text == "none") return {};
  std::vector<runs::outage> out;
  std::stringstream list(text);
  std::string item;
  while (std::getline(list, item, ',')) {
    const auto colon = item.find(':');
    double start = 0, length = 0;
    try {
      if (colon == std::string::npos) throw std::invalid_argument("no colon");
      std::size_t used = 0;
      start = std::stod(item.substr(0, colon), &used);
      if (used != colon) throw std::invalid_argument("trailing text");
      const std::string rest = item.substr(colon + 1);
      length = std::stod(rest, &used);
      if (used != rest.size()) throw std::invalid_argument("trailing text");
    } catch (const std::exception&) {
      throw app::usage_error("--outages: \"" + item +
                             "\" is not START:LENGTH (seconds from the first GNSS epoch)");
    }
    if (!(start >= 0) || !(length > 0) || !std::isfinite(start + length))
      throw app::usage_error("--outages: \"" + item + "\" needs START ≥ 0 and LENGTH > 0");
    if (!out.empty() && start < out.back().end_s)
      throw app::usage_error("--outages: \"" + item + "\" overlaps or precedes the one before");
    out.push_back({start, start + length});
  }
  if (out.empty()) throw app::usage_error("--outages: give standard, none or START:LENGTH,...");
  return out;
}

/// The progress of the filters' passes on stderr: a bar redrawn in place on a terminal, and
/// otherwise (a log, a pipe, CTest) one line per filter at each tenth of the recording, so that a
/// long run in the background still says how far it is (a pass takes seconds, so a tenth comes
/// well within 30 s).
class progress {
 public:
  explicit progress(std::vector<std::string> filters)
      : filters_(std::move(filters)),
        done_(filters_.size(), 0.0),
        reported_(filters_.size(), 0),
        tty_(::isatty(STDERR_FILENO) == 1) {}

  void report(std::size_t i, double fraction) {
    const std::lock_guard<std::mutex> lock(mutex_);
    done_[i] = fraction;
    if (tty_) {
      std::string line;
      for (std::size_t k = 0; k < filters_.size(); ++k) {
        char part[64];
        std::snprintf(part, sizeof part, "%s %3.0f%%  ", filters_[k].c_str(), 100 * done_[k]);
        line += part;
      }
      std::fprintf(stderr, "\r  %s", line.c_str());
    } else {
      const int tenth = static_cast<int>(fraction * 10 + 1e-9);
      if (tenth > reported_[i]) {
        reported_[i] = tenth;
        std::fprintf(stderr, "  %s: %d %% of the recording\n", filters_[i].c_str(), 10 * tenth);
      }
    }
    std::fflush(stderr);
  }
  void finish() {
    if (tty_) std::fprintf(stderr, "\r\033[K");
  }

 private:
  std::vector<std::string> filters_;
  std::vector<double> done_;
  std::vector<int> reported_;
  bool tty_;
  std::mutex mutex_;
};

int run(int argc, char** argv) {
  CLI::App cli{
      "kf-gnss-ins: kf's four filters as a GNSS/INS on real recordings (docs/gnss-ins.md)"};
  std::string data_arg = "drive", setup_arg, filter_arg = "all", outages_arg = "standard", out_arg;
  bool smooth = false, force = false, no_nhc = false, no_velocity = false, scale_factors = false;
  double noise_factor = 0;
  cli.add_option("--data", data_arg,
                 "drive, walk (data/gnss-imu/), or a folder with one gnss_*.pos and one imu_*.csv")
      ->capture_default_str();
  cli.add_option("--setup", setup_arg,
                 "drive or walk: the mounting, time offset, lever arm and noise of a --data folder "
                 "(default: the --data name's own, drive for a folder)");
  cli.add_option("--filter", filter_arg, "ekf, ukf, sr-ekf, sr-ukf or all")->capture_default_str();
  cli.add_option("--outages", outages_arg,
                 "standard (the data card's test), none, or START:LENGTH,... in s from the first "
                 "GNSS epoch")
      ->capture_default_str();
  cli.add_flag("--smooth", smooth, "also run the RTS smoother over the whole recording");
  cli.add_option("--out", out_arg, "the results folder (created; see --force)")->required();
  cli.add_flag("--force", force, "replace an existing results folder");
  cli.add_flag("--no-nhc", no_nhc, "do not fuse the car's non-holonomic constraint");
  cli.add_flag("--no-velocity", no_velocity, "fuse the GNSS positions only");
  cli.add_option("--noise-factor", noise_factor,
                 "the white noises' densities as multiples of the data card's (default: the "
                 "setup's, docs/gnss-ins.md \"Tuning\")");
  cli.add_flag("--scale-factors", scale_factors,
               "also estimate the accelerometers' and gyros' scale factor errors (21 errors)");
  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    std::printf("%s", cli.help().c_str());
    return 0;
  } catch (const CLI::ParseError& e) {
    // One line, like every other refusal (CLI11's own report adds a second).
    throw app::usage_error(e.what());
  }
  if (cli.count("--noise-factor") && !(noise_factor > 0 && std::isfinite(noise_factor)))
    throw app::usage_error("--noise-factor " + std::to_string(noise_factor) +
                           ": must be a positive number");

  if (scale_factors && !runs::scale_factors_built())
    throw app::usage_error(runs::scale_factors_not_built().what());

  std::vector<std::string> filters;
  if (filter_arg == "all") {
    filters.assign(runs::filter_names.begin(), runs::filter_names.end());
  } else if (std::find(runs::filter_names.begin(), runs::filter_names.end(), filter_arg) !=
             runs::filter_names.end()) {
    filters.push_back(filter_arg);
  } else {
    throw app::usage_error("--filter " + filter_arg + ": choose ekf, ukf, sr-ekf, sr-ukf or all");
  }

  // The recording, read and checked before anything is written.
  const std::filesystem::path data_root = KF_GNSS_DATA_DIR;
  std::filesystem::path dir;
  std::string setup_name = setup_arg;
  if (data_arg == "drive" || data_arg == "walk") {
    dir = data_root / (data_arg == "drive" ? "drive_0708" : "walk_0827");
    if (setup_name.empty()) setup_name = data_arg;
  } else {
    dir = data_arg;
    if (setup_name.empty()) setup_name = "drive";
  }
  if (setup_name != "drive" && setup_name != "walk")
    throw app::usage_error("--setup " + setup_name + ": choose drive or walk");
  data::setup config = setup_name == "drive" ? data::drive_setup() : data::walk_setup();
  if (noise_factor > 0) config.white_noise_factor = noise_factor;
  data::recording recording;
  try {
    recording = data::load(dir, config);
  } catch (const data::read_error& e) {
    throw app::usage_error(e.what());
  }

  runs::pass_options options;
  options.outages = parse_outages(outages_arg, recording);
  options.smooth = smooth;
  options.non_holonomic = !no_nhc;
  options.fuse_velocity = !no_velocity;
  options.scale_factors = scale_factors;

  kf_examples::result_folder folder(out_arg, force);
  std::fprintf(stderr, "kf-gnss-ins: %s (%zu GNSS epochs, %zu IMU samples, %zu outages), %s%s\n",
               dir.string().c_str(), recording.gnss.size(), recording.imu.size(),
               options.outages.size(), filter_arg.c_str(), smooth ? ", smoothed" : "");

  // The filters run in parallel, each on its own copy of the options (its progress callback).
  progress bar(filters);
  std::vector<std::future<runs::pass_result>> running;
  for (std::size_t i = 0; i < filters.size(); ++i) {
    runs::pass_options mine = options;
    mine.progress = [&bar, i](double f) { bar.report(i, f); };
    mine.budget = filters[i] == "ekf";  // the EKF's own error budget of each outage
    running.push_back(std::async(std::launch::async, [&recording, name = filters[i], mine] {
      return runs::run_filter(name, recording, mine);
    }));
  }
  std::vector<runs::pass_result> passes;
  std::string failure;
  for (auto& r : running) {
    try {
      passes.push_back(r.get());
    } catch (const std::exception& e) {
      failure += std::string(failure.empty() ? "" : "; ") + e.what();
    }
  }
  bar.finish();
  if (!failure.empty()) {
    std::fprintf(stderr, "kf-gnss-ins: %s (nothing written)\n", failure.c_str());
    return 1;
  }

  nlohmann::json summary;
  summary["app"] = "kf-gnss-ins";
  summary["kf_version"] = kf::version;
  summary["data"] = data_arg == "drive" || data_arg == "walk" ? data_arg : dir.filename().string();
  summary["setup"] = {{"name", config.name},
                      {"imu_time_offset_s", config.imu_time_offset_s},
                      {"white_noise_factor", config.white_noise_factor},
                      {"non_holonomic", config.car && options.non_holonomic},
                      {"gnss_velocity", options.fuse_velocity},
                      {"scale_factors", options.scale_factors}};
  const data::still_noise still =
      data::measure_still_noise(recording.imu, config.still, options.imu_bandwidth_hz);
  summary["setup"]["still_noise"] = {
      {"span_s", still.span_s},
      {"gyro_white", still.gyro_white},
      {"accel_white", still.accel_white},
      {"gyro_white_over_card", still.gyro_white / config.noise.gyro_white},
      {"accel_white_over_card", still.accel_white / config.noise.accel_white}};
  summary["files"] = {recording.files.pos.filename().string(),
                      recording.files.imu.filename().string()};
  nlohmann::json windows = nlohmann::json::array();
  for (const runs::outage& o : options.outages)
    windows.push_back({{"start_s", o.start_s}, {"end_s", o.end_s}});
  summary["outages"] = windows;
  summary["results"] = nlohmann::json::array();
  for (const runs::pass_result& p : passes) {
    summary["results"].push_back(app::result_json(p, recording, options.outages));
    app::write_track(folder.path("track_" + p.filter + ".csv"), p.causal, recording, p.chart);
    app::write_pos(folder.path("solution_" + p.filter + ".pos"), p.causal, recording, p.chart,
                   p.filter, false);
    if (!p.smoothed.empty()) {
      app::write_track(folder.path("track_" + p.filter + "_smoothed.csv"), p.smoothed, recording,
                       p.chart);
      app::write_pos(folder.path("solution_" + p.filter + "_smoothed.pos"), p.smoothed, recording,
                     p.chart, p.filter, true);
    }
  }
  {
    const std::filesystem::path file = folder.path("summary.json");
    std::ofstream out(file);
    out << summary.dump(2) << "\n";
    app::check_written(out, file);
  }
  folder.commit();

  for (const auto& r : summary["results"]) {
    std::printf(
        "%-7s outage end error median %6.2f m, max %6.2f m, %d of %zu inside 3 sigma; "
        "outside outages RMS %.3f m; %.2f s\n",
        r["filter"].get<std::string>().c_str(), r["median_end_horizontal_m"].get<double>(),
        r["max_end_horizontal_m"].get<double>(), r["inside_3sigma"].get<int>(), r["outages"].size(),
        r["rms_horizontal_outside_m"].get<double>(), r["wall_time_s"].get<double>());
    if (r.contains("smoothed"))
      std::printf(
          "        smoothed: outage end median %.3f m, largest error during an outage: "
          "median %.3f m\n",
          r["smoothed"]["median_end_horizontal_m"].get<double>(),
          r["smoothed"]["median_max_horizontal_m"].get<double>());
  }
  std::printf("wrote %s\n", out_arg.c_str());
  return 0;
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const app::usage_error& e) {
    std::fprintf(stderr, "kf-gnss-ins: %s\n", e.what());
    return 2;
  } catch (const kf_examples::folder_error& e) {
    std::fprintf(stderr, "kf-gnss-ins: %s\n", e.what());
    return 2;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "kf-gnss-ins: %s\n", e.what());
    return 1;
  }
}
