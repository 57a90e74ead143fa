// The calibration stage (stage A), once per run folder: the calibration track simulated and
// rendered by all threads, the camera-IMU time offset estimated on it, stage A solved per IMU,
// and its result saved (calib.yaml, then stage_a.json whose presence means "done"). Exactly one
// process computes it, holding DIR/locks/stage_a.lock; every other process of the run (the other
// shards, a resume) waits for stage_a.json and reads it, so stage A is never recomputed.
#pragma once

#include <atomic>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bacsim/results/run_folder.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/protocol_defaults.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"

namespace bacsim::runner {

struct CalibrationStage {
  std::vector<fusion::GyroCalibration> calibs;  // per IMU
  double time_offset_s = 0.0;                   // [s] camera-IMU offset the references are stamped with
  std::string description;                      // how stage A went, for the summary ("estimate: worst R_m_i error ...")
  std::string warnings;                         // stage A's warnings, "; "-joined (empty: none)
  // "stage A failed: ..." when stage A is off against the scenario's truth by more than its own
  // sigmas allow, unobservable or not converged (fusion::StageAProblems); empty when sound.
  std::string failure;
  bool computed_here = false;  // false: read from the folder
  std::map<std::string, double> timings_s;
};

struct CalibrationStageOptions {
  int threads = 0;
  bool progress = true;
  double wait_s = results::kStageAWaitS;                  // [s] how long to wait for another process's stage A
  std::string who;                                        // e.g. "shard 2/4", for messages
  fusion::RateHold rate_hold = fusion::kDefaultRateHold;  // protocol.rate_hold
  const std::atomic<bool>* interrupt = nullptr;           // set: stop at once (frames, waiting)
  std::string truth_dir;                                  // truth cache folder (truth_cache.h); empty = no cache
  // Go on after a failed stage A (the verdict is then withheld); without it RunCalibrationStage
  // throws SuspectResultError and no calib.yaml is written.
  bool accept_suspect = false;
};

// Stage A of the run in `folder`: read from the folder when done, else computed here if no
// other process holds stage_a.lock, else waited for. nullopt when interrupted. Throws
// std::runtime_error when the wait times out (naming the folder, the lock and the option).
std::optional<CalibrationStage> RunCalibrationStage(const scenario::Scenario& config, const results::RunFolder& folder,
                                                    const sim::ScreenModel& screen, const sim::TagBoard& board,
                                                    const CalibrationStageOptions& options);

}  // namespace bacsim::runner
