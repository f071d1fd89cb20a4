// SPDX-License-Identifier: MIT
// Campaigns over several machines. `--shard i/n` runs the jobs j of the Monte Carlo with
// j mod n == i (monte_carlo.hpp numbers them case by case, run by run) and writes into shard.json
// the sums each run leaves (run_summary), every double exactly. `merge` reads the n shard folders
// of a campaign, checks that they belong together (same build, same options, each i/n exactly
// once, the records of each shard exactly its jobs), puts the sums back at their run index and
// hands them to the combine() of a single-machine run: the same additions in the same order, so
// the statistics are the same bit for bit. A shard vouches for what it wrote: shard.json holds the
// FNV-1a hash of its records and the size and hash of every CSV beside it, and the merge refuses,
// naming the shard and the file, whatever does not verify, any non-finite value and any header
// field out of its range.
#pragma once

#include <algorithm>
#include <bit>
#include <charconv>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <functional>
#include <iterator>
#include <limits>
#include <map>
#include <nlohmann/json.hpp>
#include <optional>
#include <stdexcept>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

#include "common/checksum.hpp"
#include "hydrofoil/runs/campaign.hpp"
#include "hydrofoil/runs/monte_carlo.hpp"
#include "hydrofoil/runs/usage_error.hpp"
#include "kf/version.hpp"

namespace hydrofoil {

/// The file a shard writes into its --out folder (beside the time series of the runs 0 it ran).
inline constexpr const char* shard_file_name = "shard.json";

/// The layout of shard.json; a merge accepts only its own (2: with the update counts; 3: with the
/// checksums of the records and of the CSVs).
inline constexpr int shard_format = 3;

/// What built this program: kf's version, the compiler and a 64-bit FNV-1a hash of the
/// executable. A merge accepts only shards of its own build: another compiler or other flags may
/// round differently, and the merged summary would not be that of a single-machine run.
inline const std::string& build_id() {
  static const std::string id = [] {
    kf_examples::fnv1a64 h;
    bool hashed = false;
    std::ifstream exe("/proc/self/exe", std::ios::binary);
    std::vector<char> buf(1 << 16);
    while (exe) {
      exe.read(buf.data(), static_cast<std::streamsize>(buf.size()));
      const std::streamsize n = exe.gcount();
      h.add(std::string_view(buf.data(), static_cast<std::size_t>(n)));
      hashed = hashed || n > 0;
    }
#if defined(__clang__)
    std::string s = std::string("kf ") + kf::version + ", clang " + __clang_version__;
#elif defined(__GNUC__)
    std::string s = std::string("kf ") + kf::version + ", g++ " + __VERSION__;
#else
    std::string s = std::string("kf ") + kf::version + ", compiler unknown";
#endif
    while (!s.empty() && s.back() == ' ') s.pop_back();  // __clang_version__ ends in a space
    return s + (hashed ? ", executable fnv1a-64 " + h.hex() : ", executable unknown");
  }();
  return id;
}

/// A shard file that cannot be what it claims (unreadable, edited, truncated).
struct bad_shard : std::runtime_error {
  using std::runtime_error::runtime_error;
};

/// A double as JSON that reads back to the same bits: finite values as numbers (nlohmann writes
/// a representation that round-trips), the others as the hex string of their bits.
inline nlohmann::ordered_json exact(double v) {
  if (std::isfinite(v)) return v;
  char buf[32] = "0x";
  const auto r = std::to_chars(buf + 2, buf + sizeof buf, std::bit_cast<std::uint64_t>(v), 16);
  return std::string(buf, r.ptr);
}

/// The double of exact(): a number, or "0x" and the 16 hex digits of its bits.
inline double exact_double(const nlohmann::json& j) {
  if (j.is_number()) return j.get<double>();
  const std::string& s = j.get_ref<const std::string&>();
  std::uint64_t bits = 0;
  const char* b = s.data() + 2;
  const char* e = s.data() + s.size();
  if (s.size() < 3 || s.compare(0, 2, "0x") != 0) throw bad_shard("'" + s + "' is not a number");
  const auto [end, ec] = std::from_chars(b, e, bits, 16);
  if (ec != std::errc{} || end != e) throw bad_shard("'" + s + "' is not a number");
  return std::bit_cast<double>(bits);
}

template <class Vector>
nlohmann::ordered_json exact_vector(const Vector& v) {
  nlohmann::ordered_json a = nlohmann::ordered_json::array();
  for (Eigen::Index i = 0; i < v.size(); ++i) a.push_back(exact(v[i]));
  return a;
}

template <class Vector>
void read_vector(const nlohmann::json& j, Vector& v) {
  if (!j.is_array() || static_cast<Eigen::Index>(j.size()) != v.size())
    throw bad_shard("a vector of " + std::to_string(v.size()) + " numbers expected");
  for (Eigen::Index i = 0; i < v.size(); ++i) v[i] = exact_double(j[static_cast<std::size_t>(i)]);
}

/// sigma, e2, nees, max_abs.
inline nlohmann::ordered_json exact_sums(const output_sums& s) {
  return {exact(s.sigma), exact(s.e2), exact(s.nees), exact(s.max_abs)};
}

inline output_sums read_sums(const nlohmann::json& j) {
  if (!j.is_array() || j.size() != 4) throw bad_shard("four sums expected");
  return {exact_double(j[0]), exact_double(j[1]), exact_double(j[2]), exact_double(j[3])};
}

/// The counts of update_counts, by their names in shard.json.
struct update_count_field {
  const char* key;
  std::int64_t update_counts::*count = nullptr;
  update_tally update_counts::*tally = nullptr;
};
inline constexpr update_count_field update_count_fields[] = {
    {"gnss", nullptr, &update_counts::gnss},
    {"gnss_outage", &update_counts::gnss_outage, nullptr},
    {"gnss_jumped", &update_counts::gnss_jumped, nullptr},
    {"gnss_jumped_rejected", &update_counts::gnss_jumped_rejected, nullptr},
    {"height", nullptr, &update_counts::height},
    {"speed_log", nullptr, &update_counts::speed_log}};

/// {"gnss": [attempted, accepted, rejected], "gnss_outage": n, …}.
inline nlohmann::ordered_json exact_updates(const update_counts& u) {
  nlohmann::ordered_json j;
  for (const update_count_field& f : update_count_fields) {
    if (f.tally) {
      const update_tally& t = u.*f.tally;
      j[f.key] = {t.attempted, t.accepted, t.rejected};
    } else {
      j[f.key] = u.*f.count;
    }
  }
  return j;
}

inline update_counts read_updates(const nlohmann::json& j) {
  update_counts u;
  for (const update_count_field& f : update_count_fields) {
    const nlohmann::json& v = j.at(f.key);
    if (f.tally) {
      if (!v.is_array() || v.size() != 3) throw bad_shard("three update counts expected");
      update_tally& t = u.*f.tally;
      t = {v[0].get<std::int64_t>(), v[1].get<std::int64_t>(), v[2].get<std::int64_t>()};
      if (t.attempted != t.accepted + t.rejected || t.rejected < 0 || t.accepted < 0)
        throw bad_shard(std::string("the '") + f.key + "' update counts do not add up");
    } else {
      u.*f.count = v.get<std::int64_t>();
    }
  }
  return u;
}

/// The scalar members of an epoch, by their names in shard.json.
struct epoch_scalar {
  const char* key;
  double epoch::*member;
};
inline constexpr epoch_scalar epoch_scalars[] = {
    {"t", &epoch::t},
    {"trim_true", &epoch::trim_true},
    {"trim_est", &epoch::trim_est},
    {"trim_sigma", &epoch::trim_sigma},
    {"height_true", &epoch::height_true},
    {"height_est", &epoch::height_est},
    {"height_sigma", &epoch::height_sigma},
    {"aoa_true", &epoch::aoa_true},
    {"aoa_est", &epoch::aoa_est},
    {"aoa_sigma", &epoch::aoa_sigma},
    {"aoa_sigma_diagformula", &epoch::aoa_sigma_diagformula}};

inline nlohmann::ordered_json exact_epoch(const epoch& e) {
  nlohmann::ordered_json j;
  for (const epoch_scalar& f : epoch_scalars) j[f.key] = exact(e.*f.member);
  j["error"] = exact_vector(e.error);
  j["sigma"] = exact_vector(e.sigma);
  j["var_ratio"] = exact_vector(e.var_ratio);
  j["bias_est"] = exact_vector(e.bias_est);
  j["bias_true"] = exact_vector(e.bias_true);
  return j;
}

inline epoch read_epoch(const nlohmann::json& j) {
  epoch e;
  for (const epoch_scalar& f : epoch_scalars) e.*f.member = exact_double(j.at(f.key));
  read_vector(j.at("error"), e.error);
  read_vector(j.at("sigma"), e.sigma);
  read_vector(j.at("var_ratio"), e.var_ratio);
  read_vector(j.at("bias_est"), e.bias_est);
  read_vector(j.at("bias_true"), e.bias_true);
  return e;
}

/// One line of shard.json: which job, its seed (for the reader), and everything of its
/// run_summary.
inline nlohmann::ordered_json shard_record(const case_spec& cs, const job& jb,
                                           const run_summary& s) {
  nlohmann::ordered_json j;
  j["case"] = jb.c;
  j["run"] = jb.i;
  j["seed"] = cs.options.seed + static_cast<std::uint64_t>(jb.i);
  j["wall_s"] = exact(s.wall_s);
  j["n_cruise"] = s.n_cruise;
  j["trim"] = exact_sums(s.trim);
  j["height"] = exact_sums(s.height);
  j["aoa"] = exact_sums(s.aoa);
  j["sigma_aoa_diag"] = exact(s.sigma_aoa_diag);
  j["state_sigma"] = exact_vector(s.state_sigma);
  j["state_e2"] = exact_vector(s.state_e2);
  j["state_nees"] = exact_vector(s.state_nees);
  j["n_turn3"] = s.n_turn3;
  j["turn3_trim"] = exact_sums(s.turn3_trim);
  j["updates"] = exact_updates(s.updates);
  j["end"] = s.has_end ? exact_epoch(s.end) : nlohmann::ordered_json(nullptr);
  return j;
}

inline run_summary read_record(const nlohmann::json& j) {
  run_summary s;
  s.wall_s = exact_double(j.at("wall_s"));
  s.n_cruise = j.at("n_cruise").get<int>();
  s.trim = read_sums(j.at("trim"));
  s.height = read_sums(j.at("height"));
  s.aoa = read_sums(j.at("aoa"));
  s.sigma_aoa_diag = exact_double(j.at("sigma_aoa_diag"));
  read_vector(j.at("state_sigma"), s.state_sigma);
  read_vector(j.at("state_e2"), s.state_e2);
  read_vector(j.at("state_nees"), s.state_nees);
  s.n_turn3 = j.at("n_turn3").get<int>();
  s.turn3_trim = read_sums(j.at("turn3_trim"));
  s.updates = read_updates(j.at("updates"));
  const nlohmann::json& end = j.at("end");
  s.has_end = !end.is_null();
  if (s.has_end) s.end = read_epoch(end);
  return s;
}

/// The checksum of a shard's records: the FNV-1a hash of each record as shard_record() writes it,
/// one per line. The merge decodes each record (exactly: every double to its bits) and encodes it
/// again, so a changed value changes the hash however it was written.
inline std::string records_checksum(const std::vector<nlohmann::ordered_json>& records) {
  kf_examples::fnv1a64 h;
  for (const nlohmann::ordered_json& r : records) h.add(r.dump()).add("\n");
  return h.hex();
}

/// A file's whole content; throws std::runtime_error when it cannot be read.
inline std::string read_whole_file(const std::filesystem::path& path) {
  std::ifstream f(path, std::ios::binary);
  std::string bytes((std::istreambuf_iterator<char>(f)), std::istreambuf_iterator<char>());
  if (!f && !f.eof()) throw std::runtime_error("cannot read " + path.string());
  return bytes;
}

/// The entry of `timeseries` in shard.json for a CSV the shard wrote: its case, its name, its
/// size and its hash, read back from the file as written.
inline nlohmann::ordered_json timeseries_entry(std::size_t c, const std::filesystem::path& file) {
  const std::string bytes = read_whole_file(file);
  return {{"case", c},
          {"file", file.filename().string()},
          {"bytes", bytes.size()},
          {"fnv1a64", kf_examples::fnv1a64().add(bytes).hex()}};
}

/// Writes shard.json: the keys of `header` one per line, then "records", one run per line.
inline void write_shard_file(const std::filesystem::path& path,
                             const nlohmann::ordered_json& header,
                             const std::vector<nlohmann::ordered_json>& records) {
  std::ofstream f(path);
  f << "{\n";
  for (auto it = header.begin(); it != header.end(); ++it)
    f << "  " << nlohmann::ordered_json(it.key()).dump() << ": " << it.value().dump() << ",\n";
  f << "  \"records\": [";
  for (std::size_t k = 0; k < records.size(); ++k)
    f << (k ? "," : "") << "\n    " << records[k].dump();
  f << "\n  ]\n}\n";
  f.flush();
  if (!f) throw std::runtime_error("cannot write " + path.string());
}

/// The header of a shard's shard.json: what wrote it, the options that decide the numbers (the
/// campaign's canonical command line), which shard, the time series it wrote ({case, file}) and
/// its wall time, and the checksum of its records (records_checksum).
inline nlohmann::ordered_json shard_header(const shard_spec& s,
                                           const std::vector<std::string>& options,
                                           unsigned threads, const std::string& command,
                                           std::size_t jobs,
                                           const nlohmann::ordered_json& timeseries,
                                           double wall_time_s, const std::string& records_hash) {
  return {{"app", "kf-hydrofoil"},
          {"format", shard_format},
          {"build", build_id()},
          {"command", command},
          {"options", options},
          {"shard", {{"index", s.index}, {"count", s.count}}},
          {"jobs", jobs},
          {"threads", threads},
          {"timeseries", timeseries},
          {"wall_time_s", wall_time_s},
          {"records_fnv1a64", records_hash}};
}

/// What shard.json says of one CSV beside it.
struct shard_file_entry {
  std::string file;
  std::uint64_t bytes = 0;
  std::string hash;
};

/// The header of one shard folder, read back.
struct shard_header_data {
  std::filesystem::path dir;
  std::string file;  ///< dir/shard.json, as shown in messages
  std::string build;
  std::vector<std::string> args;
  shard_spec shard;
  std::size_t jobs = 0;
  unsigned threads = 1;
  std::map<std::size_t, shard_file_entry> timeseries;  ///< case → CSV file in dir
  std::string records_hash;
  nlohmann::json doc;  ///< the whole file, records included, parsed once
};

/// A whole number of the header in lo ... hi; bad_shard naming the key otherwise (a JSON -1 read
/// as unsigned would be 4294967295).
inline std::int64_t whole_in(const nlohmann::json& j, const char* key, std::int64_t lo,
                             std::int64_t hi) {
  const nlohmann::json& v = j.at(key);
  bool ok = v.is_number_integer();
  std::int64_t x = 0;
  if (ok && v.is_number_unsigned()) {
    const std::uint64_t u = v.get<std::uint64_t>();
    ok = u <= static_cast<std::uint64_t>(hi);
    x = static_cast<std::int64_t>(u);
  } else if (ok) {
    x = v.get<std::int64_t>();
  }
  if (!ok || x < lo || x > hi)
    throw bad_shard("'" + std::string(key) + "' is " + v.dump() + ", not a whole number in " +
                    std::to_string(lo) + " ... " + std::to_string(hi));
  return x;
}

/// 16 lower-case hex digits, as fnv1a64::hex() writes them.
inline std::string checksum_field(const nlohmann::json& j, const char* key) {
  const nlohmann::json& v = j.at(key);
  const bool ok =
      v.is_string() && v.get_ref<const std::string&>().size() == 16 &&
      v.get_ref<const std::string&>().find_first_not_of("0123456789abcdef") == std::string::npos;
  if (!ok) throw bad_shard("'" + std::string(key) + "' is " + v.dump() + ", not a checksum");
  return v.get<std::string>();
}

/// The most threads a shard may say it used (the app allows 4 per core).
inline constexpr std::int64_t max_shard_threads = 1 << 16;

/// Parses dir/shard.json; throws usage_error (exit 2) when it is missing or not a shard file.
inline nlohmann::json parse_shard_file(const std::filesystem::path& dir, const std::string& file) {
  std::error_code ec;
  if (!std::filesystem::exists(dir, ec))
    throw usage_error("merge: " + dir.string() + ": no such folder");
  if (!std::filesystem::is_directory(dir, ec))
    throw usage_error("merge: " + dir.string() + ": not a folder");
  std::ifstream f(dir / shard_file_name);
  if (!f)
    throw usage_error("merge: " + dir.string() + " holds no " + shard_file_name +
                      " (not the --out folder of a run with --shard i/n)");
  try {
    return nlohmann::json::parse(f);
  } catch (const nlohmann::json::exception& e) {
    throw usage_error("merge: " + file + ": not a shard file (" + e.what() + ")");
  }
}

inline shard_header_data read_shard_header(const std::filesystem::path& dir) {
  shard_header_data h;
  h.dir = dir;
  h.file = (dir / shard_file_name).string();
  h.doc = parse_shard_file(dir, h.file);
  const nlohmann::json& j = h.doc;
  try {
    if (!j.is_object() || j.value("app", "") != "kf-hydrofoil" || !j.contains("format") ||
        j.at("format") != shard_format)
      throw usage_error("merge: " + h.file + ": not a shard file of this kf-hydrofoil (format " +
                        std::to_string(shard_format) + ")");
    h.build = j.at("build").get<std::string>();
    h.args = j.at("options").get<std::vector<std::string>>();
    constexpr std::int64_t most = std::numeric_limits<int>::max();
    h.shard.count = static_cast<int>(whole_in(j.at("shard"), "count", 1, most));
    h.shard.index = static_cast<int>(whole_in(j.at("shard"), "index", 0, most));
    if (!(h.shard.index < h.shard.count))
      throw bad_shard("shard " + name(h.shard) + " is not i/n with 0 <= i < n");
    h.jobs = static_cast<std::size_t>(whole_in(j, "jobs", 1, most));
    h.threads = static_cast<unsigned>(whole_in(j, "threads", 1, max_shard_threads));
    if (const nlohmann::json& w = j.at("wall_time_s"); !(w.is_number() && w.get<double>() >= 0))
      throw bad_shard("'wall_time_s' is " + w.dump() + ", not a time");
    if (!j.at("timeseries").is_array()) throw bad_shard("'timeseries' is not a list");
    for (const nlohmann::json& t : j.at("timeseries")) {
      const auto c = static_cast<std::size_t>(whole_in(t, "case", 0, most));
      shard_file_entry e{t.at("file").get<std::string>(),
                         static_cast<std::uint64_t>(
                             whole_in(t, "bytes", 0, std::numeric_limits<std::int64_t>::max())),
                         checksum_field(t, "fnv1a64")};
      if (!h.timeseries.emplace(c, std::move(e)).second)
        throw bad_shard("two time series of case " + std::to_string(c));
    }
    h.records_hash = checksum_field(j, "records_fnv1a64");
    if (!j.at("records").is_array()) throw bad_shard("'records' is not a list");
  } catch (const nlohmann::json::exception& e) {
    throw usage_error("merge: " + h.file + ": malformed shard file (" + e.what() + ")");
  } catch (const bad_shard& e) {
    throw usage_error("merge: " + h.file + ": malformed shard file (" + e.what() + ")");
  }
  return h;
}

/// The canonical options as (flag, value) pairs, value empty for a flag.
inline std::vector<std::pair<std::string, std::string>> option_pairs(
    const std::vector<std::string>& args) {
  std::vector<std::pair<std::string, std::string>> p;
  for (std::size_t k = 0; k < args.size(); ++k) {
    if (k + 1 < args.size() && args[k + 1].rfind("--", 0) != 0) {
      p.emplace_back(args[k], args[k + 1]);
      ++k;
    } else {
      p.emplace_back(args[k], "");
    }
  }
  return p;
}

/// "--runs 3 against --runs 4": the first option in which two canonical command lines differ
/// (a repeatable option with all its values: "--gnss-outage 10:5 --gnss-outage 50:5").
inline std::string first_difference(const std::vector<std::string>& a,
                                    const std::vector<std::string>& b) {
  const auto pa = option_pairs(a), pb = option_pairs(b);
  auto find = [](const auto& pairs, const std::string& flag) {
    std::vector<std::string> values;
    for (const auto& [f, v] : pairs)
      if (f == flag) values.push_back(v);
    return values;
  };
  auto shown = [](const std::string& flag, const std::vector<std::string>& values) {
    if (values.empty()) return "no " + flag;
    std::string s;
    for (const std::string& v : values)
      s += (s.empty() ? "" : " ") + (v.empty() ? flag : flag + " " + v);
    return s;
  };
  std::vector<std::string> flags;
  for (const auto& [f, v] : pa) flags.push_back(f);
  for (const auto& [f, v] : pb) flags.push_back(f);
  for (const std::string& f : flags) {
    const auto va = find(pa, f), vb = find(pb, f);
    if (va != vb) return shown(f, va) + " against " + shown(f, vb);
  }
  return "the same options in another order";
}

/// A campaign put back together: the options of its shards, the largest thread count any shard
/// used, the cases, every run's record at its run index, and per case the CSV of its run 0.
struct merged_campaign {
  campaign options;
  unsigned threads = 1;
  std::vector<case_spec> cases;
  run_records records;
  std::vector<std::string> timeseries;  ///< [case] the verified bytes of its CSV; none for --sweep
  int shards = 0;
};

/// The name of the first value in j (a re-encoded record) that exact() wrote as the hex string of
/// its bits, which it does for NaN and the infinities alone; empty when every value is finite.
inline std::string first_non_finite(const nlohmann::ordered_json& j, const std::string& at) {
  if (j.is_string()) return at;
  if (j.is_object()) {
    for (auto it = j.begin(); it != j.end(); ++it)
      if (std::string f = first_non_finite(it.value(), it.key()); !f.empty()) return f;
  } else if (j.is_array()) {
    for (std::size_t k = 0; k < j.size(); ++k)
      if (std::string f = first_non_finite(j[k], at + "[" + std::to_string(k) + "]"); !f.empty())
        return f;
  }
  return {};
}

/// Reads a campaign back from its canonical command line (shard.json's "options"): nothing when
/// the options are not those of a whole run; throws usage_error when they do not parse.
using campaign_parser = std::function<std::optional<campaign>(const std::vector<std::string>&)>;

/// Reads and checks the shard folders of one campaign; throws usage_error (exit 2) with one
/// sentence for anything that would not give the single-machine result.
inline merged_campaign merge_shards(const std::vector<std::filesystem::path>& dirs,
                                    const campaign_parser& parse_options) {
  std::vector<shard_header_data> shards;
  for (const std::filesystem::path& d : dirs) shards.push_back(read_shard_header(d));

  for (const shard_header_data& s : shards)
    if (s.build != build_id())
      throw usage_error("merge: " + s.file + " was written by another build of kf-hydrofoil (" +
                        s.build + "; this is " + build_id() +
                        "): merge with the program that ran the shards");
  const shard_header_data& first = shards.front();
  const int n = first.shard.count;
  for (const shard_header_data& s : shards)
    if (s.shard.count != n)
      throw usage_error("merge: " + first.dir.string() + " is shard " + name(first.shard) +
                        " but " + s.dir.string() + " is shard " + name(s.shard) +
                        ": the shards of one campaign share n");
  for (const shard_header_data& s : shards)
    if (s.args != first.args)
      throw usage_error("merge: " + first.dir.string() + " and " + s.dir.string() +
                        " ran different options (" + first_difference(first.args, s.args) +
                        "): they are not shards of one campaign");
  std::vector<int> owner(static_cast<std::size_t>(n), -1);
  for (std::size_t k = 0; k < shards.size(); ++k) {
    int& o = owner[static_cast<std::size_t>(shards[k].shard.index)];
    if (o >= 0)
      throw usage_error("merge: shard " + name(shards[k].shard) + " is given twice (" +
                        shards[static_cast<std::size_t>(o)].dir.string() + " and " +
                        shards[k].dir.string() + ")");
    o = static_cast<int>(k);
  }
  std::vector<std::string> missing;
  for (int i = 0; i < n; ++i)
    if (owner[static_cast<std::size_t>(i)] < 0) missing.push_back(name(shard_spec{i, n}));
  if (!missing.empty()) {
    std::string list;
    for (const std::string& m : missing) list += (list.empty() ? "" : ", ") + m;
    throw usage_error("merge: " + std::string(missing.size() == 1 ? "shard " : "shards ") + list +
                      (missing.size() == 1 ? " is" : " are") + " missing (a campaign of " +
                      std::to_string(n) + " shards needs 0/" + std::to_string(n) + " ... " +
                      std::to_string(n - 1) + "/" + std::to_string(n) + ", each once)");
  }

  merged_campaign m;
  m.shards = n;
  {
    std::optional<campaign> c;
    try {
      c = parse_options(first.args);
    } catch (const usage_error& e) {
      throw usage_error("merge: " + first.file + ": its options do not parse (" + e.what() + ")");
    }
    if (!c) throw usage_error("merge: " + first.file + ": its options are not those of a run");
    m.options = *c;
  }
  for (const shard_header_data& s : shards) m.threads = std::max(m.threads, s.threads);
  m.cases = build_cases(m.options);
  // Every count is checked against the files before anything of the campaign's size is made:
  // options that claim 100000 runs of every filter must not cost gigabytes before the shards
  // are found to hold a few records.
  std::size_t total = 0;
  for (const case_spec& cs : m.cases) total += static_cast<std::size_t>(cs.runs);
  for (const shard_header_data& s : shards) {
    if (s.jobs != total)
      throw usage_error("merge: " + s.file + ": malformed shard file (" + std::to_string(s.jobs) +
                        " jobs, its options make " + std::to_string(total) + ")");
    const auto i = static_cast<std::size_t>(s.shard.index);
    const auto count = static_cast<std::size_t>(n);
    const std::size_t mine = total / count + (i < total % count ? 1 : 0);  // j ≡ i (mod n)
    if (const std::size_t held = s.doc.at("records").size(); held != mine)
      throw usage_error("merge: " + s.file + ": malformed shard file (it holds " +
                        std::to_string(held) + " runs, shard " + name(s.shard) + " has " +
                        std::to_string(mine) + " (truncated or edited?))");
  }
  m.records = run_records(m.cases);

  for (const shard_header_data& s : shards) {
    const std::vector<job> expected = shard_jobs(m.cases, s.shard);
    std::vector<nlohmann::ordered_json> written;  // the records encoded again, for the checksum
    written.reserve(expected.size());
    try {
      const nlohmann::json& records = s.doc.at("records");
      if (records.size() != expected.size())
        throw bad_shard("it holds " + std::to_string(records.size()) + " runs, shard " +
                        name(s.shard) + " has " + std::to_string(expected.size()) +
                        " (truncated or edited?)");
      for (std::size_t k = 0; k < expected.size(); ++k) {
        const nlohmann::json& r = records[k];
        const job jb = expected[k];
        const case_spec& cs = m.cases[jb.c];
        if (r.at("case").get<std::size_t>() != jb.c || r.at("run").get<int>() != jb.i ||
            r.at("seed").get<std::uint64_t>() != cs.options.seed + static_cast<std::uint64_t>(jb.i))
          throw bad_shard("record " + std::to_string(k) + " is not run " + std::to_string(jb.i) +
                          " of case " + std::to_string(jb.c) + " (edited?)");
        run_summary& summary = m.records.summaries[jb.c][static_cast<std::size_t>(jb.i)];
        summary = read_record(r);
        nlohmann::ordered_json again = shard_record(cs, jb, summary);
        if (const std::string f = first_non_finite(again, "record"); !f.empty())
          throw bad_shard("record " + std::to_string(k) + " (run " + std::to_string(jb.i) +
                          " of case " + std::to_string(jb.c) + ") holds a non-finite '" + f +
                          "', which no run that finished writes");
        written.push_back(std::move(again));
      }
      if (records_checksum(written) != s.records_hash)
        throw usage_error("merge: " + s.file + " (shard " + name(s.shard) +
                          "): its records do not match the checksum it wrote (edited or "
                          "corrupted?)");
    } catch (const nlohmann::json::exception& e) {
      throw usage_error("merge: " + s.file + ": malformed shard file (" + e.what() + ")");
    } catch (const bad_shard& e) {
      throw usage_error("merge: " + s.file + ": malformed shard file (" + e.what() + ")");
    }
  }

  // The time series of each case's run 0, from the shard that ran it (job j in shard j mod n).
  m.timeseries.resize(m.cases.size());
  if (!m.options.sweep) {
    std::size_t j0 = 0;  // the job number of run 0 of case c
    for (std::size_t c = 0; c < m.cases.size(); ++c) {
      const shard_header_data& s =
          shards[static_cast<std::size_t>(owner[j0 % static_cast<std::size_t>(n)])];
      const std::string file = timeseries_file(m.cases[c].filter);
      const std::string shown = (s.dir / file).string() + " (shard " + name(s.shard) + ")";
      const auto it = s.timeseries.find(c);
      std::error_code ec;
      const auto st = std::filesystem::symlink_status(s.dir / file, ec);
      if (it == s.timeseries.end() || it->second.file != file || ec || !std::filesystem::exists(st))
        throw usage_error("merge: " + (s.dir / file).string() + " is missing (shard " +
                          name(s.shard) + " ran the first seed of filter " +
                          name(m.cases[c].filter) + ")");
      if (!std::filesystem::is_regular_file(st))
        throw usage_error("merge: " + shown + " is " +
                          (std::filesystem::is_symlink(st) ? "a symbolic link" : "not a file") +
                          ", not the file the shard wrote");
      std::string bytes;
      try {
        bytes = read_whole_file(s.dir / file);
      } catch (const std::runtime_error& e) {
        throw usage_error("merge: " + shown + ": " + e.what());
      }
      if (bytes.size() != it->second.bytes)
        throw usage_error("merge: " + shown + " holds " + std::to_string(bytes.size()) +
                          " bytes, the shard wrote " + std::to_string(it->second.bytes) +
                          " (truncated or replaced?)");
      if (kf_examples::fnv1a64().add(bytes).hex() != it->second.hash)
        throw usage_error("merge: " + shown +
                          " does not match the checksum the shard wrote (edited or replaced?)");
      m.timeseries[c] = std::move(bytes);
      j0 += static_cast<std::size_t>(m.cases[c].runs);
    }
  }
  return m;
}

}  // namespace hydrofoil
