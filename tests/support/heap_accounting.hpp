// SPDX-License-Identifier: MIT
// Heap accounting for tests that prove a step never allocates. Eigen's own allocations are
// trapped with EIGEN_RUNTIME_NO_MALLOC (its check is an eigen_assert, re-routed here so that it
// counts in Release builds too), every other allocation by a counting global operator new.
// Include it first in a test's translation unit, before anything that includes Eigen, and in one
// translation unit per executable (it replaces the global operator new).
#pragma once

#ifdef EIGEN_CORE_MODULE_H
#error "support/heap_accounting.hpp must be included before any Eigen header"
#endif

#include <atomic>
#include <cstddef>
#include <cstdlib>
#include <new>

namespace kf::testing {
inline std::atomic<long> eigen_malloc_violations{0};
inline std::atomic<long> operator_new_calls{0};
}  // namespace kf::testing

// Test support that would otherwise link code compiled with another Eigen configuration reads this
// (support/linear_models.hpp).
#define KF_TESTING_HEAP_ACCOUNTING
#define EIGEN_RUNTIME_NO_MALLOC
#define eigen_assert(x)                                                                     \
  do {                                                                                      \
    if (!(x)) kf::testing::eigen_malloc_violations.fetch_add(1, std::memory_order_relaxed); \
  } while (false)

#include <Eigen/Core>

// Out of line, so that g++ does not see the malloc and free inside them where it inlines a
// container's new and delete (-Wmismatched-new-delete).
[[gnu::noinline]] void* operator new(std::size_t size) {
  kf::testing::operator_new_calls.fetch_add(1, std::memory_order_relaxed);
  if (void* p = std::malloc(size == 0 ? 1 : size)) return p;
  throw std::bad_alloc();
}
[[gnu::noinline]] void operator delete(void* p) noexcept { std::free(p); }
[[gnu::noinline]] void operator delete(void* p, std::size_t) noexcept { std::free(p); }

namespace kf::testing {

/// Counts allocations of both kinds over a scope in which Eigen may not allocate.
class heap_guard {
 public:
  heap_guard() : before_(operator_new_calls.load()), eigen_before_(eigen_malloc_violations.load()) {
    Eigen::internal::set_is_malloc_allowed(false);
  }
  ~heap_guard() { Eigen::internal::set_is_malloc_allowed(true); }
  heap_guard(const heap_guard&) = delete;
  heap_guard& operator=(const heap_guard&) = delete;
  long allocations() const {
    return (operator_new_calls.load() - before_) + (eigen_malloc_violations.load() - eigen_before_);
  }

 private:
  long before_;
  long eigen_before_;
};

}  // namespace kf::testing
