// SPDX-License-Identifier: MIT
// linear_bench: kf::sr_ukf's predict and update at N = 13 and 30 (linear/system.hpp); N = 2 and 6
// are in sr_ukf.cpp, which says why the sizes are split.
#include "kf/sr_ukf.hpp"
#include "linear/system.hpp"

namespace {
template <class P>
using sr_ukf = kf::sr_ukf<P>;
}  // namespace

KF_LINEAR_FILTER_BENCH(sr_ukf, 13);
#ifndef KF_BENCHMARK_SMOKE  // CI's smoke build: 2 and 13
KF_LINEAR_FILTER_BENCH(sr_ukf, 30);
#endif
