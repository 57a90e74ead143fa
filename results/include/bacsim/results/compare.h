// Paired comparison of two run folders of one truth (`bacsim compare RUN_A RUN_B`): the same rig,
// motion, IMU errors, reference, seeds and tracks, where the code, the protocol (BAC's window,
// criterion, ...) or an estimator's settings may differ. Per method and horizon: the paired
// Wilcoxon signed-rank test of err_B - err_A over the tracks, Holm-adjusted over the method's
// horizons, and a bootstrap CI of the change of the mean error in percent. A CI gate: a method
// significantly worse in B is named and the command exits with status 3.
#pragma once

#include <string>
#include <vector>

#include "bacsim/results/results.h"

namespace bacsim::results {

// Every paired difference zero: the method gives the same errors in both runs.
inline constexpr const char* kVerdictIdentical = "identical";

struct CompareOptions {
  std::vector<double> horizons_s = {0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0};  // Holm family
  double alpha = 0.05;
  int bootstrap = 2000;
  uint64_t seed = 1;
  double ci_level = 0.95;
};

struct CompareCell {
  double horizon_s = 0.0;  // [s] as on A's grid
  int n = 0;               // paired tracks
  double mean_a_rad = 0.0, mean_b_rad = 0.0;
  ConfidenceInterval change_pct;  // 100 (mean_B / mean_A - 1): positive = B worse
  WilcoxonResult wilcoxon;
  double p_holm = 1.0;
  std::string verdict;  // "worse" | "better" | kVerdictNone | kVerdictTooFew | kVerdictIdentical
};

struct CompareMethod {
  std::string method;
  std::vector<CompareCell> cells;
};

struct CompareResult {
  std::vector<int> tracks;                        // paired (included in both)
  std::vector<std::string> notes;                 // allowed differences found (protocol keys), one line each
  std::vector<std::string> only_in_a, only_in_b;  // methods in one run only
  std::vector<CompareMethod> methods;
  std::vector<std::string> worse;  // methods significantly worse in B at some horizon
};

// The truth-defining differences of two resolved scenarios (scenario.resolved.yaml texts): every
// key except name, description and the protocol's method settings (bac_window, max_condition,
// criterion, bac2_imus, stage_a, rate_hold, calibration_s), as "key: A vs B" lines; `notes`
// receives the allowed differences.
std::vector<std::string> TruthDifferences(const std::string& resolved_a, const std::string& resolved_b,
                                          std::vector<std::string>* notes);

// Compares two sets of track scores (paired by track number). Throws std::invalid_argument when
// the track lists differ or no track is included in both.
CompareResult CompareTracks(const std::vector<TrackScores>& a, const std::vector<TrackScores>& b,
                            const CompareOptions& options);

// Both run folders: refuses (std::invalid_argument) a folder that is not a run ("DIR is not a bacsim
// run folder (no scenario.resolved.yaml)", or no tracks.csv), and runs that do not share their
// truth (naming every differing key or the track lists); then CompareTracks.
CompareResult CompareRuns(const std::string& run_a, const std::string& run_b, const CompareOptions& options);

// The table a person reads.
std::string FormatCompare(const CompareResult& r, const std::string& run_a, const std::string& run_b);

}  // namespace bacsim::results
