// The track stage: the tracks of one shard of a run (all of them for an unsharded run), each
// simulated, measured by the camera, run through stage B and every stage-C method, scored and
// saved at once in DIR/tracks/track_NNNN/ under that track's lock. Finished tracks of this run
// are kept (resume); a track another process holds is skipped, so no track is run twice.
#pragma once

#include <atomic>
#include <map>
#include <string>

#include "bacsim/runner/calibration_stage.h"
#include "bacsim/results/run_folder.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/fusion/stage_c.h"
#include "bacsim/fusion/track_fusion.h"

namespace bacsim::runner {

struct TrackStageOptions {
  int threads = 0;
  bool progress = true;
  results::Shard shard;
  fusion::StageCOptions stage_c;
  fusion::ReferenceWeightingOptions reference;  // stage B's (the fixed sigma: kDefaultRefSigmaDeg)
  // Set: stop after the tracks under way (they are saved).
  const std::atomic<bool>* interrupt = nullptr;
  std::string truth_dir;  // truth cache folder (truth_cache.h); empty = no cache
  int track_limit = 0;    // only tracks 0..track_limit-1 (0 = all of protocol.tracks)
};

struct TrackStageResult {
  int run = 0;       // run and saved by this call
  int resumed = 0;   // found finished
  int busy = 0;      // held by another process, left to it
  int excluded = 0;  // of those run here
  bool interrupted = false;
  std::map<std::string, double> timings_s;
};

TrackStageResult RunTrackStage(const scenario::Scenario& config, const results::RunFolder& folder,
                               const CalibrationStage& stage_a, const sim::ScreenModel& screen,
                               const sim::TagBoard& board, const TrackStageOptions& options);

}  // namespace bacsim::runner
