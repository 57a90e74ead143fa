// A parameter sweep's grid and tables, without the simulator: the cartesian product of a few
// scenario keys' values (each point a parsed, checked scenario), the grid's identity, and
// sweep.csv / sweep.json from the points' summaries. The runner's RunSweep (sweep.h) runs the
// points; SummarizeSweep here rebuilds the tables of a sweep folder from its point folders, so a
// bacsim built without the simulator summarises sweeps too.
//
// A sweep folder:
//   points/<index>_<key=value,...>/   one run folder per point (run_folder.h)
//   truth/                            the truth cache of every point (runner), unless moved or off
//   sweep.id                          the grid's identity (SweepIdentity; a resumed sweep must match)
//   sweep.grid.json                   the scenario file, keys, values, tracks and seed (SweepGridJson):
//                                     what SummarizeSweep rebuilds the grid from
//   sweep.csv   point,<key 1>,...,<key K>,method,horizon_s,mean_rad,baseline_mean_rad,
//               improvement_pct,ci_lo,ci_hi,p_holm,verdict,better_up_to_s,agreement_all_axes,
//               tracks_included      one row per point x tested method x report horizon
//   sweep.json  the grid, each point's overrides, resolved scenario and wall time (null when
//               summarised from the folder), its withheld verdict's reasons and, for a point that
//               failed, the failure ("failure": null otherwise)
//   points/<point>/point_failed.txt   the reason a point failed (stage A or any other error): the
//               point is withheld, its sweep.csv row has method "" and verdict "point failed"
//   fig_sweep.png/.svg, sweep.md, sweep.html   from report/make_sweep_report.py (drawn by the CLI)
#pragma once

#include <string>
#include <vector>

#include "bacsim/results/results.h"
#include "bacsim/scenario/scenario.h"

namespace bacsim::results {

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
void ScaleSystematicErrors(scenario::Scenario* scenario, double factor);

struct SweepPoint {
  int index = 0;
  std::vector<std::string> values;  // one per axis
  std::string name;                 // folder name under points/: "<index>_<key=value,...>"
  std::string overrides_yaml;       // `base: <scenario>` plus the scenario-key overrides
  double systematic_scale = 1.0;
  scenario::Scenario scenario;  // parsed, scaled, with the track and seed overrides applied
};

// Builds and checks every point before anything runs: each point's overrides are parsed with
// ParseScenario (an unknown key or bad value is an error naming the point, line and key), then
// systematic_scale, tracks (> 0) and seed (>= 0) are applied. Throws std::invalid_argument for an
// empty grid, a key given twice, or a bad point.
std::vector<SweepPoint> BuildSweepGrid(const std::string& scenario_path, const std::vector<SweepAxis>& axes,
                                       int tracks = -1, long long seed = -1);

// The grid's identity, the text of sweep.id: a hash of every point's name, resolved scenario and
// seed, and the point count.
std::string SweepIdentity(const std::vector<SweepPoint>& points);

// sweep.grid.json: what BuildSweepGrid was given (the scenario file as an absolute path).
std::string SweepGridJson(const std::string& scenario_path, const std::vector<SweepAxis>& axes, int tracks,
                          long long seed);

// A failed point's record in its folder (points/<point>/point_failed.txt): the reason, one line.
inline constexpr const char* kPointFailedFile = "point_failed.txt";
void RecordPointFailure(const std::string& point_dir, const std::string& reason);
// The reason recorded in point_dir, or "" when the point has not failed (no file).
std::string PointFailure(const std::string& point_dir);
// Removes point_dir's failure record (a point that now succeeded).
void ClearPointFailure(const std::string& point_dir);

// One point's outcome as the tables need it.
struct SweepPointSummary {
  const ExperimentSummary* summary = nullptr;  // null exactly when the point failed
  double time_s = 0.0;                         // [s] wall time of the point; NaN when unknown (written as null)
  std::string failure;                         // non-empty: the point failed (and is withheld) for this reason
};

// Writes out_dir/sweep.csv and out_dir/sweep.json (atomically) for the grid `points` of `axes`,
// one summary per point in the same order (or a failure); returns their paths (csv, json). Throws
// std::invalid_argument when the counts differ or a point has neither, std::runtime_error on I/O
// failures.
std::pair<std::string, std::string> WriteSweepTables(const std::string& scenario_path, const std::string& identity,
                                                     const std::vector<SweepAxis>& axes,
                                                     const std::vector<SweepPoint>& points,
                                                     const std::vector<SweepPointSummary>& summaries,
                                                     const std::string& out_dir);

struct SweepSummary {
  std::vector<SweepAxis> axes;
  std::vector<SweepPoint> points;
  std::vector<ExperimentSummary> summaries;  // one per point (empty for a failed point)
  std::vector<std::string> failures;         // one per point: "" or why it failed (withheld)
  std::string csv_path, json_path;
};

// Summarises a sweep folder (after its shards, or again): rebuilds the grid from sweep.grid.json
// (checking its identity against sweep.id: a changed scenario file is an error), summarises every
// point folder (SummarizeRun, points in parallel on `threads` threads, 0 = all cores), writes
// sweep.csv and sweep.json. Missing tracks of any point are an error listing all of them unless
// allow_missing. A point that failed (point_failed.txt) is withheld in the tables, as is, with
// allow_missing, a point without stage A or without any finished track. Throws std::invalid_argument naming the folder
// and what is wrong.
SweepSummary SummarizeSweep(const std::string& dir, bool allow_missing, int threads = 0);

}  // namespace bacsim::results
