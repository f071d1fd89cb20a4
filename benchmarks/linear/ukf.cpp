// SPDX-License-Identifier: MIT
// linear_bench: kf::ukf's predict and update at N = 2, 6, 13 and 30 (linear/system.hpp).
#include "kf/ukf.hpp"

#include "linear/system.hpp"

namespace {
template <class P>
using ukf = kf::ukf<P>;
}  // namespace

KF_LINEAR_FILTER_BENCHES(ukf);
