// The Monte Carlo experiment runner (issue: the experiment runner): the paper's protocol of
// section VI on simulated rigs. One calibration track per rig (stage A), then independent tracks
// of `aided_s` camera-aided seconds (stage B) and `open_loop_s` open-loop seconds (stage C), run in
// parallel with results independent of the thread count, each finished track saved at once so an
// interrupted run resumes without redoing it.
#pragma once

#include <atomic>
#include <cstdint>
#include <map>
#include <optional>
#include <string>
#include <vector>

#include "bacsim/experiments/results.h"
#include "bacsim/experiments/scenario.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/sim/rig_spec.h"

namespace bacsim::experiments {

// The rig the simulator builds from a scenario: IMU mountings, positions and error models, the
// camera and the screen.
sim::RigSpec RigOf(const Scenario& scenario);

// The densities stage A/B weight their residuals with, from an IMU's error model (what a
// Kalibr-style IMU yaml of the sensor would say).
fusion::ImuNoiseDensities DensitiesOf(const noise::ImuErrorParams& p);

struct RunOptions {
  std::string out_dir;
  int threads = 0;          // 0 = hardware concurrency
  bool resume = false;      // keep the finished tracks of the same run in out_dir
  bool progress = true;     // progress line on stderr when it is a terminal
  bool report = true;       // run the report generator at the end
  std::string report_script;  // path of make_report.py; empty = next to the sources
  // Set to true from a signal handler to stop after the tracks under way.
  std::atomic<bool>* interrupt = nullptr;
  // Go on after a failed or suspect stage A (fusion::StageAProblems against the scenario's true
  // calibration): the tracks run, the verdict is withheld. Without it such a run stops after
  // stage A with SuspectResultError and writes no calib.yaml.
  bool accept_suspect = false;
};

struct RunResult {
  int tracks_total = 0;
  int tracks_run = 0;       // run in this call
  int tracks_resumed = 0;   // found finished in out_dir
  int tracks_excluded = 0;
  bool interrupted = false;
  std::map<std::string, double> timings_s;  // stage -> seconds (wall, summed over threads for tracks)
  std::string report_path;
  ExperimentSummary summary;                // of every finished track (empty when interrupted)
  // summary.verdict_withheld: why there is no verdict (also printed to stderr).
};

// Runs the experiment. Throws std::invalid_argument on a bad configuration or an out_dir holding
// a different run; std::runtime_error on I/O failures (naming the file).
RunResult RunExperiment(const Scenario& scenario, const RunOptions& options);

// The per-track seed streams: independent for (seed, track), whatever the thread count.
uint64_t TrackSeed(uint64_t base_seed, int track);

}  // namespace bacsim::experiments
