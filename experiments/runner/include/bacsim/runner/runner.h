// The Monte Carlo experiment runner: the paper's protocol of section VI on simulated rigs. One
// calibration track per rig (stage A, calibration_stage.h), then independent tracks of `aided_s`
// camera-aided seconds (stage B) and `open_loop_s` open-loop seconds (stage C) (track_stage.h),
// run in parallel with results independent of the thread count, each finished track saved at
// once in the run folder (run_folder.h) so that an interrupted run resumes without redoing it, and
// summarised (summarize.h). A run may be split into shards (processes, e.g. Slurm array tasks)
// working in one shared folder. The report is drawn by the command line, not here.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bacsim/results/results.h"
#include "bacsim/results/run_folder.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/sim/rig_spec.h"

namespace bacsim::runner {

// The rig the simulator builds from a scenario: IMU mountings, positions and error models, the
// camera and the screen.
sim::RigSpec RigOf(const scenario::Scenario& scenario);

// The densities stage A/B weight their residuals with, from an IMU's error model (what a
// Kalibr-style IMU yaml of the sensor would say).
fusion::ImuNoiseDensities DensitiesOf(const noise::ImuErrorParams& p);

struct RunOptions {
  std::string out_dir;
  int threads = 0;       // 0 = hardware concurrency
  bool resume = false;   // keep the finished tracks of the same run in out_dir
  bool progress = true;  // progress line on stderr when it is a terminal
  // The share of the tracks to run; a shard joins the run in out_dir (same identity) and leaves
  // the summary to SummarizeRun once all shards are done.
  results::Shard shard;
  double stage_a_wait_s = results::kStageAWaitS;  // [s] how long to wait for another process's stage A
  // `--truth-cache`: the folder caching the tracks' truth (truth_cache.h); empty = out_dir/truth,
  // "off" (kTruthCacheOff) = no cache, nothing written, the same numbers. Not part of the run's
  // identity: a run may be resumed with another setting.
  std::string truth_cache;
  // Set to true from a signal handler: stops stage A at once and the tracks after those under way.
  std::atomic<bool>* interrupt = nullptr;
  // Go on after a failed or suspect stage A (fusion::StageAProblems against the scenario's true
  // calibration): the tracks run, the verdict is withheld. Without it such a run stops after
  // stage A with SuspectResultError and writes no calib.yaml.
  bool accept_suspect = false;
  // Run only the tracks 0..track_limit-1 (0 = all), and leave the summary to the caller: a look of
  // a sequential run (sequential.h, `run --until-verdict`), whose tracks are those of the run of
  // protocol.tracks tracks (same identity), the first ones.
  int track_limit = 0;
};

struct RunResult {
  int tracks_total = 0;
  int tracks_run = 0;      // run in this call
  int tracks_resumed = 0;  // found finished in out_dir
  int tracks_busy = 0;     // held by another process working in out_dir
  int tracks_excluded = 0;
  bool interrupted = false;
  bool stage_a_computed_here = false;
  bool summarized = false;  // summary.json written (a whole run that found every track of the folder done)
  results::Shard shard;
  // timings.json's entries: stage -> seconds (wall, summed over the threads for the stages run in
  // them; "_cpu": CPU time), total_wall, explained_wall and explained_fraction (README, Speed).
  std::map<std::string, double> timings_s;
  int threads = 0;                     // worker threads of the run
  std::string timings_file;            // where timings_s was written (timings.json, a shard's file)
  std::string timings_lock;            // the lock taken to write it
  results::ExperimentSummary summary;  // when summarized
  // summary.verdict_withheld: why there is no verdict (also printed to stderr).
};

// Runs the experiment. Throws std::invalid_argument on a bad configuration or an out_dir holding
// a different run; std::runtime_error on I/O failures (naming the file).
RunResult RunExperiment(const scenario::Scenario& scenario, const RunOptions& options);

// The report drawn after a whole run (by the command line, in another process): its wall time
// and CPU time (user + system of the report's processes) added to r's timings as "report" and
// "report_cpu", total_wall grown by its wall time, explained_wall and explained_fraction
// recomputed, and r->timings_file written again. std::logic_error when r wrote no timings.
void AddReportTime(RunResult* r, double wall_s, double cpu_s);

// [s] user + system CPU time of this process so far, all threads.
double ProcessCpuSeconds();

// The per-track seed streams: independent for (seed, track), whatever the thread count.
uint64_t TrackSeed(uint64_t base_seed, int track);

}  // namespace bacsim::runner
