// How many tracks a run needs (`bacsim power RUN --effect E`): from a pilot run's per-track paired
// differences, the power of the summary's own tests (Wilcoxon signed-rank per horizon, Holm over
// the tested horizons, a verdict "better" at alpha) to detect an improvement of E percent, estimated
// by resampling, and per tested horizon the smallest number of tracks reaching the target power.
//
// The hypothesised effect: the summary's improvement is 100 (1 - mean e_method / mean e_baseline),
// so the pilot's method errors are scaled by c = (1 - E/100) mean(e_baseline) / mean(e_method),
// the method made exactly E % better on average, its per-track pattern the pilot's; the paired
// differences are d'_i = c e_method,i - e_baseline,i. A resample of n tracks draws n of the pilot's
// tracks with replacement (all horizons of a track together, so the Holm family sees the horizons'
// dependence), and the power at n is the share of R resamples where the horizon's verdict is
// "better" (resampling error sqrt(p (1 - p) / R)). The resampled data hold repeated tracks, so
// their Wilcoxon p-values come from the tie-corrected normal approximation.
//
// The rank test sees the differences' pseudo-median (its statistic counts Walsh averages
// (d_i + d_j) / 2 below zero), not their mean: when a few tracks carry the mean improvement and most
// are slightly worse, at most half of the hypothesised Walsh averages are below zero and no number
// of tracks gives the verdict "better" (walsh_below_zero <= 0.5 says it; the power stays low).
//
// The search: n doubles from the smallest n that can give a verdict until the power reaches the
// target, then bisects, per horizon (power estimates at each n are cached and shared); power is
// taken as increasing in n.
#pragma once

#include <cstdint>
#include <string>
#include <vector>

#include "bacsim/results/results.h"

namespace bacsim::results {

inline constexpr double kDefaultPower = 0.8;
inline constexpr int kDefaultPowerResamples = 1000;
inline constexpr int kDefaultPowerMaxTracks = 5000;

struct PowerOptions {
  std::string method = "bac";
  double effect_pct = 10.0;  // the improvement to detect, percent of the baseline's mean error
  double power = kDefaultPower;
  int resamples = kDefaultPowerResamples;   // R per n
  uint64_t seed = 1;                        // the resampling's std::mt19937_64 seed (mixed with n)
  int max_tracks = kDefaultPowerMaxTracks;  // the search stops here
  SummaryOptions summary;                   // the tests: baseline, test and report horizons (the Holm family), alpha
};

struct PowerHorizon {
  double horizon_s = 0.0;
  double pilot_improvement_pct = 0.0;  // the pilot's own improvement there
  int tracks = 0;                      // smallest n with power >= target; 0 = not reached by max_tracks
  double power_at = 0.0;               // estimated power at `tracks` (at max_tracks when not reached)
  double power_se = 0.0;               // its resampling error
  double power_below = 0.0;            // estimated power at tracks - 1 (0 when tracks is the smallest n)
  // Share of the Walsh averages (d'_i + d'_j) / 2, i <= j, of the pilot below zero: <= 0.5, the rank
  // test cannot detect the effect at any size.
  double walsh_below_zero = 0.0;
};

struct PowerResult {
  PowerOptions options;
  int pilot_tracks = 0;                                        // included tracks of the pilot
  std::vector<PowerHorizon> horizons;                          // the tested horizons
  std::vector<std::pair<int, std::vector<double>>> evaluated;  // n -> power per horizon, ascending n
};

// Throws std::invalid_argument when the pilot has fewer than 2 included tracks, lacks the method
// or the baseline, or an option is out of range (effect in (0, 100], power in (0, 1), resamples
// >= 10).
PowerResult EstimatePower(const std::vector<TrackScores>& pilot, const PowerOptions& options);

// The pilot from a summarised run folder (DIR/tracks.csv etc.), the estimate written to
// DIR/power.json.
PowerResult PowerOfRun(const std::string& dir, const PowerOptions& options);
void WritePowerJson(const std::string& path, const PowerResult& r);

}  // namespace bacsim::results
