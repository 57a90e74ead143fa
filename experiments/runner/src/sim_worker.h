// The runner's internals around its track simulator (Worker, bacsim/runner/sim_worker.h): timed
// workers, the thread stages' timings, the frame split, the references of a track.
#pragma once

#include <atomic>
#include <filesystem>
#include <functional>
#include <map>
#include <memory>
#include <mutex>
#include <string>
#include <vector>

#include "bacsim/noise/seed.h"
#include "bacsim/runner/sim_worker.h"
#include "bacsim/data/track.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/stage_clock.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/motion.h"
#include "bacsim/sim/tag_board.h"

namespace bacsim::runner {

// A worker for one thread of a ParallelFor whose times (and its construction's, as "setup") are
// added to *timings under prefix (with the lock) when the last copy of the pointer is dropped.
std::shared_ptr<Worker> TimedWorker(const scenario::Scenario& c, const sim::ScreenModel& screen,
                                    const sim::TagBoard& board, const std::filesystem::path& truth_dir,
                                    const std::string& prefix, std::map<std::string, double>* timings,
                                    std::mutex* lock);

// Adds a stage's clock to timings: its wall time under name, its CPU time under name + "_cpu".
void AddStageTime(const std::string& name, const fusion::StageClock& clock, std::map<std::string, double>* timings);

// The timings entries of stages that run in the worker threads, each summed over the threads:
// stage_a_ and tracks_ + setup (a worker's construction: simulator, GL context, detector), render,
// noise, detect, track, pose, simulate (Worker::AddTimes), and
// tracks_stage_b, tracks_stage_c, tracks_other (the rest of a track outside Simulate: its
// references, scores and result files).
const std::vector<std::string>& ThreadStages();

// The thread stages' wall times summed, divided by the threads, plus the serial parts (stage A's
// solve, the summary, the report when `run` draws it): what explains total_wall. Written as
// "explained_wall".
double ExplainedWall(const std::map<std::string, double>& timings, int threads);

// A track's frames split among threads in blocks of FrameBlock() frames, block b to part
// b mod parts: the camera's tracking history starts again at each block (its keyframes), so the
// merged measurements do not depend on the number of parts.
int FrameBlock();
bool FrameInPart(int j, int parts, int part);

// Track id of the stage-A calibration track's seed streams (noise/seed.h).
using noise::kCalibrationTrack;

// References for the fusion core from a track's camera frames up to until_s (IMU clock), the
// covariance floored at 1e-8 rad^2 per axis.
std::vector<fusion::OrientationReference> ReferencesOf(const data::Track& t, const std::vector<core::Mat3>& cov,
                                                       double time_offset_est_s, double until_s);

}  // namespace bacsim::runner
