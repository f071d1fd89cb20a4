// SPDX-License-Identifier: MIT
// kf-hydrofoil: runs the hydrofoil AHRS/INS of spec docs/spec/hydrofoil-ahrs.md with the
// article's filter or kf's four, as one run, a Monte Carlo over seeds or the constant-speed sweep,
// and writes summary.json (Part C), 1 Hz CSV time series and sweep.json into --out; with
// --shard i/n one slice of the runs into shard.json, which `kf-hydrofoil merge` combines.
// Exit codes: 0 done, 1 runtime failure, 2 bad command line or output folder, 130 interrupted.
#include <atomic>
#include <chrono>
#include <cmath>
#include <csignal>
#include <cstddef>
#include <exception>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iostream>
#include <optional>
#include <set>
#include <string>
#include <utility>
#include <variant>
#include <vector>

#include "common/result_folder.hpp"
#include "hydrofoil/app/budget_report.hpp"
#include "hydrofoil/app/command_line.hpp"
#include "hydrofoil/app/csv.hpp"
#include "hydrofoil/app/progress.hpp"
#include "hydrofoil/app/report.hpp"
#include "hydrofoil/runs/campaign.hpp"
#include "hydrofoil/runs/journal.hpp"
#include "hydrofoil/runs/monte_carlo.hpp"
#include "hydrofoil/runs/shard.hpp"
#include "hydrofoil/runs/usage_error.hpp"

namespace {

using namespace hydrofoil;
using namespace hydrofoil::app;

std::atomic<bool> stop_requested{false};
static_assert(std::atomic<bool>::is_always_lock_free, "the signal handler needs a lock-free flag");

extern "C" void on_signal(int) { stop_requested.store(true); }

/// Every signal that ends a run ends it the same way: the stop flag, so that the runs under way
/// stop, the result folder's staging is removed and the exit code is 130. SIGHUP is a closed
/// terminal or ssh session, SIGPIPE a closed pipe on stdout or stderr.
void stop_on_signals() {
  for (int s : {SIGINT, SIGTERM, SIGHUP, SIGPIPE}) std::signal(s, on_signal);
}

void write_json(const std::filesystem::path& path, const nlohmann::ordered_json& j) {
  std::ofstream f(path);
  f << j.dump(2) << '\n';
  f.flush();
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

std::string describe(const app_options& o) {
  std::string s = o.sweep ? "sweep CONST(U)" : name(o.trajectory);
  if (!o.sweep) s += o.speed_log ? ", speed log" : ", no speed log";
  s += ", " + name(o.F_variant) + " F, sigma_hm " + shortest(o.sigma_hm) + " m, reading " +
       name(o.reading);
  for (const gnss_outage& g : o.faults.outages) s += ", GNSS outage " + name(g);
  for (const gnss_jump& j : o.faults.jumps) s += ", GNSS jump " + name(j);
  if (o.gate_probability > 0) s += ", NIS gate " + shortest(o.gate_probability);
  s += "; " + std::to_string(o.runs) + (o.runs == 1 ? " run" : " runs") + " (seed " +
       std::to_string(o.seed);
  if (o.runs > 1) s += "..." + std::to_string(o.seed + static_cast<std::uint64_t>(o.runs) - 1);
  return s + ") per case";
}

void print_written(const kf_examples::result_folder& out, const std::vector<std::string>& written,
                   double wall) {
  std::cout << "wrote " << out.target().string() << "/{";
  for (std::size_t i = 0; i < written.size(); ++i) std::cout << (i ? "," : "") << written[i];
  std::cout << "} in " << fixed(wall, 0, 1) << " s\n";
}

/// Whether a GNSS fault or the gate is on (then the update counts are printed).
bool faults_or_gate(const app_options& o) { return !o.faults.empty() || o.gate_probability > 0; }

/// summary.json (Part C) of a complete Monte Carlo, without the final wall_time_s.
nlohmann::ordered_json summary_json(const app_options& o, const std::string& command,
                                    const std::vector<case_outcome>& results) {
  nlohmann::ordered_json outages = nlohmann::ordered_json::array();
  for (const gnss_outage& g : o.faults.outages)
    outages.push_back({{"start_s", g.window.start}, {"duration_s", g.window.duration}});
  nlohmann::ordered_json jumps = nlohmann::ordered_json::array();
  for (const gnss_jump& j : o.faults.jumps)
    jumps.push_back(
        {{"start_s", j.window.start}, {"duration_s", j.window.duration}, {"north_m", j.north_m}});
  nlohmann::ordered_json summary;
  summary["app"] = "kf-hydrofoil";
  summary["command"] = command;
  summary["options"] = {{"scenario", o.sweep ? "sweep" : name(o.trajectory)},
                        {"speed_log", o.speed_log},
                        {"runs", o.runs},
                        {"seed", o.seed},
                        {"sweep", o.sweep},
                        {"F", name(o.F_variant)},
                        {"sigma_hm_m", o.sigma_hm},
                        {"reading", name(o.reading)},
                        {"threads", o.threads},
                        {"gnss_outages", outages},
                        {"gnss_jumps", jumps},
                        {"gate_probability", o.gate_probability}};
  summary["requirements"] = {{"trim_deg", required_trim_deg},
                             {"height_m", required_height_m},
                             {"aoa_deg", required_aoa_deg}};
  nlohmann::ordered_json list = nlohmann::ordered_json::array();
  for (const case_outcome& c : results) list.push_back(case_json(c, !o.sweep));
  summary["results"] = list;
  summary["legend"] = summary_legend();
  return summary;
}

/// Writes the files of a complete Monte Carlo (sweep.json or the time series, then
/// summary.json), commits them and prints the result table. `write_ts(c, path)` writes the CSV
/// of case c's first seed. The same for a single-machine run and a merge.
void write_results(kf_examples::result_folder& out, const app_options& o,
                   const std::string& command, const std::vector<case_outcome>& results,
                   const std::function<void(std::size_t, const std::filesystem::path&)>& write_ts,
                   std::chrono::steady_clock::time_point start, const std::string& heading) {
  nlohmann::ordered_json summary = summary_json(o, command, results);
  require_finite_statistics(summary, results);
  std::vector<std::string> written;
  if (o.sweep) {
    nlohmann::ordered_json sweep = nlohmann::ordered_json::array();
    for (const case_outcome& c : results) sweep.push_back(sweep_json(c));
    write_json(out.path("sweep.json"), sweep);
    written.push_back("sweep.json");
  } else {
    for (std::size_t c = 0; c < results.size(); ++c) {
      const std::string file = timeseries_file(results[c].spec.filter);
      write_ts(c, out.path(file));
      written.push_back(file);
    }
  }
  std::optional<budget_result> budget;
  if (o.budget) {
    run_options along_truth = first_run(o, o.trajectory, o.speed_log);
    along_truth.stop = &stop_requested;  // a SIGINT during the budget is honoured too
    budget = error_budget_along_truth(along_truth);
    write_json(out.path("budget.json"), budget_json(*budget));
    written.push_back("budget.json");
  }
  summary["wall_time_s"] =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::filesystem::remove(out.path(journal_file_name));  // the runs' journal is not a result
  write_json(out.path("summary.json"), summary);         // last: its presence means a complete set
  written.push_back("summary.json");
  out.commit();

  std::cout << heading << '\n';
  if (o.sweep) {
    print_sweep(std::cout, results);
  } else {
    print_cases(std::cout, results);
    if (faults_or_gate(o)) print_updates(std::cout, results);
  }
  if (budget) print_budget(*budget);
  print_written(out, written, summary["wall_time_s"].get<double>());
}

/// --shard i/n: runs `jobs` (this shard's, but those of `journaled`, which are in `records` and
/// the journal already) with each finished run in `journal`, then writes the time series of the
/// runs 0 among them and shard.json (last) with every run of the shard. Interrupted with finished
/// runs in the journal, it keeps the staging folder and says how to resume (exit 130).
int run_shard(kf_examples::result_folder& out, journal_writer& journal, const app_options& o,
              const std::vector<case_spec>& cases, const std::vector<job>& jobs,
              run_records records, const std::set<std::pair<std::size_t, int>>& journaled,
              const std::string& command, std::chrono::steady_clock::time_point start) {
  const shard_spec shard = *o.shard;
  const std::vector<job> mine = shard_jobs(cases, shard);
  try {
    progress_bar bar("kf-hydrofoil shard " + name(shard), static_cast<int>(jobs.size()));
    run_jobs_into(
        records, cases, jobs, o.threads, [&] { bar.tick(); }, stop_requested,
        [&](const job& jb, const run_summary& s) {
          if (!journaled.contains({jb.c, jb.i})) journal.append(cases[jb.c], jb, s);
        });
  } catch (const interrupted&) {
    if (journal.count() == 0) throw;
    out.keep();
    std::cerr << "kf-hydrofoil: interrupted; " << journal.count() << " of " << mine.size()
              << " runs of shard " << name(shard) << " finished and are kept in "
              << out.staging().string() << "; kf-hydrofoil --resume " << o.out.string()
              << " continues the shard\n";
    return 130;
  }

  std::vector<std::string> written;
  nlohmann::ordered_json timeseries = nlohmann::ordered_json::array();
  if (!o.sweep) {
    for (std::size_t c = 0; c < cases.size(); ++c) {
      if (!records.first[c]) continue;
      const std::string file = timeseries_file(cases[c].filter);
      write_timeseries_csv(out.path(file), *records.first[c]);
      timeseries.push_back(timeseries_entry(c, out.path(file)));
      written.push_back(file);
    }
  }
  std::vector<nlohmann::ordered_json> lines;
  lines.reserve(mine.size());
  for (const job& jb : mine)
    lines.push_back(
        shard_record(cases[jb.c], jb, records.summaries[jb.c][static_cast<std::size_t>(jb.i)]));
  const double wall =
      std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
  std::filesystem::remove(out.path(journal_file_name));  // the runs' journal is not a result
  write_shard_file(out.path(shard_file_name),
                   shard_header(shard, canonical_args(o), o.threads, command,
                                all_jobs(cases).size(), timeseries, wall, records_checksum(lines)),
                   lines);
  written.push_back(shard_file_name);
  out.commit();

  std::cout << "kf-hydrofoil: shard " << name(shard) << " of " << describe(o) << "\n"
            << "ran " << mine.size() << " of " << all_jobs(cases).size() << " runs; combine the "
            << shard.count << " shard folders with kf-hydrofoil merge DIR... --out DIR\n";
  print_written(out, written, wall);
  return 0;
}

/// Runs `jobs` into `records` with each finished run in `journal` (but those of `journaled`,
/// which are there already), then writes the results. Interrupted with finished runs in the
/// journal, it keeps the staging folder and says how to resume (exit 130).
int run_campaign(kf_examples::result_folder& out, journal_writer& journal, const app_options& o,
                 const std::vector<case_spec>& cases, const std::vector<job>& jobs,
                 run_records records, const std::set<std::pair<std::size_t, int>>& journaled,
                 const std::string& command, std::chrono::steady_clock::time_point start,
                 const std::string& heading) {
  try {
    {
      progress_bar bar("kf-hydrofoil", static_cast<int>(jobs.size()));
      run_jobs_into(
          records, cases, jobs, o.threads, [&] { bar.tick(); }, stop_requested,
          [&](const job& jb, const run_summary& s) {
            if (!journaled.contains({jb.c, jb.i})) journal.append(cases[jb.c], jb, s);
          });
    }
    const std::vector<case_outcome> results = combine_cases(cases, std::move(records));
    write_results(
        out, o, command, results,
        [&](std::size_t c, const std::filesystem::path& to) {
          write_timeseries_csv(to, results[c].first);
        },
        start, heading);
  } catch (const interrupted&) {
    if (journal.count() == 0) throw;
    out.keep();
    std::cerr << "kf-hydrofoil: interrupted; " << journal.count() << " of "
              << all_jobs(cases).size() << " runs finished and are kept in "
              << out.staging().string() << "; kf-hydrofoil --resume " << o.out.string()
              << " continues the campaign\n";
    return 130;
  }
  return 0;
}

/// --resume DIR: the interrupted campaign (or shard) of DIR, from its journal: its finished runs,
/// the runs 0 again (their time series were in memory only; a run is a function of its seed), then
/// the rest.
int run_resume(const resume_options& r, const std::string& command,
               std::chrono::steady_clock::time_point start) {
  const std::vector<std::filesystem::path> kept =
      kf_examples::result_folder::find_kept(r.out, journal_file_name);
  if (kept.empty())
    throw usage_error("--resume " + r.out.string() +
                      ": no interrupted run of it to continue (no hidden staging folder beside it "
                      "holds a " +
                      journal_file_name + ")");
  if (kept.size() > 1)
    throw usage_error("--resume " + r.out.string() + ": " + std::to_string(kept.size()) +
                      " interrupted runs of it are kept (" + kept[0].string() + ", " +
                      kept[1].string() + ", ...): remove all but the one to continue");
  const std::filesystem::path journal_path = kept[0] / journal_file_name;
  const journal_contents jc = read_journal(journal_path);
  const std::optional<campaign> c = campaign_from_args(jc.header.options);
  if (!c) throw usage_error("--resume: " + journal_path.string() + ": its options are not a run's");
  app_options o;
  static_cast<campaign&>(o) = *c;
  o.threads = r.threads;
  o.out = r.out;
  o.budget = jc.header.budget;
  o.force = jc.header.force;
  o.shard = jc.header.shard;
  const std::vector<case_spec> cases = build_cases(o);
  const auto runs = journal_runs(jc, cases, journal_path.string());

  kf_examples::result_folder out(o.out, o.force, "--resume", kept[0]);
  stop_on_signals();
  run_records records(cases);
  std::set<std::pair<std::size_t, int>> journaled;
  std::vector<nlohmann::ordered_json> known;
  for (const auto& [jb, s] : runs) {
    records.summaries[jb.c][static_cast<std::size_t>(jb.i)] = s;
    journaled.emplace(jb.c, jb.i);
    known.push_back(shard_record(cases[jb.c], jb, s));
  }
  std::vector<job> jobs;
  for (const job& jb : o.shard ? shard_jobs(cases, *o.shard) : all_jobs(cases))
    if ((jb.i == 0 && !o.sweep) || !journaled.contains({jb.c, jb.i})) jobs.push_back(jb);
  // The journal again, whole: the verified runs (a torn last line gone), then the new ones.
  journal_writer journal(journal_path, jc.header, known);
  const std::size_t total = o.shard ? shard_jobs(cases, *o.shard).size() : all_jobs(cases).size();
  std::cerr << "kf-hydrofoil: resuming " << runs.size() << " finished runs of " << total
            << (o.shard ? " of shard " + name(*o.shard) : std::string()) << " from "
            << journal_path.string()
            << (jc.dropped_torn_line ? " (its torn last line dropped)" : "") << '\n';
  if (o.shard)
    return run_shard(out, journal, o, cases, jobs, std::move(records), journaled, command, start);
  return run_campaign(out, journal, o, cases, jobs, std::move(records), journaled, command, start,
                      "kf-hydrofoil: " + describe(o) + "; resumed with " +
                          std::to_string(runs.size()) + " of " +
                          std::to_string(all_jobs(cases).size()) + " runs from its journal");
}

/// merge SHARD_DIR... --out DIR: the files of the single-machine run from the shards.
int run_merge(const merge_options& m, const std::string& command,
              std::chrono::steady_clock::time_point start) {
  // Every check before anything is written.
  merged_campaign merged = merge_shards(m.shards, campaign_from_args);
  app_options o;
  static_cast<campaign&>(o) = merged.options;
  o.threads = merged.threads;
  o.out = m.out;
  kf_examples::result_folder out(m.out, m.force);
  stop_on_signals();
  const std::vector<case_outcome> results = combine_cases(merged.cases, std::move(merged.records));
  write_results(
      out, o, command, results,
      [&](std::size_t c, const std::filesystem::path& to) {
        // The bytes the merge verified, not the shard's file read again.
        std::ofstream f(to, std::ios::binary);
        f << merged.timeseries[c];
        f.flush();
        if (!f) throw std::runtime_error("cannot write " + to.string());
      },
      start,
      "kf-hydrofoil: " + describe(o) + "; merged from " + std::to_string(merged.shards) +
          (merged.shards == 1 ? " shard" : " shards"));
  return 0;
}

int run(int argc, char** argv) {
  const auto start = std::chrono::steady_clock::now();
  std::optional<invocation> parsed = parse_command_line(argc, argv, std::cout);
  if (!parsed) return 0;
  std::string command;
  for (int i = 0; i < argc; ++i) command += (i ? " " : "") + std::string(argv[i]);
  if (const merge_options* m = std::get_if<merge_options>(&*parsed))
    return run_merge(*m, command, start);
  if (const resume_options* r = std::get_if<resume_options>(&*parsed))
    return run_resume(*r, command, start);

  const app_options& o = std::get<app_options>(*parsed);
  const std::vector<case_spec> cases = build_cases(o);
  const std::size_t total = all_jobs(cases).size();
  if (o.shard && static_cast<std::size_t>(o.shard->count) > total)
    throw usage_error("--shard " + name(*o.shard) + ": this Monte Carlo has " +
                      std::to_string(total) + (total == 1 ? " run" : " runs") + ", so at most " +
                      std::to_string(total) + (total == 1 ? " shard" : " shards"));

  // Checks the folder and stages it before the long computation.
  kf_examples::result_folder out(o.out, o.force);
  stop_on_signals();
  journal_writer journal(out.path(journal_file_name),
                         {canonical_args(o), o.budget, o.force, o.shard});
  run_records records(cases);
  if (o.shard)
    return run_shard(out, journal, o, cases, shard_jobs(cases, *o.shard), std::move(records), {},
                     command, start);
  return run_campaign(out, journal, o, cases, all_jobs(cases), std::move(records), {}, command,
                      start, "kf-hydrofoil: " + describe(o));
}

}  // namespace

int main(int argc, char** argv) {
  try {
    return run(argc, argv);
  } catch (const usage_error& e) {
    std::cerr << "kf-hydrofoil: error: " << e.what() << " (see kf-hydrofoil --help)\n";
    return 2;
  } catch (const kf_examples::folder_error& e) {
    std::cerr << "kf-hydrofoil: error: " << e.what() << " (see kf-hydrofoil --help)\n";
    return 2;
  } catch (const interrupted&) {
    std::cerr << "kf-hydrofoil: interrupted; nothing written\n";
    return 130;
  } catch (const std::exception& e) {
    std::cerr << "kf-hydrofoil: error: " << e.what() << '\n';
    return 1;
  }
}
