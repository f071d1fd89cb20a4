// SPDX-License-Identifier: MIT
// The 64-bit FNV-1a hash that kf's apps write beside their results so that a reader can tell a file
// or a record list from one that was truncated, edited or replaced: shard.json carries it for its
// records and for every CSV of the shard folder, and `kf-hydrofoil merge` refuses what does not
// match. FNV-1a is not a cryptographic hash (whoever edits a file on purpose can recompute it);
// it is chosen because it is short, has no dependency, and changes with any single changed byte:
// each step h ← (h ⊕ b)·p is a bijection of h for a given byte b, since p is odd.
#pragma once

#include <cstdint>
#include <cstdio>
#include <string>
#include <string_view>

namespace kf_examples {

class fnv1a64 {
 public:
  fnv1a64& add(std::string_view bytes) {
    for (const char c : bytes) {
      h_ ^= static_cast<unsigned char>(c);
      h_ *= 1099511628211ull;
    }
    return *this;
  }
  std::uint64_t value() const { return h_; }
  /// The 16 lower-case hex digits of value(), as the files hold it.
  std::string hex() const {
    char s[17];
    std::snprintf(s, sizeof s, "%016llx", static_cast<unsigned long long>(h_));
    return s;
  }

 private:
  std::uint64_t h_ = 14695981039346656037ull;
};

}  // namespace kf_examples
