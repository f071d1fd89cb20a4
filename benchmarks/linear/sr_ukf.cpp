// SPDX-License-Identifier: MIT
// linear_bench: kf::sr_ukf's predict and update at N = 2 and 6 (linear/system.hpp); N = 13 and 30
// are in sr_ukf_large.cpp. The square-root UKF is the costliest filter to compile, and g++'s time
// grows faster than linearly with the Eigen types one unit instantiates, so its sizes are split.
#include "kf/sr_ukf.hpp"

#include "linear/system.hpp"

namespace {
template <class P>
using sr_ukf = kf::sr_ukf<P>;
}  // namespace

KF_LINEAR_FILTER_BENCH(sr_ukf, 2);
#ifndef KF_BENCHMARK_SMOKE  // CI's smoke build: 2 here and 13 in sr_ukf_large.cpp
KF_LINEAR_FILTER_BENCH(sr_ukf, 6);
#endif
