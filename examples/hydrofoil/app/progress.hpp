// SPDX-License-Identifier: MIT
// The Monte Carlo's progress on stderr. On a terminal, a one-line bar redrawn in place with the
// elapsed time and an estimate of the time left; otherwise (a log, a pipe, CTest) one line each
// time another tenth of the runs is done, or after 30 s without one, so that a long run in the
// background still says how far it is. Not thread-safe by itself: the Monte Carlo calls tick()
// under its own lock.
#pragma once

#include <unistd.h>

#include <chrono>
#include <cstdio>
#include <string>

namespace hydrofoil::app {

class progress_bar {
 public:
  progress_bar(std::string label, int total)
      : label_(std::move(label)), total_(total), tty_(::isatty(STDERR_FILENO) == 1) {
    if (tty_) draw();
  }
  progress_bar(const progress_bar&) = delete;
  progress_bar& operator=(const progress_bar&) = delete;
  ~progress_bar() { finish(); }

  /// One more run done.
  void tick() {
    ++done_;
    if (tty_) {
      draw();
      return;
    }
    // Off a terminal: a line at each new tenth, or when 30 s passed since the last line.
    const int tenth = total_ > 0 ? done_ * 10 / total_ : 10;
    const double now = elapsed();
    if (tenth > reported_tenth_ || now - last_line_ >= 30) {
      reported_tenth_ = tenth;
      last_line_ = now;
      std::fprintf(stderr, "%s: %d/%d runs (%d %%), %.0f s%s\n", label_.c_str(), done_, total_,
                   total_ > 0 ? done_ * 100 / total_ : 100, now, left().c_str());
      std::fflush(stderr);
    }
  }

  /// Clears the bar (idempotent).
  void finish() {
    if (!tty_ || finished_) return;
    finished_ = true;
    std::fprintf(stderr, "\r\033[K");
    std::fflush(stderr);
  }

 private:
  double elapsed() const {
    return std::chrono::duration<double>(std::chrono::steady_clock::now() - start_).count();
  }
  // ", about N s left" from the mean time per run so far (nothing before the first run).
  std::string left() const {
    if (done_ == 0 || done_ >= total_) return "";
    char text[48];
    std::snprintf(text, sizeof text, ", about %.0f s left", elapsed() / done_ * (total_ - done_));
    return text;
  }

  void draw() {
    if (finished_) return;
    constexpr int width = 30;
    const int filled = total_ > 0 ? done_ * width / total_ : width;
    std::string bar(static_cast<std::size_t>(filled), '#');
    bar.resize(width, '.');
    std::fprintf(stderr, "\r\033[K%s [%s] %d/%d runs, %.0f s%s", label_.c_str(), bar.c_str(), done_,
                 total_, elapsed(), left().c_str());
    std::fflush(stderr);
  }

  std::string label_;
  int total_ = 0;
  int done_ = 0;
  int reported_tenth_ = 0;
  double last_line_ = 0;
  bool tty_ = false;
  bool finished_ = false;
  std::chrono::steady_clock::time_point start_ = std::chrono::steady_clock::now();
};

}  // namespace hydrofoil::app
