// SPDX-License-Identifier: MIT
// A one-line progress bar for the Monte Carlo, drawn on stderr only when stderr is a terminal
// (isatty), so that logs, pipes and CTest see nothing of it. Not thread-safe by itself: the
// Monte Carlo calls tick() under its own lock.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace hydrofoil::app {

class progress_bar {
 public:
  progress_bar(std::string label, int total)
      : label_(std::move(label)), total_(total), enabled_(::isatty(STDERR_FILENO) == 1) {
    draw();
  }
  progress_bar(const progress_bar&) = delete;
  progress_bar& operator=(const progress_bar&) = delete;
  ~progress_bar() { finish(); }

  /// One more run done.
  void tick() {
    ++done_;
    draw();
  }

  /// Clears the line (idempotent).
  void finish() {
    if (!enabled_ || finished_) return;
    finished_ = true;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }

 private:
  void draw() {
    if (!enabled_ || finished_) return;
    constexpr int width = 30;
    const int filled = total_ > 0 ? done_ * width / total_ : width;
    const double elapsed =
        std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r%s [%s] %d/%d runs, %.0f s", label_.c_str(), bar.c_str(), done_, total_,
                 elapsed);
    std::fflush(stderr);
  }

  std::string label_;
  int total_ = 0;
  int done_ = 0;
  bool enabled_ = false;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace hydrofoil::app
