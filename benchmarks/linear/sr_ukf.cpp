// SPDX-License-Identifier: MIT
// linear_bench: kf::sr_ukf's predict and update at N = 2, 6, 13 and 30 (linear/system.hpp).
#include "kf/sr_ukf.hpp"

#include "linear/system.hpp"

namespace {
template <class P>
using sr_ukf = kf::sr_ukf<P>;
}  // namespace

KF_LINEAR_FILTER_BENCHES(sr_ukf);
