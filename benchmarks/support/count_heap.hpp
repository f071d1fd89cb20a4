// SPDX-License-Identifier: MIT
// Counts every heap allocation of a benchmark binary in kf_bench::heap_allocations
// (support/duty_cycle.hpp). Include it in exactly one translation unit of the binary: it
// interposes malloc. glibc resolves the executable's malloc first and __libc_malloc is its own, so
// Eigen's dynamic matrices, which allocate through std::malloc rather than operator new, are
// counted too. Not under AddressSanitizer, whose runtime owns malloc and free (an interposed malloc
// would hand its free pointers it never allocated): the sanitizer build runs the benchmarks as
// smoke tests only, without the counter.
#pragma once

#include <cstddef>

#include "support/duty_cycle.hpp"

#if defined(__SANITIZE_ADDRESS__)
#define KF_BENCH_COUNTS_HEAP 0
#elif defined(__has_feature)
#if __has_feature(address_sanitizer)
#define KF_BENCH_COUNTS_HEAP 0
#endif
#endif
#ifndef KF_BENCH_COUNTS_HEAP
#define KF_BENCH_COUNTS_HEAP 1
#endif

#if KF_BENCH_COUNTS_HEAP
extern "C" void* __libc_malloc(std::size_t size);
extern "C" void* malloc(std::size_t size) noexcept {
  kf_bench::heap_allocations.fetch_add(1, std::memory_order_relaxed);
  return __libc_malloc(size);
}
namespace kf_bench {
inline const bool heap_counting_on = (heap_counted = true);
}  // namespace kf_bench
#endif
