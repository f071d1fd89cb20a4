// SPDX-License-Identifier: MIT
// The command line of kf-hydrofoil (CLI11): which scenario, which filters, how many Monte Carlo
// runs, the sensitivity switches (speed log, F variant, sigma_hm, sensor reading), the GNSS faults
// and the NIS gate, the shard of a campaign split over machines and the output folder; or
// `merge SHARD_DIR...`, which combines the shards. Every bad input becomes one usage_error with
// one clear sentence; main exits 2 on it.
#pragma once

#include <CLI/CLI.hpp>
#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <filesystem>
#include <iterator>
#include <limits>
#include <optional>
#include <ostream>
#include <sstream>
#include <stdexcept>
#include <string>
#include <system_error>
#include <thread>
#include <variant>
#include <vector>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/runs/campaign.hpp"
#include "hydrofoil/runs/filter_id.hpp"
#include "hydrofoil/runs/names.hpp"
#include "hydrofoil/runs/usage_error.hpp"
#include "hydrofoil/sim/faults.hpp"
#include "hydrofoil/sim/scenario.hpp"
#include "hydrofoil/spec/constants.hpp"
#include "hydrofoil/spec/sensor_table.hpp"

namespace hydrofoil::app {

/// The largest position jump --gnss-jump accepts, either way [m].
inline constexpr double max_jump_m = 100000.0;

/// Highest constant speed accepted by --scenario const:U (the FAST cruise is 18 m/s).
inline constexpr double max_constant_speed = 30.0;
/// Lowest constant speed accepted by --scenario const:U: half the spec's slowest sweep point
/// (0.2 m/s). The angle of attack is atan2 of the body velocity's components, so as U goes to 0
/// it is set by the velocity noise rather than the boat, and at U = 1e-300 it is meaningless.
inline constexpr double min_constant_speed = 0.1;

/// The --sigma-hm range: from 1 mm (the pseudo-measurement's R = σ² far below the sensors' own
/// noise, which keeps its square well inside double) to 1 km (the height effectively free);
/// docs/hydrofoil.md's sensitivity runs 0.1 ... 50 m.
inline constexpr double min_sigma_hm = 1e-3;
inline constexpr double max_sigma_hm = 1e3;

/// --threads above this many per core is refused: more only adds switching, and a SIGINT is then
/// honoured late.
inline constexpr unsigned max_threads_per_core = 4;

/// Everything the command line decides: the campaign (what is computed) and how this invocation
/// runs it (threads, budget, shard, output folder).
struct app_options : campaign {
  unsigned threads = 1;
  bool budget = false;              ///< --budget: also write budget.json (runs/budget.hpp)
  std::optional<shard_spec> shard;  ///< only this slice of the runs (--shard i/n)
  std::filesystem::path out = "out";
  bool force = false;  ///< --force: replace an existing --out folder (otherwise refused)
};

/// `kf-hydrofoil merge SHARD_DIR... --out DIR`: the shard folders of one campaign.
struct merge_options {
  std::vector<std::filesystem::path> shards;
  std::filesystem::path out = "out";
  bool force = false;  ///< --force: replace an existing --out folder
};

/// `--resume DIR [--threads N]`: continue the Monte Carlo that was interrupted writing into DIR,
/// from the journal of its finished runs (kept in DIR's hidden staging folder); every other option
/// comes from the journal.
struct resume_options {
  std::filesystem::path out;
  unsigned threads = 1;  ///< --threads, resolved (0: all cores)
};

/// What one invocation does: a run (the whole Monte Carlo or one shard of it), a merge, or the
/// resumption of an interrupted run.
using invocation = std::variant<app_options, merge_options, resume_options>;

/// The options that decide the numbers of a Monte Carlo, as a canonical command line (no
/// --threads, --budget, --shard or --out, which do not): the shards of one campaign must agree on
/// it, and merge parses it back to rebuild the cases (campaign_from_args).
inline std::vector<std::string> canonical_args(const campaign& o) {
  std::vector<std::string> a;
  if (o.sweep) {
    a.push_back("--sweep");
  } else {
    a.insert(a.end(), {"--scenario", name(o.trajectory)});
    if (o.speed_log) a.push_back("--speed-log");
  }
  std::string filters;
  for (filter_id f : o.filters) filters += (filters.empty() ? "" : ",") + name(f);
  a.insert(a.end(), {"--filter", filters, "--runs", std::to_string(o.runs), "--seed",
                     std::to_string(o.seed), "--F", name(o.F_variant), "--sigma-hm",
                     shortest(o.sigma_hm), "--reading", name(o.reading)});
  for (const gnss_outage& g : o.faults.outages) a.insert(a.end(), {"--gnss-outage", name(g)});
  for (const gnss_jump& j : o.faults.jumps) a.insert(a.end(), {"--gnss-jump", name(j)});
  if (o.gate_probability > 0) a.insert(a.end(), {"--gate", shortest(o.gate_probability)});
  return a;
}

/// A decimal number that is the whole of `text` (no blanks, no '+'), finite; nothing otherwise.
inline std::optional<double> parse_number(const std::string& text) {
  double v = 0;
  const char* b = text.data();
  const char* e = b + text.size();
  const auto [end, ec] = std::from_chars(b, e, v);
  if (text.empty() || ec != std::errc{} || end != e || !std::isfinite(v)) return std::nullopt;
  return v;
}

/// A whole number written in decimal digits only, the whole of `text` (no sign, blank, "0x" or
/// exponent), below 2⁶³; nothing otherwise (so "0x10", "1e3", "" and "-2" are not numbers).
inline std::optional<long long> parse_whole(const std::string& text) {
  if (text.empty() || text.size() > 18) return std::nullopt;
  for (char c : text)
    if (c < '0' || c > '9') return std::nullopt;
  long long v = 0;
  const auto [end, ec] = std::from_chars(text.data(), text.data() + text.size(), v);
  if (ec != std::errc{} || end != text.data() + text.size()) return std::nullopt;
  return v;
}

/// The edit distance between two option names (for "did you mean").
inline std::size_t edit_distance(const std::string& a, const std::string& b) {
  std::vector<std::size_t> row(b.size() + 1);
  for (std::size_t j = 0; j <= b.size(); ++j) row[j] = j;
  for (std::size_t i = 1; i <= a.size(); ++i) {
    std::size_t diagonal = row[0];
    row[0] = i;
    for (std::size_t j = 1; j <= b.size(); ++j) {
      const std::size_t up = row[j];
      row[j] = std::min({row[j] + 1, row[j - 1] + 1, diagonal + (a[i - 1] == b[j - 1] ? 0 : 1)});
      diagonal = up;
    }
  }
  return row[b.size()];
}

/// " (did you mean --NAME?)" for the option of `app` nearest to `given`, when one is within two
/// edits or `given` is the start of exactly one; "" otherwise.
inline std::string did_you_mean(const CLI::App& app, const std::string& given) {
  std::string key = given.substr(0, given.find('='));
  std::string best;
  std::size_t best_distance = 3, prefixed = 0;
  std::string prefix_match;
  for (const CLI::Option* opt : app.get_options()) {
    for (const std::string& n : opt->get_lnames()) {
      const std::string candidate = "--" + n;
      const std::size_t d = edit_distance(key, candidate);
      if (d < best_distance) best_distance = d, best = candidate;
      if (key.size() > 2 && candidate.rfind(key, 0) == 0) ++prefixed, prefix_match = candidate;
    }
  }
  if (best.empty() && prefixed == 1) best = prefix_match;
  return best.empty() ? "" : " (did you mean " + best + "?)";
}

/// The numbers of "a:b:…" (exactly `count` of them); nothing when the text is not that.
inline std::optional<std::vector<double>> parse_fields(const std::string& text, std::size_t count) {
  std::vector<double> v;
  std::size_t begin = 0;
  for (;;) {
    const std::size_t colon = text.find(':', begin);
    const std::optional<double> x = parse_number(text.substr(begin, colon - begin));
    if (!x) return std::nullopt;
    v.push_back(*x);
    if (colon == std::string::npos) break;
    begin = colon + 1;
  }
  if (v.size() != count) return std::nullopt;
  return v;
}

/// The window START:DURATION of a fault option: START in [0, T_end), DURATION > 0 (seconds).
inline fault_window check_window(const std::string& option, const std::string& text, double start,
                                 double duration) {
  const std::string what = option + " " + text + ": ";
  if (start < 0) throw usage_error(what + "START must be 0 s or later");
  if (start >= T_end)
    throw usage_error(what + "START must be before the end of the run (" + shortest(T_end) + " s)");
  if (duration <= 0) throw usage_error(what + "DURATION must be positive");
  return {start, duration};
}

/// "START:DURATION" (seconds): no GNSS fix at the epochs START <= t < START + DURATION.
inline gnss_outage parse_outage(const std::string& text) {
  const auto f = parse_fields(text, 2);
  if (!f)
    throw usage_error("--gnss-outage " + text +
                      ": use START:DURATION, two numbers of seconds (e.g. 400:30)");
  return {check_window("--gnss-outage", text, (*f)[0], (*f)[1])};
}

/// "START:DURATION:METERS": the position fixes of those epochs offset METERS to the north.
inline gnss_jump parse_jump(const std::string& text) {
  const auto f = parse_fields(text, 3);
  if (!f)
    throw usage_error("--gnss-jump " + text +
                      ": use START:DURATION:METERS, seconds and metres north (e.g. 600:60:500)");
  const double m = (*f)[2];
  if (m == 0 || std::abs(m) > max_jump_m)
    throw usage_error("--gnss-jump " + text + ": METERS must be non-zero and at most " +
                      std::to_string(static_cast<int>(max_jump_m)) +
                      " m either way (positive north)");
  return {check_window("--gnss-jump", text, (*f)[0], (*f)[1]), m};
}

/// --gate P: a probability 0 < P < 1.
inline double parse_gate(const std::string& text) {
  const std::optional<double> p = parse_number(text);
  if (!p || !(*p > 0 && *p < 1))
    throw usage_error("--gate " + text +
                      ": use a probability P with 0 < P < 1, e.g. 0.999 (leave --gate out for no "
                      "gate)");
  return *p;
}

/// "i/n" with decimal integers 0 <= i < n (0-based, as SLURM_ARRAY_TASK_ID of --array=0-(n-1)).
inline shard_spec parse_shard(const std::string& text) {
  const std::string hint = "--shard " + text +
                           ": use i/n with whole numbers 0 <= i < n (0-based: the shards of a "
                           "campaign are 0/n ... (n-1)/n)";
  const std::size_t slash = text.find('/');
  if (slash == std::string::npos) throw usage_error(hint);
  auto number = [&](const std::string& digits) {
    int v = -1;
    const char* b = digits.data();
    const char* e = b + digits.size();
    const auto [end, ec] = std::from_chars(b, e, v);
    if (digits.empty() || digits[0] == '+' || digits[0] == '-' || ec != std::errc{} || end != e)
      throw usage_error(hint);
    return v;
  };
  const shard_spec s{number(text.substr(0, slash)), number(text.substr(slash + 1))};
  if (!(s.count >= 1 && s.index >= 0 && s.index < s.count)) throw usage_error(hint);
  return s;
}

/// "fast", "slow" or "const:U" with min_constant_speed <= U <= max_constant_speed.
inline scenario parse_scenario(const std::string& text) {
  if (text == "fast") return scenario::fast();
  if (text == "slow") return scenario::slow();
  const std::string prefix = "const:";
  if (text.rfind(prefix, 0) == 0) {
    const std::string number = text.substr(prefix.size());
    double U = 0;
    const auto [end, ec] = std::from_chars(number.data(), number.data() + number.size(), U);
    if (ec != std::errc{} || end != number.data() + number.size() || number.empty())
      throw usage_error("--scenario " + text + ": the speed after 'const:' is not a number");
    if (!(U >= min_constant_speed && U <= max_constant_speed))
      throw usage_error("--scenario " + text + ": the constant speed must lie in [0.1, " +
                        std::to_string(static_cast<int>(max_constant_speed)) +
                        "] m/s (below it the angle of attack is set by the velocity noise, and "
                        "it is undefined at rest)");
    return scenario::constant_speed(U);
  }
  throw usage_error("unknown scenario '" + text + "': use fast, slow or const:U (U in m/s)");
}

/// Parses argv. Returns nothing when --help was asked (the help is printed on `out`); throws
/// usage_error for anything it cannot accept.
inline std::optional<invocation> parse_command_line(int argc, const char* const* argv,
                                                    std::ostream& out) {
  CLI::App cli{
      "kf-hydrofoil: the 13-state AHRS/INS of a hydrofoil aided by GNSS (spec "
      "docs/spec/hydrofoil-ahrs.md), run by the article's filter or kf's EKF, UKF, SR-EKF, "
      "SR-UKF; writes summary.json, 1 Hz CSV time series and sweep.json into --out. "
      "With --shard i/n it runs one slice of the runs and writes shard.json; "
      "'kf-hydrofoil merge' combines the shards.",
      "kf-hydrofoil"};
  std::string scenario_text = "fast", F_text = "coupled", reading_text = "A";
  std::vector<std::string> filter_texts{"article"};
  std::string out_text = "out";
  std::string runs_text = "1", threads_text = "0";
  std::string seed_text = "1";
  std::string shard_text;
  std::vector<std::string> outage_texts, jump_texts;
  std::string gate_text;
  app_options o;
  merge_options m;

  auto* scenario_opt = cli.add_option("--scenario", scenario_text,
                                      "fast (take-off, 3 turns, landing), slow (0.5 m/s) or "
                                      "const:U (constant speed U m/s)")
                           ->capture_default_str();
  cli.add_option("--filter", filter_texts,
                 "article, ekf, ukf, sr-ekf, sr-ukf or all; a comma-separated list runs several")
      ->allow_extra_args(false)  // one word per --filter, split at commas below (CLI11's own
                                 // delimiter would take `--filter , --out X`'s --out as a name)
      ->capture_default_str();
  auto* log_opt =
      cli.add_flag("--speed-log", o.speed_log, "add the speed log (ЛАГ) to the 1 Hz update");
  cli.add_option("--runs", runs_text,
                 "Monte Carlo runs over the seeds seed, seed+1, ... (1 ... "
                 "100000)")
      ->capture_default_str();
  cli.add_option("--seed", seed_text, "first seed (0 ... 2^64 - 1)")->capture_default_str();
  cli.add_flag("--sweep", o.sweep,
               "constant-speed sweep (U = 0.2 ... 18 m/s, without and with the log): sweep.json")
      ->excludes(scenario_opt)
      ->excludes(log_opt);
  cli.add_option("--F", F_text, "error model: coupled (roll-formula coupling) or literal")
      ->capture_default_str();
  cli.add_option("--sigma-hm", o.sigma_hm, "height pseudo-measurement sigma [m]")
      ->capture_default_str();
  cli.add_option("--reading", reading_text,
                 "sensor table reading: A (noise column = density) or B (per-sample sigma)")
      ->capture_default_str();
  cli.add_option("--gnss-outage", outage_texts,
                 "no GNSS fix at the epochs START <= t < START + DURATION (seconds); the height "
                 "pseudo-measurement goes on alone; repeatable")
      ->type_name("START:DURATION")
      ->allow_extra_args(false);
  cli.add_option("--gnss-jump", jump_texts,
                 "the GNSS position fixes of the epochs START <= t < START + DURATION offset "
                 "METERS to the north (negative: south); repeatable")
      ->type_name("START:DURATION:METERS")
      ->allow_extra_args(false);
  cli.add_option("--gate", gate_text,
                 "NIS gate of every update: reject it when its NIS exceeds the P-quantile of "
                 "chi-square (0 < P < 1, e.g. 0.999); default: no gate")
      ->type_name("P");
  cli.add_option("--threads", threads_text,
                 "worker threads: 0 for all cores, or 1 ... 4 x the cores")
      ->capture_default_str();
  auto* budget_opt = cli.add_flag(
      "--budget", o.budget,
      "also write budget.json: what sets the trim, height and AoA errors at the end of cruise "
      "(P0 parts, noise blocks, sensors), by linear covariance analysis along the truth");
  budget_opt->excludes("--sweep");
  cli.add_option("--shard", shard_text,
                 "i/n: run only the jobs j with j mod n == i (0 <= i < n) and write shard.json "
                 "for 'kf-hydrofoil merge'");
  cli.add_option("--out", out_text,
                 "output folder, written as one unit (a new folder; an existing one only with "
                 "--force)")
      ->capture_default_str();
  cli.add_flag("--force", o.force, "replace the --out folder if it exists (all of it, at the end)");
  std::string resume_text;
  auto* resume_opt =
      cli.add_option("--resume", resume_text,
                     "continue the Monte Carlo that was interrupted writing into DIR, from "
                     "its finished runs (kept beside DIR); only --threads may be given too")
          ->type_name("DIR");

  std::vector<std::string> shard_texts;
  std::string merge_out_text = "out";
  CLI::App* merge = cli.add_subcommand(
      "merge",
      "combine the shard folders of one campaign (every i/n, each once) into the summary.json, "
      "time series and sweep.json of the single-machine run");
  merge->add_option("DIR", shard_texts,
                    "the shard folders: the --out of every --shard i/n run of the campaign");
  merge
      ->add_option("--out", merge_out_text,
                   "output folder, written as one unit (a new folder; an existing one only with "
                   "--force)")
      ->capture_default_str();
  merge->add_flag("--force", m.force, "replace the --out folder if it exists");

  try {
    cli.parse(argc, argv);
  } catch (const CLI::CallForHelp&) {
    out << cli.help();
    return std::nullopt;
  } catch (const CLI::ExtrasError& e) {
    // An unknown option: name the nearest known one when there is one.
    std::string hint;
    for (int i = 1; i < argc && hint.empty(); ++i) {
      const std::string a = argv[i];
      if (a.rfind("--", 0) != 0) continue;
      const CLI::App& where = merge->parsed() ? *merge : cli;
      bool known = false;
      for (const CLI::Option* opt : where.get_options())
        for (const std::string& n : opt->get_lnames())
          known = known || a.substr(0, a.find('=')) == "--" + n;
      if (!known) hint = did_you_mean(where, a);
    }
    throw usage_error(std::string(e.what()) + hint);
  } catch (const CLI::ParseError& e) {
    throw usage_error(e.what());
  }

  if (merge->parsed()) {
    for (const CLI::Option* opt : cli.get_options()) {
      if (opt->count() == 0) continue;
      if (opt->get_name() == "--out" || opt->get_name() == "--force")
        throw usage_error("merge: give " + opt->get_name() +
                          " after merge (kf-hydrofoil merge DIR... --out DIR)");
      throw usage_error("merge takes the options of the shards from their shard.json: " +
                        opt->get_name() + " cannot be given with merge");
    }
    if (shard_texts.empty())
      throw usage_error(
          "merge: no shard folders given (kf-hydrofoil merge DIR... --out DIR, one folder per "
          "shard)");
    for (const std::string& t : shard_texts) {
      if (t.empty()) throw usage_error("merge: empty shard folder name");
      m.shards.emplace_back(t);
    }
    if (merge_out_text.empty()) throw usage_error("merge --out: empty folder name");
    m.out = merge_out_text;
    return m;
  }

  const auto resolved_threads = [&] {
    const unsigned cores = std::max(1u, std::thread::hardware_concurrency());
    const std::optional<long long> threads = parse_whole(threads_text);
    if (!threads || *threads > static_cast<long long>(max_threads_per_core * cores))
      throw usage_error("--threads '" + threads_text + "': use 0 for all cores, or 1 to " +
                        std::to_string(max_threads_per_core * cores) + " (" +
                        std::to_string(max_threads_per_core) + " x the " + std::to_string(cores) +
                        " cores)");
    return *threads == 0 ? cores : static_cast<unsigned>(*threads);
  };

  if (resume_opt->count() > 0) {
    for (const CLI::Option* opt : cli.get_options()) {
      if (opt->count() == 0 || opt == resume_opt || opt->get_name() == "--threads") continue;
      throw usage_error("--resume takes the options of the interrupted run from its journal: " +
                        opt->get_name() + " cannot be given with --resume");
    }
    if (resume_text.empty()) throw usage_error("--resume: empty folder name");
    resume_options r;
    r.out = resume_text;
    r.threads = resolved_threads();
    return r;
  }

  if (!o.sweep) o.trajectory = parse_scenario(scenario_text);

  o.filters.clear();
  std::vector<std::string> filter_names;
  for (const std::string& text : filter_texts) {
    std::size_t begin = 0;
    for (;;) {
      const std::size_t comma = text.find(',', begin);
      filter_names.push_back(text.substr(begin, comma - begin));
      if (comma == std::string::npos) break;
      begin = comma + 1;
    }
  }
  for (const std::string& t : filter_names) {
    if (t.empty())
      throw usage_error(
          "--filter: an empty name in the list; use article, ekf, ukf, sr-ekf, "
          "sr-ukf or all, separated by commas");
    if (t == "all") {
      o.filters.assign(std::begin(all_filters), std::end(all_filters));
      continue;
    }
    bool known = false;
    for (filter_id f : all_filters) {
      if (name(f) != t) continue;
      known = true;
      bool seen = false;
      for (filter_id g : o.filters) seen = seen || g == f;
      if (!seen) o.filters.push_back(f);
    }
    if (!known)
      throw usage_error("unknown filter '" + t + "': use article, ekf, ukf, sr-ekf, sr-ukf or all");
  }
  if (o.filters.empty()) throw usage_error("--filter: no filter given");

  {
    const std::optional<long long> runs = parse_whole(runs_text);
    if (!runs || *runs < 1 || *runs > 100000)
      throw usage_error("--runs '" + runs_text +
                        "': use a whole number of runs from 1 to 100000, in decimal digits");
    o.runs = static_cast<int>(*runs);
  }
  {
    const char* b = seed_text.data();
    const char* e = b + seed_text.size();
    const auto [end, ec] = std::from_chars(b, e, o.seed);
    bool digits = !seed_text.empty();
    for (char c : seed_text) digits = digits && c >= '0' && c <= '9';
    if (!digits || ec != std::errc{} || end != e)
      throw usage_error("--seed '" + seed_text +
                        "': use a whole number from 0 to 2^64 - 1, in decimal digits");
    if (o.seed > std::numeric_limits<std::uint64_t>::max() - static_cast<std::uint64_t>(o.runs))
      throw usage_error("--seed '" + seed_text + "': with --runs " + std::to_string(o.runs) +
                        " the seeds would pass 2^64 - 1 and wrap; use a smaller seed");
  }

  if (F_text == "coupled")
    o.F_variant = error_model::variant::coupled;
  else if (F_text == "literal")
    o.F_variant = error_model::variant::literal;
  else
    throw usage_error("--F " + F_text + ": use coupled or literal");
  if (o.F_variant == error_model::variant::literal)
    for (filter_id f : o.filters)
      if (f != filter_id::article)
        throw usage_error(
            "--F literal is an option of the article filter only (kf's filters "
            "differentiate their own model): use --filter article");

  if (reading_text == "A" || reading_text == "a")
    o.reading = sensor_table::reading::A;
  else if (reading_text == "B" || reading_text == "b")
    o.reading = sensor_table::reading::B;
  else
    throw usage_error("--reading " + reading_text + ": use A or B");

  if (!(std::isfinite(o.sigma_hm) && o.sigma_hm >= min_sigma_hm && o.sigma_hm <= max_sigma_hm))
    throw usage_error("--sigma-hm " + shortest(o.sigma_hm) + ": use a sigma from " +
                      shortest(min_sigma_hm) + " to " + shortest(max_sigma_hm) +
                      " m (its square is the pseudo-measurement's R)");

  for (const std::string& t : outage_texts) o.faults.outages.push_back(parse_outage(t));
  for (const std::string& t : jump_texts) o.faults.jumps.push_back(parse_jump(t));
  if (cli.count("--gate") > 0) o.gate_probability = parse_gate(gate_text);

  o.threads = resolved_threads();

  if (cli.count("--shard") > 0) o.shard = parse_shard(shard_text);
  if (o.budget && o.shard)
    throw usage_error("--budget is written by a whole run or a merge's own run, not by a shard");

  if (out_text.empty()) throw usage_error("--out: empty folder name");
  o.out = out_text;
  return o;
}

/// The campaign of a canonical command line (canonical_args read back, for a merge): nothing when
/// it is not that of a whole run (--help, merge, --shard); usage_error when it does not parse.
inline std::optional<campaign> campaign_from_args(const std::vector<std::string>& args) {
  std::vector<const char*> argv{"kf-hydrofoil"};
  for (const std::string& a : args) argv.push_back(a.c_str());
  std::ostringstream help;
  const std::optional<invocation> parsed =
      parse_command_line(static_cast<int>(argv.size()), argv.data(), help);
  const app_options* o = parsed ? std::get_if<app_options>(&*parsed) : nullptr;
  if (o == nullptr || o->shard) return std::nullopt;
  return static_cast<const campaign&>(*o);
}

}  // namespace hydrofoil::app
