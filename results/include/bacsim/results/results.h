// Per-track scores of a Monte Carlo experiment, their statistical summary (paired tests of each
// method against the baseline per horizon, bootstrap CIs of the paper's Fig.-3 improvement, axis
// usage of Fig. 2, BAC-oracle agreement) and the result files a report is made from.
//
// Files (all written to a temporary file in the same folder, then renamed over the target, so an
// interrupted run never leaves a half-written file):
//   tracks.csv        track,method,horizon_s,angle_rad,stage_b_chi2_dof   (long format, one row
//                     per value; stage_b_chi2_dof is the track's, on each of its rows, empty when
//                     unknown; files of the four first columns only are still read)
//   axis_choice.csv   track,axis,bac_imu,oracle_imu,fallback,condition   (3 rows per track,
//                     axis x|y|z, IMU indices 0-based, -1 = none, fallback 0|1, condition empty
//                     when there is no choice)
//   exclusions.csv    track,reason                              (excluded tracks only)
//   typical_track.csv time_s,phase,series,value                 (phase aided|open_loop)
//   summary.json      see WriteSummaryJson
// Numbers are written in the shortest form that reads back to the same double. No result file
// holds "nan": angles, horizons and values must be finite (the writers refuse others naming the
// file and place; a method that cannot be scored is left out and listed in method_failures.csv).
#pragma once

#include <array>
#include <cstdint>
#include <limits>
#include <map>
#include <stdexcept>
#include <string>
#include <vector>

#include "bacsim/results/stats.h"

namespace bacsim::results {

// Scores of one Monte Carlo track.
struct TrackScores {
  int track = 0;
  bool excluded = false;
  std::string exclusion_reason;
  std::vector<double> horizons_s;  // [s] open-loop horizons, the same grid for every method
  // method -> |Log(R_true^T R_est)| [rad] at each horizon; methods "bac", "bac2", "ave",
  // "imu0".."imu<N-1>", "oracle" (BAC with the oracle's axis choice), or any other name.
  std::map<std::string, std::vector<double>> angle_rad;
  std::array<int, 3> bac_imu{{-1, -1, -1}};                         // 0-based IMU chosen per axis x, y, z; -1 = none
  std::array<int, 3> oracle_imu{{-1, -1, -1}};                      // the oracle's choice (truly smallest error)
  bool bac_fallback = false;                                        // BAC's argmin was ill-conditioned, eq. (24)
  double bac_condition = std::numeric_limits<double>::quiet_NaN();  // [-] of the composition
  // [-] stage B's chi2/dof on this track (fusion::TrackFusionResult::stage_b_chi2_dof); NaN unknown.
  double stage_b_chi2_dof = std::numeric_limits<double>::quiet_NaN();
};

// The family-wise level of a method's tests across horizons, the one default of summaries, of
// sequential runs (sequential.h) and of power estimates (power.h).
inline constexpr double kDefaultAlpha = 0.05;

// A summary that is one look of a sequential run (sequential.h): its tests are at the alpha this
// look spends (SummaryOptions::alpha), and the headlines say so. look == 0: not a sequential look
// (nothing of it is written, the headlines are the fixed-sample ones).
struct SequentialInfo {
  int look = 0;  // 1-based
  int max_looks = 0;
  int max_tracks = 0;
  double alpha_total = 0.0;  // the overall false-verdict rate the procedure keeps
  double alpha_spent = 0.0;  // spent by the looks up to and including this one
  std::string spending;      // "obrien-fleming" | "pocock"
};

// Stage B's fit over the tracks of a run or the windows of a recording: the median of
// TrackScores::stage_b_chi2_dof over the included ones with a value. A median outside
// [kStageBChi2Low, kStageBChi2High] gives a warning (below it with weighting "fixed" a note
// only): the weighting's covariance and the gyro
// densities do not describe stage B's residuals (docs/reference-weighting.md). The band is
// stage A's (fusion::ScaleStageACovariance's [0.5, 2]): a factor 2 in variance either way.
inline constexpr double kStageBChi2Low = 0.5;
inline constexpr double kStageBChi2High = 2.0;
struct StageBFit {
  int tracks = 0;  // included tracks with a chi2/dof
  double median = std::numeric_limits<double>::quiet_NaN();
  double q25 = std::numeric_limits<double>::quiet_NaN(), q75 = std::numeric_limits<double>::quiet_NaN();
  std::string warning;  // empty: within the band, or no track with a value
  // A median below the band with the fixed weighting: no warning (its sigma is a choice), this note.
  std::string note;
  // "median 0.41 (IQR 0.33-0.52) over 44 tracks", "" without tracks.
  std::string Text() const;
};
// weighting: the name of the reference weighting used, for the warning.
StageBFit StageBFitOf(const std::vector<TrackScores>& tracks, const std::string& weighting);

struct SummaryOptions {
  std::string baseline = "ave";
  // Methods compared with the baseline; empty = every method present except the baseline, in the
  // order bac, bac2, oracle, imu0..imu<N-1>, then the rest alphabetically.
  std::vector<std::string> tested;
  std::vector<double> report_horizons_s = {0.5, 1.0, 2.0, 5.0};  // [s] the report's table
  // [s] the family of hypothesis tests (Holm over these, per method) and the prefix behind
  // "better up to H s"; merged with report_horizons_s and kept where the grid has them.
  std::vector<double> test_horizons_s = {0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0};
  int max_curve_points = 100;    // grid horizons summarised for the curves (plus the tested ones)
  int bootstrap = 2000;          // B
  uint64_t seed = 1;             // bootstrap seed; each method gets its own stream from it
  double alpha = kDefaultAlpha;  // family-wise level of the per-method test family
  SequentialInfo sequential;     // set for a look of a sequential run
  double ci_level = 0.95;
  CiMethod ci_method = CiMethod::kBca;
  // [s] a requested horizon matches the nearest grid horizon within this or half the local grid
  // spacing, whichever is larger; farther ones are listed as missing.
  double horizon_tol_s = 1e-9;
  // Also compare with the best of the literature's baselines (ExperimentSummary::versus_best).
  bool versus_best_baseline = true;
};

inline constexpr const char* kVerdictBetter = "better";
inline constexpr const char* kVerdictWorse = "worse";
inline constexpr const char* kVerdictNone = "no significant difference";
inline constexpr const char* kVerdictWithheld = "no verdict";
// When no Holm-corrected verdict is possible at all (TooFewForVerdict).
inline constexpr const char* kVerdictTooFew = "too few tracks for a verdict";

// True when the smallest two-sided exact Wilcoxon p of n non-zero paired differences, 2 / 2^n,
// times the family size m (Holm's first factor) is not below alpha: no verdict can be reached,
// e.g. n < 9 over 9 horizons at alpha 0.05.
bool TooFewForVerdict(int n, int family_size, double alpha);

// The verdict at one tested horizon of n tracks: kVerdictTooFew, kVerdictBetter or kVerdictWorse
// (Holm-adjusted p below alpha, the direction from W+ against its null mean) or kVerdictNone. The
// summary's rule, shared with the power estimate (power.h).
const char* HorizonVerdict(const WilcoxonResult& w, double p_holm, int n, int family_size, double alpha);

// One method at one horizon, over the included tracks.
struct HorizonStats {
  double horizon_s = 0.0;
  double mean_rad = 0.0, median_rad = 0.0, p95_rad = 0.0;
  // Against the baseline (NaN / empty for the baseline itself). Differences are
  // err_method - err_baseline: negative means the method is better.
  double mean_diff_rad = 0.0;
  ConfidenceInterval mean_diff_ci;
  double improvement_pct = 0.0;  // 100 (1 - mean err_method / mean err_baseline); NaN if baseline 0
  ConfidenceInterval improvement_ci;
  WilcoxonResult wilcoxon;
  bool tested = false;                                       // in the Holm family
  double p_holm = std::numeric_limits<double>::quiet_NaN();  // Holm-adjusted two-sided p
  std::string verdict;                                       // kVerdict* at tested horizons, "" elsewhere
};

struct MethodSummary {
  std::string method;
  bool is_baseline = false;
  std::vector<HorizonStats> horizons;  // at ExperimentSummary::horizons_s
  // The longest run of tested horizons, from the first, where the method is significantly
  // better; NaN when it is not better at the first tested horizon.
  double better_up_to_s = std::numeric_limits<double>::quiet_NaN();
  std::string headline;  // one sentence a person can read
};

// How often each axis of each IMU was chosen (paper Fig. 2): count[imu][axis].
struct AxisUsage {
  std::vector<std::string> imus;        // "imu0".."imu<N-1>"
  std::vector<std::array<int, 3>> bac;  // BAC's choice (whether or not it fell back)
  std::vector<std::array<int, 3>> oracle;
  int tracks_bac = 0;     // included tracks with a BAC choice
  int tracks_oracle = 0;  // included tracks with an oracle choice
  int bac_fallbacks = 0;  // included tracks where BAC fell back
};

struct Agreement {
  std::array<double, 3> per_axis{{0.0, 0.0, 0.0}};  // share of tracks with BAC's IMU = oracle's
  double all_axes = 0.0;                            // share with all three equal
  int tracks_compared = 0;
  double chance_per_axis = 0.0;  // 1 / N
};

struct Exclusion {
  int track = 0;
  std::string reason;
};

struct ExperimentSummary {
  SummaryOptions options;  // as resolved: tested methods filled in
  int tracks_total = 0;
  int tracks_included = 0;
  std::vector<Exclusion> excluded;
  std::map<std::string, int> exclusion_reasons;  // reason -> count
  std::vector<double> horizons_s;                // [s] the summarised horizons (curve grid + tested)
  std::vector<double> test_horizons_s;           // [s] the Holm family, on the grid
  std::vector<double> report_horizons_s;         // [s] options.report_horizons_s on the grid
  std::vector<double> missing_horizons_s;        // [s] requested but not on the grid
  std::vector<MethodSummary> methods;            // baseline first, then options.tested in order
  AxisUsage axis_usage;
  Agreement agreement;
  // Why no verdict is given ("stage A failed: ...", "most tracks excluded: ..."); empty when the
  // verdicts stand. When not empty every tested horizon's verdict is kVerdictWithheld, no
  // better_up_to_s is given and each headline reads "no verdict: <reasons>".
  std::vector<std::string> verdict_withheld;
  // The BAC-family methods (every tested method but the single IMUs and the literature's
  // baselines, fusion::LiteratureBaselines) against the best of those baselines: the one of lowest
  // mean error averaged over the tested horizons, chosen on these tracks (so the hardest of them
  // for the method). The same statistics as `methods` with that baseline; best_baseline is empty
  // when no literature baseline was scored.
  std::string best_baseline;
  std::vector<MethodSummary> versus_best;

  const MethodSummary* Find(const std::string& method) const;  // nullptr when absent
};

// A result that cannot be trusted (a failed or suspect stage A) when the user did not ask to go
// on (--accept-suspect): nothing more is computed or written. The CLI exits kExitSuspect, as it
// does when a finished result withholds its verdict without --accept-suspect.
class SuspectResultError : public std::runtime_error {
 public:
  using std::runtime_error::runtime_error;
};
inline constexpr int kExitSuspect = 3;

// A result withholds its verdict when more than this share of its tracks is excluded.
inline constexpr double kMaxExcludedShare = 0.5;

// Throws std::invalid_argument when no track is included, the included tracks' horizon grids
// differ, a method is missing on an included track, a value is negative or not finite (naming
// the track, method and horizon), or a requested method is absent.
ExperimentSummary ComputeSummary(const std::vector<TrackScores>& tracks, const SummaryOptions& options);

// Withholds every verdict of s for `reason` (appended to s->verdict_withheld; see there).
// ComputeSummary does it itself when more than kMaxExcludedShare of the tracks are excluded.
void WithholdVerdict(ExperimentSummary* s, const std::string& reason);

// The included track whose method/baseline error ratio at horizon_s is the median one (ties to
// the lower track number): a "typical track" for Fig. 4. Throws when none qualifies.
int ChooseTypicalTrack(const std::vector<TrackScores>& tracks, const std::string& method, const std::string& baseline,
                       double horizon_s);

// Result files. Each throws std::runtime_error naming the file when it cannot be written.
void WriteTracksCsv(const std::string& path, const std::vector<TrackScores>& tracks);
void WriteAxisChoiceCsv(const std::string& path, const std::vector<TrackScores>& tracks);
void WriteExclusionsCsv(const std::string& path, const std::vector<TrackScores>& tracks);

struct TypicalTrackRow {
  double time_s = 0.0;  // [s] time within the track
  std::string phase;    // "aided" | "open_loop"
  std::string series;   // e.g. "e_imu0_x" [rad], "bac_chosen_x" (0-based IMU), "bac_angle" [rad]
  double value = 0.0;
};
void WriteTypicalTrackCsv(const std::string& path, const std::vector<TypicalTrackRow>& rows);

// summary.json: {"format": "bacsim-summary", "format_version": 1, "metadata": {...strings},
// "options", "tracks", "horizons_s", "test_horizons_s", "report_horizons_s",
// "missing_horizons_s", "verdict_withheld": [reasons], "methods": [...],
// "axis_usage", "agreement"}; non-finite numbers are written as null.
void WriteSummaryJson(const std::string& path, const ExperimentSummary& summary,
                      const std::map<std::string, std::string>& metadata);

// Readers (std::runtime_error naming file and line on missing or malformed input).
// ReadTracksCsv gives the angles; the other two complete tracks read before (a track only in
// axis_choice.csv or exclusions.csv is added).
std::vector<TrackScores> ReadTracksCsv(const std::string& path);
void ReadAxisChoiceCsv(const std::string& path, std::vector<TrackScores>* tracks);
void ReadExclusionsCsv(const std::string& path, std::vector<TrackScores>* tracks);
// All three from a result folder (exclusions.csv and axis_choice.csv optional), sorted by track.
std::vector<TrackScores> ReadResultFolder(const std::string& dir);
// The three per-track files into a folder (created with its parents when absent).
void WriteResultFolder(const std::string& dir, const std::vector<TrackScores>& tracks);

}  // namespace bacsim::results
