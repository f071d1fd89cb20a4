// SPDX-License-Identifier: MIT
// The error of an input the user gave that the program cannot use: a bad option, an output
// folder that cannot be written, shard folders that are not one campaign. main reports it on one
// line and exits 2. It lives below the command line because the output folder and the merge of
// shards find such inputs too, and they must not depend on the command-line parser.
#pragma once

#include <stdexcept>

namespace hydrofoil {

/// A bad command line, an unusable output folder or unmergeable shards: one line, exit code 2.
struct usage_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace hydrofoil
