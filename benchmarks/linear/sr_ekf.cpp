// SPDX-License-Identifier: MIT
// linear_bench: kf::sr_ekf's predict and update at N = 2, 6, 13 and 30 (linear/system.hpp).
#include "kf/sr_ekf.hpp"

#include "linear/system.hpp"

namespace {
template <class P>
using sr_ekf = kf::sr_ekf<P>;
}  // namespace

KF_LINEAR_FILTER_BENCHES(sr_ekf);
