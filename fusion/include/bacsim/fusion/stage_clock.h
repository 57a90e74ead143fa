// Time spent in a stage of a pipeline, summed over calls: wall time and the calling thread's CPU
// time. The runner's timings.json adds these up per stage (camera stages, stages B and C).
#pragma once

#include <time.h>

#include <chrono>

namespace bacsim::fusion {

struct StageClock {
  double wall_s = 0.0;  // [s] summed wall time
  double cpu_s = 0.0;   // [s] summed CPU time of the calling thread
  StageClock& operator+=(const StageClock& o) {
    wall_s += o.wall_s;
    cpu_s += o.cpu_s;
    return *this;
  }
  StageClock& operator-=(const StageClock& o) {
    wall_s -= o.wall_s;
    cpu_s -= o.cpu_s;
    return *this;
  }
};

inline double ThreadCpuSeconds() {
  timespec ts{};
  clock_gettime(CLOCK_THREAD_CPUTIME_ID, &ts);
  return static_cast<double>(ts.tv_sec) + 1e-9 * static_cast<double>(ts.tv_nsec);
}

// Adds the time from its construction to its destruction to a StageClock.
class StageTimer {
 public:
  explicit StageTimer(StageClock* clock)
      : clock_(clock), wall0_(std::chrono::steady_clock::now()), cpu0_(ThreadCpuSeconds()) {}
  ~StageTimer() {
    clock_->wall_s += std::chrono::duration<double>(std::chrono::steady_clock::now() - wall0_).count();
    clock_->cpu_s += ThreadCpuSeconds() - cpu0_;
  }
  StageTimer(const StageTimer&) = delete;
  StageTimer& operator=(const StageTimer&) = delete;

 private:
  StageClock* clock_;
  std::chrono::steady_clock::time_point wall0_;
  double cpu0_;
};

}  // namespace bacsim::fusion
