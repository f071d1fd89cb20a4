// SPDX-License-Identifier: MIT
// libFuzzer target: kf-hydrofoil's command line (examples/hydrofoil/app/command_line.hpp). The
// bytes are split on NUL into up to 20 arguments after the program name and handed to
// parse_command_line, the function main calls first; nothing is run and nothing is written. The
// contract checked:
//
// - parse_command_line returns (an invocation, or nothing after printing the help) or throws
//   hydrofoil::usage_error with a message (main exits 2 on it); any other exception, a crash,
//   a leak or undefined behaviour is a finding;
// - an accepted run is within the documented ranges: at least one filter and none twice, 1 to
//   100000 runs, 1 to 1024 threads, a finite positive sigma_hm, --F literal with the article
//   filter only, a shard 0 <= i < n, a non-empty output folder;
// - its canonical command line (canonical_args: what the shards of a campaign compare and what
//   merge parses back) parses again to the same canonical command line;
// - an accepted merge names at least one shard folder and an output folder, none of them empty.
//
// A violated invariant prints what it was and traps, which libFuzzer reports as a crash.
#include <cmath>
#include <cstddef>
#include <cstdint>
#include <cstdio>
#include <cstring>
#include <exception>
#include <optional>
#include <sstream>
#include <string>
#include <variant>
#include <vector>

#include "hydrofoil/app/command_line.hpp"

namespace {

using hydrofoil::app::app_options;
using hydrofoil::app::invocation;
using hydrofoil::app::merge_options;
using hydrofoil::app::resume_options;

/// Arguments beyond the program name that one input can give.
constexpr std::size_t max_arguments = 20;

void require(bool condition, const char* what) {
  if (condition) return;
  std::fprintf(stderr, "options_fuzz: invariant violated: %s\n", what);
  __builtin_trap();
}

/// The outcome of one parse: an invocation, the help, or a usage error.
struct parse_outcome {
  std::optional<invocation> parsed;
  bool usage_error = false;
  std::string help;
};

parse_outcome parse(const std::vector<std::string>& args) {
  std::vector<const char*> argv;
  argv.reserve(args.size() + 1);
  for (const std::string& a : args) argv.push_back(a.c_str());
  argv.push_back(nullptr);
  parse_outcome r;
  std::ostringstream help;
  try {
    r.parsed = hydrofoil::app::parse_command_line(static_cast<int>(args.size()), argv.data(), help);
  } catch (const hydrofoil::usage_error& e) {
    require(e.what()[0] != '\0', "a usage_error without a message");
    r.usage_error = true;
  } catch (const std::exception& e) {
    std::fprintf(stderr, "options_fuzz: parse_command_line threw a non-usage error: %s\n",
                 e.what());
    require(false, "every bad command line is a usage_error (main would exit 1, not 2)");
  }
  r.help = help.str();
  return r;
}

void check_run(const app_options& o) {
  require(!o.filters.empty(), "no filter");
  for (std::size_t i = 0; i < o.filters.size(); ++i)
    for (std::size_t j = i + 1; j < o.filters.size(); ++j)
      require(o.filters[i] != o.filters[j], "a filter listed twice");
  require(o.runs >= 1 && o.runs <= 100000, "--runs out of [1, 100000]");
  require(o.threads >= 1 && o.threads <= 1024, "--threads out of [1, 1024]");
  require(std::isfinite(o.sigma_hm) && o.sigma_hm > 0, "--sigma-hm not finite and positive");
  if (o.F_variant == hydrofoil::error_model::variant::literal)
    for (hydrofoil::filter_id f : o.filters)
      require(f == hydrofoil::filter_id::article, "--F literal with one of kf's filters");
  if (o.shard)
    require(o.shard->count >= 1 && o.shard->index >= 0 && o.shard->index < o.shard->count,
            "a shard outside 0 <= i < n");
  require(!o.out.empty(), "an empty output folder");

  // The canonical command line reads back as itself.
  const std::vector<std::string> canonical = hydrofoil::app::canonical_args(o);
  std::vector<std::string> again{"kf-hydrofoil"};
  again.insert(again.end(), canonical.begin(), canonical.end());
  const parse_outcome back = parse(again);
  require(!back.usage_error && back.parsed, "the canonical command line is not accepted");
  const app_options* o2 = std::get_if<app_options>(&*back.parsed);
  require(o2 != nullptr, "the canonical command line is not a run");
  require(hydrofoil::app::canonical_args(*o2) == canonical,
          "the canonical command line does not read back as itself");
}

void check_merge(const merge_options& m) {
  require(!m.shards.empty(), "merge without shard folders");
  for (const auto& dir : m.shards) require(!dir.empty(), "merge with an empty shard folder");
  require(!m.out.empty(), "merge with an empty output folder");
}

void check_resume(const resume_options& r) {
  require(!r.out.empty(), "--resume with an empty folder");
  require(r.threads >= 1, "--resume with no thread");
}

}  // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
  // Each NUL ends an argument; the last one needs none ("a\0b" and "a\0b\0" are a, b).
  std::vector<std::string> args{"kf-hydrofoil"};
  std::size_t begin = 0;
  while (begin < size && args.size() <= max_arguments) {
    const void* nul = std::memchr(data + begin, 0, size - begin);
    const std::size_t end =
        nul != nullptr ? static_cast<std::size_t>(static_cast<const std::uint8_t*>(nul) - data)
                       : size;
    args.emplace_back(reinterpret_cast<const char*>(data + begin), end - begin);
    begin = end + 1;
  }

  const parse_outcome r = parse(args);
  if (r.usage_error) return 0;
  if (!r.parsed) {
    require(!r.help.empty(), "neither an invocation nor the help");
    return 0;
  }
  if (const app_options* o = std::get_if<app_options>(&*r.parsed))
    check_run(*o);
  else if (const merge_options* m = std::get_if<merge_options>(&*r.parsed))
    check_merge(*m);
  else
    check_resume(std::get<resume_options>(*r.parsed));
  return 0;
}
