// SPDX-License-Identifier: MIT
// libFuzzer target: kf-hydrofoil's merge (examples/hydrofoil/runs/shard.hpp, merge_shards) on a
// shard folder whose files are arbitrary. The bytes up to the first NUL are shard.json (the text
// "@BUILD@" replaced by this program's build_id(), so that the seeds, which are real shard files,
// get past the build check); the bytes after it are timeseries_ekf.csv (no CSV without a NUL).
// Both are written into one temporary folder, and merge_shards reads it as the one shard of a
// campaign, with the app's own parser of the options (campaign_from_args). The contract checked:
//
// - merge_shards returns or throws hydrofoil::usage_error, whose message is one line starting
//   "merge: "; any other exception, a crash, a leak or undefined behaviour is a finding;
// - what it returns is a whole campaign: one shard, every run's record finite (encoded again it
//   holds no hex-coded NaN or infinity), and each time series the bytes of the CSV given.
//
// A violated invariant prints what it was and traps, which libFuzzer reports as a crash.
#include <stdlib.h>

#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <filesystem>
#include <fstream>
#include <string>
#include <string_view>

#include "hydrofoil/app/command_line.hpp"
#include "hydrofoil/runs/shard.hpp"

namespace {

void require(bool ok, const char* what) {
  if (!ok) {
    std::fprintf(stderr, "merge_fuzz: contract violated: %s\n", what);
    std::abort();
  }
}

/// The folder every input is written into, made once per process.
const std::filesystem::path& shard_dir() {
  static const std::filesystem::path dir = [] {
    std::string pattern = (std::filesystem::temp_directory_path() / "merge_fuzz.XXXXXX").string();
    require(::mkdtemp(pattern.data()) != nullptr, "cannot create a temporary folder");
    return std::filesystem::path(pattern);
  }();
  return dir;
}

void write_file(const std::filesystem::path& path, std::string_view bytes) {
  std::ofstream f(path, std::ios::binary | std::ios::trunc);
  f.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
  f.flush();
  require(static_cast<bool>(f), "cannot write the shard folder");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  const std::string_view input(reinterpret_cast<const char*>(data), size);
  const std::size_t nul = input.find('\0');
  std::string shard(input.substr(0, nul));
  for (std::size_t at = shard.find("@BUILD@"); at != std::string::npos;
       at = shard.find("@BUILD@", at + 1))
    shard.replace(at, 7, hydrofoil::build_id());
  const std::filesystem::path& dir = shard_dir();
  write_file(dir / hydrofoil::shard_file_name, shard);
  std::error_code ec;
  const std::filesystem::path csv = dir / "timeseries_ekf.csv";
  std::filesystem::remove(csv, ec);
  const bool with_csv = nul != std::string_view::npos;
  if (with_csv) write_file(csv, input.substr(nul + 1));

  try {
    const hydrofoil::merged_campaign m =
        hydrofoil::merge_shards({dir}, hydrofoil::app::campaign_from_args);
    require(m.shards == 1, "one shard merged as another count");
    require(m.records.summaries.size() == m.cases.size(), "records for other cases");
    for (std::size_t c = 0; c < m.cases.size(); ++c) {
      require(m.records.summaries[c].size() == static_cast<std::size_t>(m.cases[c].runs),
              "a case without all its runs");
      for (int i = 0; i < m.cases[c].runs; ++i) {
        const hydrofoil::job jb{c, i};
        require(hydrofoil::first_non_finite(
                    hydrofoil::shard_record(m.cases[c], jb,
                                            m.records.summaries[c][static_cast<std::size_t>(i)]),
                    "record")
                    .empty(),
                "a merged record holds a non-finite value");
      }
    }
    if (!m.options.sweep)  // a sweep writes no time series
      for (const std::string& ts : m.timeseries)
        require(with_csv && ts == input.substr(nul + 1), "a time series that is not the CSV given");
  } catch (const hydrofoil::usage_error& e) {
    const std::string_view what = e.what();
    require(what.rfind("merge: ", 0) == 0, "a merge error that does not start with 'merge: '");
    require(what.find('\n') == std::string_view::npos, "a merge error of more than one line");
  }
  return 0;
}
