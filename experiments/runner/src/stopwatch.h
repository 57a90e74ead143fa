// Wall-clock timing of the runner's stages (the timings it prints and writes to timings.json).
// Internal to the runner.
#pragma once

#include <chrono>

namespace bacsim::runner {

using Clock = std::chrono::steady_clock;

// [s] from a to b.
inline double Seconds(Clock::time_point a, Clock::time_point b) { return std::chrono::duration<double>(b - a).count(); }

}  // namespace bacsim::runner
