// SPDX-License-Identifier: MIT
// Monte Carlo of the hydrofoil runs: each (filter, options, seed) run is reduced to sums over the
// cruise window, the end of cruise and the 360° turn, on a pool of std::threads. Every run is
// independent and the sums are combined in seed order, so the result is the same for any number
// of threads, bit for bit, and for any split of the runs into shards (shard.hpp) merged back.
#pragma once

#include <algorithm>
#include <atomic>
#include <chrono>
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <functional>
#include <mutex>
#include <optional>
#include <string>
#include <thread>
#include <vector>

#include "hydrofoil/article/error_model.hpp"
#include "hydrofoil/runs/campaign.hpp"
#include "hydrofoil/runs/filter_id.hpp"
#include "hydrofoil/runs/run.hpp"
#include "hydrofoil/runs/run_filter.hpp"
#include "hydrofoil/sim/faults.hpp"

namespace hydrofoil {

/// The 360° turn of B§2 (turn 3), where the article-literal F diverges.
inline constexpr double turn3_begin = 800.0, turn3_end = 980.0;

/// Angle difference wrapped to (−pi, pi].
inline double wrap_angle(double a) { return std::remainder(a, 2 * pi); }

/// The actual error of every state of one epoch, the heading error wrapped.
inline error_model::state state_error(const epoch& e) {
  error_model::state err = e.error;
  err[error_model::dK] = wrap_angle(err[error_model::dK]);
  return err;
}

/// Sums of one output (trim, height or AoA) over a window of epochs.
struct output_sums {
  double sigma = 0;  ///< sum of sigma
  double e2 = 0;     ///< sum of e²
  double nees = 0;   ///< sum of e²/sigma²
  double max_abs = 0;

  void add(double err, double sig) {
    sigma += sig;
    e2 += err * err;
    nees += err * err / (sig * sig);
    max_abs = std::max(max_abs, std::abs(err));
  }
};

/// What the Monte Carlo keeps of one run.
struct run_summary {
  int n_cruise = 0;  ///< epochs with 120 s <= t <= 1080 s
  output_sums trim, height, aoa;
  double sigma_aoa_diag = 0;  ///< sum of the article's diagonal-formula AoA sigma
  error_model::state state_sigma = error_model::state::Zero();
  error_model::state state_e2 = error_model::state::Zero();
  error_model::state state_nees = error_model::state::Zero();
  bool has_end = false;
  epoch end;  ///< the epoch at t = 1080 s
  int n_turn3 = 0;
  output_sums turn3_trim;
  update_counts updates;  ///< what the run's 1 Hz updates did
  double wall_s = 0;
};

/// Reduces one run to its sums.
inline run_summary summarize(const run_result& r) {
  run_summary s;
  s.updates = r.updates;
  for (const epoch& e : r.epochs) {
    const long t = std::lround(e.t);
    if (t == static_cast<long>(cruise_end)) {
      s.has_end = true;
      s.end = e;
    }
    if (t >= static_cast<long>(turn3_begin) && t <= static_cast<long>(turn3_end)) {
      ++s.n_turn3;
      s.turn3_trim.add(e.trim_est - e.trim_true, e.trim_sigma);
    }
    if (t < static_cast<long>(cruise_begin) || t > static_cast<long>(cruise_end)) continue;
    ++s.n_cruise;
    s.trim.add(e.trim_est - e.trim_true, e.trim_sigma);
    s.height.add(e.height_est - e.height_true, e.height_sigma);
    s.aoa.add(e.aoa_est - e.aoa_true, e.aoa_sigma);
    s.sigma_aoa_diag += e.aoa_sigma_diagformula;
    const error_model::state err = state_error(e);
    s.state_sigma += e.sigma;
    s.state_e2 += err.cwiseAbs2();
    s.state_nees += err.cwiseAbs2().cwiseQuotient(e.sigma.cwiseAbs2());
  }
  return s;
}

/// Monte Carlo statistics of one output (SI units, angles in rad).
struct output_stats {
  double sigma_end = 0;     ///< RMS over runs of sigma at t = 1080 s
  double sigma_cruise = 0;  ///< RMS over runs of the cruise-mean sigma
  double rms_cruise = 0;    ///< RMS of the error over the cruise epochs and runs
  double nees_cruise = 0;   ///< mean e²/sigma² over the cruise epochs and runs
};

/// Monte Carlo statistics of one case (one filter, one set of options, `runs` seeds).
struct case_stats {
  int runs = 0;
  output_stats trim, height, aoa;
  double sigma_aoa_diag_cruise = 0;  ///< RMS over runs of the cruise-mean diagonal-formula sigma
  error_model::state state_sigma_cruise = error_model::state::Zero();
  error_model::state state_rms_cruise = error_model::state::Zero();
  error_model::state state_nees_cruise = error_model::state::Zero();
  error_model::state var_ratio_end = error_model::state::Zero();  ///< mean over runs
  kf::vector<4> bias_error_end = kf::vector<4>::Zero();           ///< RMS over runs [SI]
  kf::vector<4> bias_sigma_end = kf::vector<4>::Zero();           ///< RMS over runs [SI]
  // The 360° turn (800-980 s).
  double turn3_rms_trim = 0, turn3_max_abs_trim = 0, turn3_sigma_trim = 0, turn3_nees_trim = 0;
  update_counts updates;  ///< summed over the runs
  double wall_s_sum = 0;  ///< summed wall time of the runs (one core's time)
};

/// Combines the runs in their order (seed order), so the sums do not depend on the threads.
inline case_stats combine(const std::vector<run_summary>& runs) {
  case_stats c;
  c.runs = static_cast<int>(runs.size());
  double n_epochs = 0, n_turn = 0;
  output_sums sum_trim, sum_height, sum_aoa;
  double end_trim2 = 0, end_height2 = 0, end_aoa2 = 0;
  double mean_trim2 = 0, mean_height2 = 0, mean_aoa2 = 0, mean_diag2 = 0, mean_turn2 = 0;
  error_model::state mean_state2 = error_model::state::Zero();
  error_model::state e2 = error_model::state::Zero(), nees = error_model::state::Zero();
  double turn_e2 = 0, turn_nees = 0;
  int n_end = 0;
  for (const run_summary& r : runs) {
    c.wall_s_sum += r.wall_s;
    c.updates += r.updates;
    if (r.n_cruise > 0) {
      const double n = r.n_cruise;
      n_epochs += n;
      sum_trim.e2 += r.trim.e2;
      sum_trim.nees += r.trim.nees;
      sum_height.e2 += r.height.e2;
      sum_height.nees += r.height.nees;
      sum_aoa.e2 += r.aoa.e2;
      sum_aoa.nees += r.aoa.nees;
      mean_trim2 += (r.trim.sigma / n) * (r.trim.sigma / n);
      mean_height2 += (r.height.sigma / n) * (r.height.sigma / n);
      mean_aoa2 += (r.aoa.sigma / n) * (r.aoa.sigma / n);
      mean_diag2 += (r.sigma_aoa_diag / n) * (r.sigma_aoa_diag / n);
      mean_state2 += (r.state_sigma / n).cwiseAbs2();
      e2 += r.state_e2;
      nees += r.state_nees;
    }
    if (r.n_turn3 > 0) {
      n_turn += r.n_turn3;
      turn_e2 += r.turn3_trim.e2;
      turn_nees += r.turn3_trim.nees;
      mean_turn2 += (r.turn3_trim.sigma / r.n_turn3) * (r.turn3_trim.sigma / r.n_turn3);
      c.turn3_max_abs_trim = std::max(c.turn3_max_abs_trim, r.turn3_trim.max_abs);
    }
    if (r.has_end) {
      ++n_end;
      end_trim2 += r.end.trim_sigma * r.end.trim_sigma;
      end_height2 += r.end.height_sigma * r.end.height_sigma;
      end_aoa2 += r.end.aoa_sigma * r.end.aoa_sigma;
      c.var_ratio_end += r.end.var_ratio;
      for (int i = 0; i < 4; ++i) {
        const double err = r.end.error[error_model::bwz + i];
        const double sig = r.end.sigma[error_model::bwz + i];
        c.bias_error_end[i] += err * err;
        c.bias_sigma_end[i] += sig * sig;
      }
    }
  }
  const double nr = c.runs;
  if (n_epochs > 0) {
    c.trim.rms_cruise = std::sqrt(sum_trim.e2 / n_epochs);
    c.trim.nees_cruise = sum_trim.nees / n_epochs;
    c.height.rms_cruise = std::sqrt(sum_height.e2 / n_epochs);
    c.height.nees_cruise = sum_height.nees / n_epochs;
    c.aoa.rms_cruise = std::sqrt(sum_aoa.e2 / n_epochs);
    c.aoa.nees_cruise = sum_aoa.nees / n_epochs;
    c.trim.sigma_cruise = std::sqrt(mean_trim2 / nr);
    c.height.sigma_cruise = std::sqrt(mean_height2 / nr);
    c.aoa.sigma_cruise = std::sqrt(mean_aoa2 / nr);
    c.sigma_aoa_diag_cruise = std::sqrt(mean_diag2 / nr);
    c.state_sigma_cruise = (mean_state2 / nr).cwiseSqrt();
    c.state_rms_cruise = (e2 / n_epochs).cwiseSqrt();
    c.state_nees_cruise = nees / n_epochs;
  }
  if (n_turn > 0) {
    c.turn3_rms_trim = std::sqrt(turn_e2 / n_turn);
    c.turn3_nees_trim = turn_nees / n_turn;
    c.turn3_sigma_trim = std::sqrt(mean_turn2 / nr);
  }
  if (n_end > 0) {
    c.trim.sigma_end = std::sqrt(end_trim2 / n_end);
    c.height.sigma_end = std::sqrt(end_height2 / n_end);
    c.aoa.sigma_end = std::sqrt(end_aoa2 / n_end);
    c.var_ratio_end /= n_end;
    c.bias_error_end = (c.bias_error_end / n_end).cwiseSqrt();
    c.bias_sigma_end = (c.bias_sigma_end / n_end).cwiseSqrt();
  }
  return c;
}

/// What one case gives back: its statistics and the time series of its first seed.
struct case_outcome {
  case_spec spec;
  case_stats stats;
  run_result first;
};

/// The CSV file of a case's first run.
inline std::string timeseries_file(filter_id f) { return "timeseries_" + name(f) + ".csv"; }

/// One run of the Monte Carlo: run index i of case c, with the seed cases[c].options.seed + i.
struct job {
  std::size_t c = 0;
  int i = 0;
  friend bool operator==(const job&, const job&) = default;
};

/// Every run of `cases`, case by case and run by run. This numbering is the order in which the
/// runs are combined, and that of --shard: job j belongs to shard j mod n.
inline std::vector<job> all_jobs(const std::vector<case_spec>& cases) {
  std::vector<job> jobs;
  for (std::size_t c = 0; c < cases.size(); ++c)
    for (int i = 0; i < cases[c].runs; ++i) jobs.push_back({c, i});
  return jobs;
}

/// The jobs of one shard: j mod s.count == s.index, in job order.
inline std::vector<job> shard_jobs(const std::vector<case_spec>& cases, const shard_spec& s) {
  const std::vector<job> all = all_jobs(cases);
  std::vector<job> mine;
  for (std::size_t j = static_cast<std::size_t>(s.index); j < all.size();
       j += static_cast<std::size_t>(s.count))
    mine.push_back(all[j]);
  return mine;
}

/// What the runs leave before they are combined: the sums of every run by case and run index
/// (left at their defaults for the runs of other shards), and the time series of a case's run 0
/// when it ran here.
struct run_records {
  std::vector<std::vector<run_summary>> summaries;  ///< [case][run index]
  std::vector<std::optional<run_result>> first;     ///< [case]

  run_records() = default;
  explicit run_records(const std::vector<case_spec>& cases)
      : summaries(cases.size()), first(cases.size()) {
    for (std::size_t c = 0; c < cases.size(); ++c)
      summaries[c].resize(static_cast<std::size_t>(cases[c].runs));
  }
};

/// Called (serialised) with each run that finished and its summary: a campaign's journal.
using finished_run = std::function<void(const job&, const run_summary&)>;

/// Runs `jobs` of `cases` on `threads` threads into `records` (the other runs' records are left
/// as they are: a resumed campaign's). `done` and then `finished` are called (serialised) after
/// each run; when `stop` becomes true the runs under way stop at their next check (run.hpp), the
/// workers take no more, and run_jobs throws `interrupted`, the records of the runs that finished
/// kept. The first exception of any run is rethrown after all workers have joined.
inline void run_jobs_into(run_records& records, const std::vector<case_spec>& cases,
                          const std::vector<job>& jobs, unsigned threads,
                          const std::function<void()>& done, const std::atomic<bool>& stop,
                          const finished_run& finished = {}) {
  std::atomic<std::size_t> next{0};
  std::mutex report_mutex;
  std::exception_ptr failure;
  std::atomic<bool> failed{false};

  auto worker = [&] {
    for (;;) {
      if (stop.load() || failed.load()) return;
      const std::size_t j = next.fetch_add(1);
      if (j >= jobs.size()) return;
      const case_spec& cs = cases[jobs[j].c];
      try {
        run_options o = cs.options;
        o.seed = cs.options.seed + static_cast<std::uint64_t>(jobs[j].i);
        o.stop = &stop;  // a long run stops inside, not only between runs
        const auto t0 = std::chrono::steady_clock::now();
        run_result r = run_filter(cs.filter, o);
        const auto t1 = std::chrono::steady_clock::now();
        run_summary s = summarize(r);
        s.wall_s = std::chrono::duration<double>(t1 - t0).count();
        if (jobs[j].i == 0) records.first[jobs[j].c] = std::move(r);
        const std::lock_guard<std::mutex> lock(report_mutex);
        run_summary& kept = records.summaries[jobs[j].c][static_cast<std::size_t>(jobs[j].i)];
        kept = std::move(s);
        if (done) done();
        if (finished) finished(jobs[j], kept);
      } catch (const interrupted&) {
        return;  // the stop flag is up: run_jobs throws below
      } catch (...) {
        const std::lock_guard<std::mutex> lock(report_mutex);
        if (!failure) failure = std::current_exception();
        failed = true;
        return;
      }
    }
  };

  const unsigned n = std::max(1u, std::min<unsigned>(threads, static_cast<unsigned>(jobs.size())));
  std::vector<std::thread> pool;
  for (unsigned t = 1; t < n; ++t) pool.emplace_back(worker);
  worker();
  for (std::thread& t : pool) t.join();
  if (failure) std::rethrow_exception(failure);
  if (stop.load()) throw interrupted{};
}

/// run_jobs_into fresh records.
inline run_records run_jobs(const std::vector<case_spec>& cases, const std::vector<job>& jobs,
                            unsigned threads, const std::function<void()>& done,
                            const std::atomic<bool>& stop) {
  run_records records(cases);
  run_jobs_into(records, cases, jobs, threads, done, stop);
  return records;
}

/// The statistics of every case from the records of all its runs (combine, in run order), with
/// the time series of run 0 where the records hold it.
inline std::vector<case_outcome> combine_cases(const std::vector<case_spec>& cases,
                                               run_records&& records) {
  std::vector<case_outcome> out(cases.size());
  for (std::size_t c = 0; c < cases.size(); ++c) {
    out[c].spec = cases[c];
    out[c].stats = combine(records.summaries[c]);
    if (records.first[c]) out[c].first = std::move(*records.first[c]);
  }
  return out;
}

/// Runs every (case, seed) on `threads` threads and combines them (see run_jobs).
inline std::vector<case_outcome> run_cases(const std::vector<case_spec>& cases, unsigned threads,
                                           const std::function<void()>& done,
                                           const std::atomic<bool>& stop) {
  return combine_cases(cases, run_jobs(cases, all_jobs(cases), threads, done, stop));
}

}  // namespace hydrofoil
