// SPDX-License-Identifier: MIT
// A command line, option or input file that cannot be used: kf-gnss-ins prints it as one line
// and exits with code 2 (the output folder's own refusals are kf_examples::folder_error, handled
// the same way).
#pragma once

#include <stdexcept>

namespace gnss_ins::app {

struct usage_error : std::runtime_error {
  using std::runtime_error::runtime_error;
};

}  // namespace gnss_ins::app
