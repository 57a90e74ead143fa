// A progress line on a terminal (stderr): items done, rate, time left. Quiet when stderr is not a
// terminal or progress is off. Used by the runner and `bacsim simulate`.
#pragma once

#include <unistd.h>

#include <algorithm>
#include <chrono>
#include <cstdio>
#include <mutex>
#include <string>

namespace bacsim::runner {

class Progress {
 public:
  using Clock = std::chrono::steady_clock;
  Progress(bool enabled, std::string what, int total, int already)
      : enabled_(enabled && isatty(STDERR_FILENO)),
        what_(std::move(what)),
        total_(total),
        done_(already),
        start_done_(already),
        start_(Clock::now()) {}
  void Step() {
    std::lock_guard<std::mutex> lock(mutex_);
    ++done_;
    if (!enabled_) return;
    const double el = std::chrono::duration<double>(Clock::now() - start_).count();
    const double rate = (done_ - start_done_) / std::max(el, 1e-9);
    const double left = rate > 0 ? (total_ - done_) / rate : 0.0;
    std::fprintf(stderr, "\r[bacsim] %s %d/%d  %.2f/s  %.0f s left   ", what_.c_str(), done_, total_, rate, left);
    if (done_ == total_) std::fprintf(stderr, "\n");
    std::fflush(stderr);
  }
  void Message(const std::string& m) {
    std::lock_guard<std::mutex> lock(mutex_);
    if (enabled_) std::fprintf(stderr, "[bacsim] %s\n", m.c_str());
  }

 private:
  bool enabled_;
  std::string what_;
  int total_, done_, start_done_;
  Clock::time_point start_;
  std::mutex mutex_;
};

}  // namespace bacsim::runner
