// SPDX-License-Identifier: MIT
// linear_bench: kf::ekf's predict and update at N = 2, 6, 13 and 30 (linear/system.hpp).
#include "kf/ekf.hpp"

#include "linear/system.hpp"

namespace {
template <class P>
using ekf = kf::ekf<P>;
}  // namespace

KF_LINEAR_FILTER_BENCHES(ekf);
