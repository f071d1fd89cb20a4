// SPDX-License-Identifier: MIT
// kf::monte_carlo: runs a seeded simulation many times, spread over std::threads, each run with
// its own kf::random_generator whose seed depends on the campaign's seed and the run's index
// alone, and returns the results in run order. So the outcome is the same bit for bit for any
// number of threads, and a consistency test over 200 runs is as reproducible as one run.
// A run that throws stops the campaign and its exception reaches the caller (the lowest-indexed
// failing run's, again whatever the threads); no thread is left running and nothing calls
// std::terminate. Nothing is reported from the worker threads, which is what makes the runner
// usable inside a doctest TEST_CASE (doctest's CHECKs are not thread-safe): the runs return
// values, and the calling thread CHECKs them.
#pragma once

#include <algorithm>
#include <atomic>
#include <concepts>
#include <cstddef>
#include <cstdint>
#include <exception>
#include <mutex>
#include <optional>
#include <thread>
#include <type_traits>
#include <utility>
#include <vector>

#include "kf/random.hpp"

namespace kf {

/// The seed of run `index` of a campaign seeded with `seed`: output number index + 1 of the
/// splitmix64 sequence started at `seed` (the scheme kf::random_generator seeds itself with),
/// computed directly. Distinct indices give well-mixed, distinct seeds (splitmix64's output
/// function is a bijection), so neighbouring runs are not correlated the way `seed + index`
/// seeds of a weakly mixing generator can be.
constexpr std::uint64_t run_seed(std::uint64_t seed, std::uint64_t index) {
  std::uint64_t state = seed + index * 0x9e3779b97f4a7c15ULL;  // splitmix64's state after index
  return detail::splitmix64(state);                            // steps, then one more
}

/// The result type of one run: what `Run` returns for (run index, generator).
template <class Run>
using monte_carlo_result_t =
    std::remove_cvref_t<std::invoke_result_t<const Run&, std::size_t, random_generator&>>;

/// A Monte Carlo runner over a fixed number of threads.
class monte_carlo {
 public:
  /// `threads` workers (the calling thread is one of them); 0 means
  /// std::thread::hardware_concurrency(), or 1 where that is unknown.
  explicit monte_carlo(unsigned threads = 0)
      : threads_(threads != 0 ? threads : std::max(1u, std::thread::hardware_concurrency())) {}

  /// The number of workers, at least 1.
  unsigned threads() const noexcept { return threads_; }

  /// Runs run_one(i, rng) for i = 0 … count − 1, each with rng = random_generator(run_seed(seed,
  /// i)), and returns the results with result i from run i. run_one is called concurrently from
  /// several threads through a const reference: it must not modify shared state without
  /// synchronisation, and must not call doctest's CHECK or REQUIRE (return what to check).
  ///
  /// If runs throw, the others already started finish, no new run starts, and the exception of
  /// the lowest-indexed failing run is rethrown here once every thread has joined. An exception
  /// from starting a thread (std::system_error) propagates likewise.
  template <class Run>
  requires std::invocable<const Run&, std::size_t, random_generator&>
      std::vector<monte_carlo_result_t<Run>> run(std::size_t count, std::uint64_t seed,
                                                 const Run& run_one)
  const {
    using result = monte_carlo_result_t<Run>;
    static_assert(!std::is_void_v<result>,
                  "kf::monte_carlo::run: a run must return its result (collect and CHECK it on "
                  "the calling thread); it returns void");
    static_assert(std::is_move_constructible_v<result>,
                  "kf::monte_carlo::run: a run's result must be move-constructible");

    std::vector<std::optional<result>> slots(count);
    std::atomic<std::size_t> next{0};
    std::atomic<bool> stop{false};
    std::mutex failure_mutex;
    std::size_t failure_index = count;
    std::exception_ptr failure;

    // Indices are handed out in increasing order, so once run f has failed every index still to
    // hand out exceeds f: stopping there loses no lower-indexed failure, and the runs below f,
    // all handed out already, finish. Hence the reported failure is the lowest-indexed one.
    const auto worker = [&]() noexcept {
      while (!stop.load(std::memory_order_acquire)) {
        const std::size_t i = next.fetch_add(1, std::memory_order_relaxed);
        if (i >= count) return;
        try {
          random_generator rng(run_seed(seed, i));
          slots[i].emplace(run_one(i, rng));
        } catch (...) {
          const std::lock_guard<std::mutex> lock(failure_mutex);
          if (i < failure_index) {
            failure_index = i;
            failure = std::current_exception();
          }
          stop.store(true, std::memory_order_release);
        }
      }
    };

    const std::size_t workers = std::min<std::size_t>(threads_, std::max<std::size_t>(count, 1));
    {
      std::vector<std::jthread> pool;  // a jthread joins on destruction, also when unwinding
      pool.reserve(workers - 1);
      try {
        for (std::size_t t = 1; t < workers; ++t) pool.emplace_back(worker);
      } catch (...) {
        stop.store(true, std::memory_order_release);
        throw;
      }
      worker();
    }
    if (failure) std::rethrow_exception(failure);

    std::vector<result> results;
    results.reserve(count);
    for (std::optional<result>& slot : slots) results.push_back(std::move(*slot));
    return results;
  }

 private:
  unsigned threads_;
};

}  // namespace kf
