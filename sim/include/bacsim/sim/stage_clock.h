// Time spent in a stage of the camera pipeline, summed over calls: wall time and the calling
// thread's CPU time (llvmpipe rasterises in the calling thread, LP_NUM_THREADS=0, so a render's CPU
// time is the thread's own).
#pragma once

#include <time.h>

#include <chrono>

namespace bacsim::sim {

struct StageClock {
  double wall_s = 0.0;  // [s] summed wall time
  double cpu_s = 0.0;   // [s] summed CPU time of the calling thread
  StageClock& operator+=(const StageClock& o) {
    wall_s += o.wall_s;
    cpu_s += o.cpu_s;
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

// The camera pipeline's stages.
struct CameraStageTimes {
  StageClock render;  // rasterising and reading back (Renderer::RenderGrey, motion-blur mean)
  StageClock noise;   // pixel noise
  StageClock detect;  // AprilTag detection with the corner refinement (full detections only)
  StageClock track;   // corner prediction and local refinement of tracked frames
  StageClock pose;    // board pose solves
  CameraStageTimes& operator+=(const CameraStageTimes& o) {
    render += o.render, noise += o.noise, detect += o.detect, track += o.track, pose += o.pose;
    return *this;
  }
};

}  // namespace bacsim::sim
