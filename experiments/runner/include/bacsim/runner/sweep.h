// Parameter sweeps (reference noise, the window p and the size of the per-axis errors turn a
// single verdict into a map of where BAC wins): one Monte Carlo experiment (RunExperiment) per
// point of a grid (sweep_grid.h, which also holds the folder's layout and its summary), all
// points reading one truth cache, and sweep.csv / sweep.json once every point is finished.
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/results/sweep_grid.h"

namespace bacsim::runner {

struct SweepOptions {
  std::string out_dir;
  int tracks = -1;       // > 0: every point's protocol.tracks
  long long seed = -1;   // >= 0: every point's seed
  int threads = 0;       // per point; 0 = hardware concurrency. Results do not depend on it.
  bool resume = false;   // keep finished points and tracks in out_dir
  bool progress = true;  // a line per point on stderr, plus the runner's progress
  // Shard K of N of every point's tracks (points x shards: N processes share the whole grid);
  // a shard leaves sweep.csv/json to SummarizeSweep (sweep_grid.h) once all shards are done.
  results::Shard shard;
  double stage_a_wait_s = results::kStageAWaitS;  // [s] see RunOptions
  std::atomic<bool>* interrupt = nullptr;         // set from a signal handler: stop after the tracks under way
  bool accept_suspect = false;                    // RunOptions::accept_suspect of every point
  // `--truth-cache`: the truth cache of every point (truth_cache.h); empty = out_dir/truth, one
  // truth simulated at the first point and read by the others; "off" = none: every point
  // simulates and renders its tracks again (~ points x one run), nothing written.
  std::string truth_cache;
};

struct SweepPointResult {
  RunResult run;
  double time_s = 0.0;  // [s] wall time of the point in this call
  // Non-empty: the point failed (stage A or any other error) for this reason; it is recorded in
  // its folder (RecordPointFailure), withheld in the tables, and the sweep went on.
  std::string failure;
};

struct SweepResult {
  std::vector<results::SweepAxis> axes;
  std::vector<results::SweepPoint> points;
  std::vector<SweepPointResult> results;  // of the points finished or failed (all unless interrupted)
  bool interrupted = false;
  bool summarized = false;  // sweep.csv and sweep.json written
  std::string csv_path, json_path;
};

// Runs the sweep (or its shard). Throws std::invalid_argument on a bad grid (before running
// anything) or an out_dir holding a different sweep (or this one without resume or a shard);
// std::runtime_error on I/O failures. A point that fails while running (stage A, or any other
// error) does not stop the sweep: see SweepPointResult::failure. The report is drawn by the caller.
SweepResult RunSweep(const std::string& scenario_path, const std::vector<results::SweepAxis>& axes,
                     const SweepOptions& options);

}  // namespace bacsim::runner
