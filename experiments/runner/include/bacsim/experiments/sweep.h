// Parameter sweeps (reference noise, the window p and the size of the per-axis errors turn a
// single verdict into a map of where BAC wins): the cartesian product of a few
// scenario keys' values, one Monte Carlo experiment (RunExperiment) per point, and a table of
// BAC's improvement over AVE per point.
//
// Output folder:
//   points/<index>_<key=value,...>/   one run folder per point (see runner.h)
//   truth/                            the truth cache of every point (truth_cache.h), unless
//                                     SweepOptions::truth_cache moves it or turns it off
//   sweep.id                          the grid's identity (a resumed sweep must match it)
//   sweep.grid.json                   the scenario file, keys, values, tracks and seed: what
//                                     `bacsim summarize` rebuilds the grid from
//   sweep.csv   point,<key 1>,...,<key K>,method,horizon_s,mean_rad,baseline_mean_rad,
//               improvement_pct,ci_lo,ci_hi,p_holm,verdict,better_up_to_s,agreement_all_axes,
//               tracks_included      one row per point x tested method x report horizon
//   sweep.json  the grid, each point's overrides, resolved scenario and wall time (null when
//               summarised after shards)
//   fig_sweep.png/.svg, sweep.md, sweep.html   from report/make_sweep_report.py (drawn by the CLI)
#pragma once

#include <atomic>
#include <string>
#include <vector>

#include "bacsim/experiments/runner.h"
#include "bacsim/experiments/scenario.h"

namespace bacsim::experiments {

// The special key that is not a scenario key: a factor on every IMU's non-stationary systematic
// error magnitudes (ScaleSystematicErrors).
inline constexpr const char* kSystematicScaleKey = "systematic_scale";

// One swept key and its values in the order given.
struct SweepAxis {
  std::string key;                  // dotted key path, e.g. "protocol.bac_window", or systematic_scale
  std::vector<std::string> values;  // as written, e.g. {"10", "30"}
};

// Parses "KEY=V1,V2,...". Throws std::invalid_argument naming the spec when the '=' is missing,
// the key or a value is empty, the key is not a dotted path of names, or names `imus` or `base`.
SweepAxis ParseSweepAxis(const std::string& spec);

// Every combination of the axes' values, the first axis varying slowest (row-major order).
std::vector<std::vector<std::string>> CartesianProduct(const std::vector<SweepAxis>& axes);

// Multiplies every IMU's bias_drift.sigma, scale_drift.sigma, bias_regime.sigma,
// scale_regime.sigma and schedule bias/scale by factor (>= 0, finite; else std::invalid_argument).
void ScaleSystematicErrors(Scenario* scenario, double factor);

struct SweepPoint {
  int index = 0;
  std::vector<std::string> values;  // one per axis
  std::string name;                 // folder name under points/: "<index>_<key=value,...>"
  std::string overrides_yaml;       // `base: <scenario>` plus the scenario-key overrides
  double systematic_scale = 1.0;
  Scenario scenario;                // parsed, scaled, with the track and seed overrides applied
};

// Builds and checks every point before anything runs: each point's overrides are parsed with
// ParseScenario (an unknown key or bad value is an error naming the point, line and key), then
// systematic_scale, tracks (> 0) and seed (>= 0) are applied. Throws std::invalid_argument for an
// empty grid, a key given twice, or a bad point.
std::vector<SweepPoint> BuildSweepGrid(const std::string& scenario_path, const std::vector<SweepAxis>& axes,
                                       int tracks = -1, long long seed = -1);

struct SweepOptions {
  std::string out_dir;
  int tracks = -1;          // > 0: every point's protocol.tracks
  long long seed = -1;      // >= 0: every point's seed
  int threads = 0;          // per point; 0 = hardware concurrency. Results do not depend on it.
  bool resume = false;      // keep finished points and tracks in out_dir
  bool progress = true;     // a line per point on stderr, plus the runner's progress
  // Shard K of N of every point's tracks (points x shards: N processes share the whole grid);
  // a shard leaves sweep.csv/json to SummarizeSweep once all shards are done.
  Shard shard;
  double stage_a_wait_s = 1800.0;  // [s] see RunOptions
  std::atomic<bool>* interrupt = nullptr;  // set from a signal handler: stop after the tracks under way
  bool accept_suspect = false;  // RunOptions::accept_suspect of every point
  // `--truth-cache`: the truth cache of every point (truth_cache.h); empty = out_dir/truth, one
  // truth simulated at the first point and read by the others; "off" = none: every point
  // simulates and renders its tracks again (~ points x one run), nothing written.
  std::string truth_cache;
};

struct SweepPointResult {
  RunResult run;
  double time_s = 0.0;  // [s] wall time of the point in this call
};

struct SweepResult {
  std::vector<SweepAxis> axes;
  std::vector<SweepPoint> points;
  std::vector<SweepPointResult> results;  // of the points finished (all unless interrupted)
  bool interrupted = false;
  bool summarized = false;  // sweep.csv and sweep.json written
  std::string csv_path, json_path;
};

// Runs the sweep (or its shard). Throws std::invalid_argument on a bad grid (before running
// anything) or an out_dir holding a different sweep (or this one without resume or a shard);
// std::runtime_error on I/O failures. The report is drawn by the caller.
SweepResult RunSweep(const std::string& scenario_path, const std::vector<SweepAxis>& axes,
                     const SweepOptions& options);

// Summarises a sweep folder after its shards: rebuilds the grid from sweep.grid.json (checking
// its identity against sweep.id), summarises every point folder (SummarizeRun, points in
// parallel on `threads` threads), writes sweep.csv and sweep.json. Missing tracks of any point
// are an error listing them unless allow_missing.
SweepResult SummarizeSweep(const std::string& dir, bool allow_missing, int threads = 0);

}  // namespace bacsim::experiments
