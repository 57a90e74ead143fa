// The sequential procedure (sequential.h): the spending functions' values, the looks, and by
// simulation its overall false-verdict rate under the null (at most alpha within 3 Monte Carlo
// standard errors) and its early stop with a true effect.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "bacsim/results/sequential.h"

namespace bacsim::results {
namespace {

const std::vector<double> kGrid = {0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0};  // the tested horizons

// n tracks of AVE and BAC errors on the tested horizons. Under the null (factor 1) BAC's paired
// difference is AVE's error times 0.2 (|z| + 0.3 |N(0,1)|) with a random sign: one fair coin per
// track when `dependent` (the horizons' differences strongly dependent, as in a real run, where Holm
// over them is far below alpha) or one per track and horizon (independent horizons: Holm's
// family-wise rate close to alpha, the sharper check of the looks). Every horizon's difference has
// median zero. With an effect, BAC = factor x AVE with 5 % noise.
std::vector<TrackScores> Sequence(int n, uint64_t seed, double factor, bool dependent = false) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.5, 1.5);
  std::vector<TrackScores> tracks(n);
  for (int i = 0; i < n; ++i) {
    TrackScores& t = tracks[i];
    t.track = i;
    t.horizons_s = kGrid;
    const double scale = 1e-3 * uniform(rng);
    const double track_sign = (rng() & 1) ? 1.0 : -1.0;
    const double z = std::abs(normal(rng));
    for (double h : kGrid) {
      const double ave = scale * h * (1.0 + 0.1 * std::abs(normal(rng)));
      double bac;
      if (factor == 1.0) {
        const double sign = dependent ? track_sign : ((rng() & 1) ? 1.0 : -1.0);
        bac = ave + sign * std::min(0.9, 0.2 * (z + 0.3 * std::abs(normal(rng)))) * ave;
      } else {
        bac = ave * factor * (1.0 + 0.05 * normal(rng));
      }
      t.angle_rad["ave"].push_back(ave);
      t.angle_rad["bac"].push_back(std::max(0.0, bac));
    }
  }
  return tracks;
}

SummaryOptions Fast() {
  SummaryOptions o;
  o.bootstrap = 1;  // the verdicts do not use the bootstrap
  return o;
}

TEST(SequentialSpending, AnalyticValues) {
  // O'Brien-Fleming type at t = 1/2: 2 - 2 Phi(1.959964 / sqrt(0.5)) = 2 - 2 Phi(2.771808) = 0.0055746.
  EXPECT_NEAR(SpentAlpha(Spending::kOBrienFleming, 0.05, 0.5), 0.0055746, 2e-7);
  EXPECT_DOUBLE_EQ(SpentAlpha(Spending::kOBrienFleming, 0.05, 1.0), 0.05);
  EXPECT_NEAR(SpentAlpha(Spending::kOBrienFleming, 0.05, 1.0 - 1e-12), 0.05, 1e-9);
  // Pocock type: alpha ln(1 + (e - 1) t); at t = 1/2, 0.05 ln(1.859141) = 0.0310057.
  EXPECT_NEAR(SpentAlpha(Spending::kPocock, 0.05, 0.5), 0.0310057, 2e-7);
  EXPECT_NEAR(SpentAlpha(Spending::kPocock, 0.05, 1.0), 0.05, 1e-15);
  EXPECT_EQ(SpentAlpha(Spending::kPocock, 0.05, 0.0), 0.0);
}

TEST(SequentialPlan, LooksAndTheirAlphaAddUpToAlpha) {
  SequentialPlan p;
  EXPECT_EQ(LookTracks(p), (std::vector<int>{22, 44}));
  p.look_every = 10;
  EXPECT_EQ(LookTracks(p), (std::vector<int>{10, 20, 30, 40, 44}));
  p.look_every = 50;
  EXPECT_EQ(LookTracks(p), (std::vector<int>{44}));
  for (Spending s : kAllSpendings) {
    p.spending = s;
    p.look_every = 7;
    double sum = 0.0;
    SequentialInfo info;
    for (int k = 1; k <= static_cast<int>(LookTracks(p).size()); ++k) {
      const double a = LookAlpha(p, k, &info);
      EXPECT_GT(a, 0.0) << k;
      sum += a;
      EXPECT_NEAR(info.alpha_spent, sum, 1e-15) << k;
    }
    EXPECT_NEAR(sum, 0.05, 1e-15);
    EXPECT_EQ(info.max_looks, 7);
  }
  p.look_every = 0;
  EXPECT_THROW(LookTracks(p), std::invalid_argument);
}

// The overall false-verdict rate (a verdict, better or worse, at any look) over null sequences:
// at most alpha + 3 Monte Carlo standard errors, sqrt(alpha (1 - alpha) / N).
double NullRate(const SequentialPlan& plan, int sequences, uint64_t seed0, bool dependent) {
  int false_verdicts = 0;
  for (int s = 0; s < sequences; ++s) {
    const SequentialOutcome o = RunSequential(Sequence(plan.max_tracks, seed0 + s, 1.0, dependent), plan, Fast());
    false_verdicts += o.stop_look > 0;
  }
  return static_cast<double>(false_verdicts) / sequences;
}

constexpr int kSequences = 2000;
const double kMcSe = std::sqrt(0.05 * 0.95 / kSequences);  // 0.0049

TEST(SequentialSimulation, NullFalseVerdictRateAtMostAlpha) {
  SequentialPlan two;   // 22 + 22 tracks, O'Brien-Fleming type
  SequentialPlan five;  // 5 looks of 9 tracks (9, 18, 27, 36, 44), Pocock type: alpha spent early
  five.look_every = 9;
  five.spending = Spending::kPocock;
  const double two_ind = NullRate(two, kSequences, 1000, false);
  const double five_ind = NullRate(five, kSequences, 50000, false);
  const double two_dep = NullRate(two, kSequences, 90000, true);
  std::printf(
      "null false-verdict rate (MC s.e. %.4f): independent horizons: 2 looks OBF %.4f, 5 looks Pocock "
      "%.4f; dependent horizons: 2 looks OBF %.4f\n",
      kMcSe, two_ind, five_ind, two_dep);
  EXPECT_LE(two_ind, 0.05 + 3 * kMcSe);
  EXPECT_LE(five_ind, 0.05 + 3 * kMcSe);
  EXPECT_LE(two_dep, 0.05 + 3 * kMcSe);
  // Not a procedure that never decides: with independent horizons the null rate is of the order of
  // alpha (Bonferroni over looks that share tracks is conservative, so below it).
  EXPECT_GT(two_ind, 0.01);
  EXPECT_GT(five_ind, 0.01);
}

// What the spending protects against: the same five looks each tested at the full alpha give false
// verdicts more often than alpha under the same null sequences.
TEST(SequentialSimulation, NaiveRepeatedLooksExceedAlpha) {
  int false_verdicts = 0;
  SequentialPlan five;
  five.look_every = 9;
  for (int s = 0; s < kSequences; ++s) {
    const auto tracks = Sequence(five.max_tracks, 50000 + s, 1.0, false);
    for (int n : LookTracks(five)) {
      const ExperimentSummary sum =
          ComputeSummary(std::vector<TrackScores>(tracks.begin(), tracks.begin() + n), Fast());
      if (ReachedVerdict(sum, "bac")) {
        ++false_verdicts;
        break;
      }
    }
  }
  const double naive = static_cast<double>(false_verdicts) / kSequences;
  std::printf("naive 5 looks at alpha 0.05 each: false-verdict rate %.4f\n", naive);
  EXPECT_GT(naive, 0.05 + 3 * kMcSe);
}

TEST(SequentialSimulation, TrueEffectStopsEarly) {
  SequentialPlan plan;  // looks at 22 and 44 tracks
  int early = 0;
  for (uint64_t s = 0; s < 20; ++s) {
    const SequentialOutcome o = RunSequential(Sequence(plan.max_tracks, 7000 + s, 0.8), plan, Fast());
    ASSERT_EQ(o.stop_look, 1) << "seed " << 7000 + s;  // 20 % better: 22 tracks are plenty
    early += o.tracks_used == 22;
    EXPECT_EQ(o.last.options.sequential.look, 1);
    EXPECT_NE(o.last.Find("bac")->headline.find("sequential verdict: look 1 of at most 2, 22 tracks used"),
              std::string::npos)
        << o.last.Find("bac")->headline;
  }
  EXPECT_EQ(early, 20);
}

}  // namespace
}  // namespace bacsim::results
