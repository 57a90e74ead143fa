// Sequential testing of a run (`bacsim run --until-verdict`): tracks come in groups, and after
// each group (a look) the tracks so far are summarised with the usual per-horizon tests (Wilcoxon
// signed-rank, Holm over the tested horizons) at the share of alpha this look spends; the run
// stops at the first look where the tested method reaches a verdict (better or worse than the
// baseline at some tested horizon).
//
// The procedure: an alpha-spending function (Lan & DeMets 1983, "Discrete sequential boundaries
// for clinical trials", Biometrika 70(3):659-663) fixes the cumulative alpha a(t) spent at the
// information fraction t = tracks so far / max tracks; look k tests at alpha_k = a(t_k) - a(t_k-1).
// The looks' tests are combined by Bonferroni's inequality: P(any false verdict at any look) <=
// sum_k P(false verdict at look k) <= sum_k alpha_k = a(1) = alpha, whatever the dependence of the
// looks (they share tracks) and whatever the tests are, so the Wilcoxon-Holm family is used as it
// is. This is conservative (the exact group-sequential boundaries of the same spending function
// would be less so), and valid for any number of looks. Spending functions:
//   obrien-fleming  a(t) = 2 - 2 Phi(z_{1-alpha/2} / sqrt(t))  (Lan & DeMets' O'Brien-Fleming type:
//                   little alpha early, nearly all of it at the last look)
//   pocock          a(t) = alpha ln(1 + (e - 1) t)             (Lan & DeMets' Pocock type: evenly)
//
// The run folder records the looks in sequential.json (WriteSequentialState): the plan, and per
// look the tracks used, the alpha of the look and spent, whether it reached a verdict and the
// headline. A look is a summarize of the folder's first n_k tracks (whoever ran them: one process,
// shards, a resumed run), so the looks, the stop and summary.json are the same for a seed whatever
// the threads, shards or interruptions.
#pragma once

#include <array>
#include <optional>
#include <string>
#include <vector>

#include "bacsim/results/results.h"
#include "bacsim/results/summarize.h"

namespace bacsim::results {

enum class Spending { kOBrienFleming, kPocock };
std::string ToString(Spending s);  // "obrien-fleming", "pocock"
inline constexpr std::array<Spending, 2> kAllSpendings = {{Spending::kOBrienFleming, Spending::kPocock}};

// Tracks per look, by default: half the `paper` scenario's 44 tracks, so a run of 44 has two looks.
inline constexpr int kDefaultLookEvery = 22;

struct SequentialPlan {
  std::string method = "bac";    // the method whose verdict (against the baseline) stops the run
  double alpha = kDefaultAlpha;  // the overall false-verdict rate
  int look_every = kDefaultLookEvery;
  int max_tracks = 44;
  Spending spending = Spending::kOBrienFleming;
};

// Throws std::invalid_argument naming the option (--look-every, --max-tracks) when the plan is not
// usable: look_every < 1, max_tracks < 1.
void ValidatePlan(const SequentialPlan& plan);

// The cumulative alpha spent at information fraction t in [0, 1] (0 at 0, alpha at 1).
double SpentAlpha(Spending spending, double alpha, double t);

// The tracks of each look: look_every, 2 look_every, ..., and max_tracks last (a last group may be
// smaller than look_every).
std::vector<int> LookTracks(const SequentialPlan& plan);

// Look k (1-based) of the plan as the summary takes it: the level of its tests (alpha_k) is
// returned, *info filled in.
double LookAlpha(const SequentialPlan& plan, int look, SequentialInfo* info = nullptr);

// True when `method`'s tested horizons reached a verdict (better or worse) in s.
bool ReachedVerdict(const ExperimentSummary& s, const std::string& method);

// The procedure on tracks in memory (in the order they come; the tracks 0..n_k-1 of the vector at
// look k): the summary of each look with `base`'s options at the look's alpha, until a verdict.
// The reference of what a run folder does, and what the simulation test checks.
struct SequentialOutcome {
  int stop_look = 0;  // the look that reached a verdict; 0 = none by the last look
  int looks = 0;      // looks taken
  int tracks_used = 0;
  ExperimentSummary last;  // the summary of the last look taken
};
SequentialOutcome RunSequential(const std::vector<TrackScores>& tracks, const SequentialPlan& plan,
                                const SummaryOptions& base);

// One look as recorded in sequential.json.
struct LookRecord {
  int look = 0;
  int tracks = 0;  // tracks of the look (0..tracks-1), excluded ones included
  int tracks_included = 0;
  double alpha_look = 0.0;
  double alpha_spent = 0.0;
  bool verdict = false;
  std::vector<std::string> withheld;  // why the summary withheld its verdict (the run stops)
  std::string headline;               // the method's headline at this look
};

struct SequentialState {
  SequentialPlan plan;
  std::vector<LookRecord> looks;
  bool stopped = false;
  std::string stop_reason;  // "verdict at look k", "verdict withheld at look k", "last look (N tracks)"
  // Tracks the next look needs (0..n-1 finished); 0 when stopped.
  int NextLookTracks() const;
};

// DIR/sequential.json; nullopt when absent. Throws std::runtime_error naming the file when it is
// malformed.
std::optional<SequentialState> ReadSequentialState(const std::string& dir);
void WriteSequentialState(const std::string& dir, const SequentialState& state);

// The state of dir for `plan`: read (throws std::invalid_argument naming the option that differs,
// --look-every, --max-tracks, --spending, when the folder was started with another plan) or new.
SequentialState OpenSequential(const std::string& dir, const SequentialPlan& plan);

// The next look of a run folder's sequential state: summarize of its tracks 0..n_k-1 (every one
// must be finished; std::invalid_argument listing the missing ones otherwise) at the look's alpha,
// summary.json written, the look appended to state and sequential.json written. When the state is
// stopped already, the last look's summary is recomputed (the same bytes) and nothing appended.
SummarizeResult TakeLook(const std::string& dir, SequentialState* state);

}  // namespace bacsim::results
