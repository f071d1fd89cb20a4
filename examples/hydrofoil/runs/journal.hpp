// SPDX-License-Identifier: MIT
// The journal of a Monte Carlo under way, so that an interrupted campaign keeps its finished runs.
// Each run that finishes is appended to journal.jsonl in the results' staging folder, one line
// with its record (shard_record: every double exactly) and that line's FNV-1a hash, flushed at
// once; the first line says which build and which options wrote it. When a signal stops the
// campaign the staging folder is kept, and `kf-hydrofoil --resume DIR` reads the journal back,
// runs only what is missing and combines all runs in run order: the same summary, bit for bit, as
// the campaign that was not interrupted. A journal from another build or with a damaged line is
// refused; a torn last line (the process killed while writing it) is dropped, its run done again.
// A shard (`--shard i/n`) keeps its journal the same way, and `--resume` finishes that shard: the
// same shard.json records as the shard that was not interrupted.
#pragma once

#include <cstddef>
#include <filesystem>
#include <fstream>
#include <nlohmann/json.hpp>
#include <optional>
#include <set>
#include <sstream>
#include <stdexcept>
#include <string>
#include <utility>
#include <vector>

#include "common/checksum.hpp"
#include "hydrofoil/runs/monte_carlo.hpp"
#include "hydrofoil/runs/shard.hpp"
#include "hydrofoil/runs/usage_error.hpp"

namespace hydrofoil {

/// The journal's name in the staging folder; it is removed before the folder is committed.
inline constexpr const char* journal_file_name = "journal.jsonl";

/// The layout of journal.jsonl; --resume accepts only its own (2: the header names the shard).
inline constexpr int journal_format = 2;

/// What a journal's first line holds besides the build: the options that decide the numbers
/// (canonical_args), and those of the run that do not but that the resumed run must repeat.
struct journal_header {
  std::vector<std::string> options;
  bool budget = false;
  bool force = false;
  std::optional<shard_spec> shard;  ///< the slice of the runs a shard's journal holds
};

/// Appends finished runs to a journal. Not thread-safe: run_jobs calls its `finished` callback
/// serialised.
class journal_writer {
 public:
  /// Starts dir/journal.jsonl with its header and the runs already known (a resumed campaign's).
  journal_writer(const std::filesystem::path& file, const journal_header& h,
                 const std::vector<nlohmann::ordered_json>& known = {})
      : file_(file) {
    const std::filesystem::path fresh = file.string() + ".new";
    {
      std::ofstream f(fresh, std::ios::trunc);
      nlohmann::ordered_json head = {{"app", "kf-hydrofoil"}, {"journal", journal_format},
                                     {"build", build_id()},   {"options", h.options},
                                     {"budget", h.budget},    {"force", h.force}};
      head["shard"] =
          h.shard ? nlohmann::ordered_json{{"index", h.shard->index}, {"count", h.shard->count}}
                  : nlohmann::ordered_json(nullptr);
      f << head.dump() << '\n';
      for (const nlohmann::ordered_json& r : known) f << line_of(r) << '\n';
      f.flush();
      if (!f) throw std::runtime_error("cannot write " + fresh.string());
    }
    std::filesystem::rename(fresh, file_);  // a journal is whole or the old one
    out_.open(file_, std::ios::app);
    count_ = known.size();
  }

  /// Appends one finished run and flushes it.
  void append(const case_spec& cs, const job& jb, const run_summary& s) {
    out_ << line_of(shard_record(cs, jb, s)) << '\n';
    out_.flush();
    if (!out_) throw std::runtime_error("cannot write " + file_.string());
    ++count_;
  }

  /// The runs it holds.
  std::size_t count() const { return count_; }

 private:
  static std::string line_of(const nlohmann::ordered_json& record) {
    const std::string r = record.dump();
    return "{\"record\":" + r + ",\"fnv1a64\":\"" + kf_examples::fnv1a64().add(r).hex() + "\"}";
  }

  std::filesystem::path file_;
  std::ofstream out_;
  std::size_t count_ = 0;
};

/// A journal read back: its header and each verified record (raw JSON, decoded by the caller
/// against the campaign's cases), and whether a torn last line was dropped.
struct journal_contents {
  journal_header header;
  std::vector<nlohmann::json> records;
  bool dropped_torn_line = false;
};

/// Reads dir/journal.jsonl; throws usage_error (exit 2) naming the file and the line for a
/// journal that is not this build's or has a damaged line before its last.
inline journal_contents read_journal(const std::filesystem::path& file) {
  std::ifstream f(file);
  if (!f) throw usage_error("--resume: " + file.string() + " cannot be read");
  std::vector<std::string> lines;
  for (std::string l; std::getline(f, l);) lines.push_back(l);
  const bool ends_in_newline = [&] {
    std::ifstream tail_of(file, std::ios::binary | std::ios::ate);
    const auto size = tail_of.tellg();
    if (size <= 0) return false;
    tail_of.seekg(-1, std::ios::end);
    return tail_of.get() == '\n';
  }();
  const std::string shown = file.string();
  if (lines.empty()) throw usage_error("--resume: " + shown + " is empty");
  journal_contents j;
  try {
    const nlohmann::json head = nlohmann::json::parse(lines[0]);
    if (!head.is_object() || head.value("app", "") != "kf-hydrofoil" ||
        head.value("journal", 0) != journal_format)
      throw usage_error("--resume: " + shown + " is not a journal of this kf-hydrofoil");
    if (head.at("build").get<std::string>() != build_id())
      throw usage_error("--resume: " + shown + " was written by another build of kf-hydrofoil (" +
                        head.at("build").get<std::string>() +
                        "): resume with the program that ran the campaign");
    j.header.options = head.at("options").get<std::vector<std::string>>();
    j.header.budget = head.at("budget").get<bool>();
    j.header.force = head.at("force").get<bool>();
    if (const nlohmann::json& sh = head.at("shard"); !sh.is_null()) {
      const shard_spec spec{sh.at("index").get<int>(), sh.at("count").get<int>()};
      if (!(spec.count >= 1 && spec.index >= 0 && spec.index < spec.count))
        throw usage_error("--resume: " + shown + ":1: shard " + name(spec) + " is not a shard");
      j.header.shard = spec;
    }
  } catch (const nlohmann::json::exception& e) {
    throw usage_error("--resume: " + shown + ":1: not a journal header (" + e.what() + ")");
  }
  for (std::size_t k = 1; k < lines.size(); ++k) {
    const bool last = k + 1 == lines.size();
    // A line cut short by a kill can only be the last, and then has no newline after it.
    const auto damaged = [&](const std::string& why) {
      if (last && !ends_in_newline) {
        j.dropped_torn_line = true;
        return;
      }
      throw usage_error("--resume: " + shown + ":" + std::to_string(k + 1) + ": " + why);
    };
    nlohmann::json line;
    try {
      line = nlohmann::json::parse(lines[k]);
    } catch (const nlohmann::json::exception&) {
      damaged("not a journal line");
      continue;
    }
    if (!line.is_object() || !line.contains("record") || !line.contains("fnv1a64") ||
        !line["fnv1a64"].is_string()) {
      damaged("not a journal line");
      continue;
    }
    // The hash is of the record as written: find its text between "record": and ,"fnv1a64".
    const std::string& text = lines[k];
    const std::string prefix = "{\"record\":";
    const std::size_t tail = text.rfind(",\"fnv1a64\":\"");
    if (text.rfind(prefix, 0) != 0 || tail == std::string::npos || tail < prefix.size() ||
        kf_examples::fnv1a64().add(text.substr(prefix.size(), tail - prefix.size())).hex() !=
            line["fnv1a64"].get<std::string>()) {
      damaged("its record does not match its checksum (edited or corrupted?)");
      continue;
    }
    j.records.push_back(std::move(line["record"]));
  }
  return j;
}

/// The records of a journal decoded against the campaign's cases: each must be a run of the
/// campaign (case, run and seed) and, in a shard's journal, of that shard; none twice, every value
/// finite. Returns (job, summary) pairs.
inline std::vector<std::pair<job, run_summary>> journal_runs(const journal_contents& j,
                                                             const std::vector<case_spec>& cases,
                                                             const std::string& shown) {
  std::vector<std::pair<job, run_summary>> runs;
  std::set<std::pair<std::size_t, int>> seen;
  std::set<std::pair<std::size_t, int>> in_shard;
  if (j.header.shard)
    for (const job& jb : shard_jobs(cases, *j.header.shard)) in_shard.emplace(jb.c, jb.i);
  for (std::size_t k = 0; k < j.records.size(); ++k) {
    const nlohmann::json& r = j.records[k];
    const std::string where = "--resume: " + shown + ": record " + std::to_string(k + 1);
    try {
      const auto c = r.at("case").get<std::size_t>();
      const int i = r.at("run").get<int>();
      if (c >= cases.size() || i < 0 || i >= cases[c].runs ||
          r.at("seed").get<std::uint64_t>() !=
              cases[c].options.seed + static_cast<std::uint64_t>(i))
        throw usage_error(where + " is not a run of this campaign");
      if (j.header.shard && !in_shard.contains({c, i}))
        throw usage_error(where + " is not a run of shard " + name(*j.header.shard));
      if (!seen.emplace(c, i).second) throw usage_error(where + " repeats a run");
      const job jb{c, i};
      run_summary s = read_record(r);
      if (const std::string f = first_non_finite(shard_record(cases[c], jb, s), "record");
          !f.empty())
        throw usage_error(where + " holds a non-finite '" + f + "'");
      runs.emplace_back(jb, std::move(s));
    } catch (const nlohmann::json::exception& e) {
      throw usage_error(where + " is malformed (" + e.what() + ")");
    } catch (const bad_shard& e) {
      throw usage_error(where + " is malformed (" + e.what() + ")");
    }
  }
  return runs;
}

}  // namespace hydrofoil
