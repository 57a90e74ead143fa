// ComputeSummary on synthetic scores with a known answer.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "bacsim/core/quantile.h"
#include "bacsim/results/results.h"
#include "synthetic.h"

namespace bacsim::results {
using core::Median;
using core::Quantile;
namespace {

const HorizonStats& At(const MethodSummary& m, double h_s) {
  for (const auto& h : m.horizons) {
    if (std::abs(h.horizon_s - h_s) < 1e-9) return h;
  }
  throw std::runtime_error("no horizon " + std::to_string(h_s) + " for " + m.method);
}

class SummaryTest : public ::testing::Test {
 protected:
  void SetUp() override {
    tracks_ = testing::MakeSyntheticTracks(44, 11);
    options_.seed = 5;
    summary_ = ComputeSummary(tracks_, options_);
  }
  std::vector<TrackScores> tracks_;
  SummaryOptions options_;
  ExperimentSummary summary_;
};

TEST_F(SummaryTest, BacBetterAtShortHorizonsThenNoDifference) {
  const MethodSummary* bac = summary_.Find("bac");
  ASSERT_NE(bac, nullptr);
  for (double h : {0.25, 0.5, 1.0, 1.5}) {
    EXPECT_EQ(At(*bac, h).verdict, kVerdictBetter) << h << " s";
    EXPECT_LT(At(*bac, h).p_holm, 0.05) << h << " s";
  }
  for (double h : {2.0, 2.5, 3.0, 4.0, 5.0}) {
    EXPECT_EQ(At(*bac, h).verdict, kVerdictNone) << h << " s";
  }
  EXPECT_DOUBLE_EQ(bac->better_up_to_s, 1.5);
  EXPECT_NE(bac->headline.find("better than ave up to 1.5 s"), std::string::npos) << bac->headline;

  // 20% built in at 0.5 s: the estimate is near it and the CI covers it and excludes 0.
  const HorizonStats& h05 = At(*bac, 0.5);
  EXPECT_NEAR(h05.improvement_pct, 20.0, 2.0);
  EXPECT_LT(h05.improvement_ci.lo, 20.0);
  EXPECT_GT(h05.improvement_ci.hi, 20.0);
  EXPECT_GT(h05.improvement_ci.lo, 10.0);
  EXPECT_EQ(h05.improvement_ci.method, "bca");
  EXPECT_LT(h05.mean_diff_ci.hi, 0.0);  // BAC - AVE is negative
  EXPECT_EQ(h05.wilcoxon.n, 44);
  EXPECT_TRUE(h05.wilcoxon.exact);  // n = 44 <= 50, no ties
  // Holm never lowers a p-value.
  for (const auto& h : bac->horizons) {
    if (h.tested) {
      EXPECT_GE(h.p_holm, h.wilcoxon.p_two_sided);
    }
  }
  // The CI at 3 s covers 0 (no built-in difference).
  EXPECT_LT(At(*bac, 3.0).improvement_ci.lo, 0.0);
  EXPECT_GT(At(*bac, 3.0).improvement_ci.hi, 0.0);
}

TEST_F(SummaryTest, WorseAndOracleAndEqualMethods) {
  const MethodSummary* imu0 = summary_.Find("imu0");
  ASSERT_NE(imu0, nullptr);
  EXPECT_TRUE(std::isnan(imu0->better_up_to_s));
  for (double h : summary_.test_horizons_s) EXPECT_EQ(At(*imu0, h).verdict, kVerdictWorse);
  EXPECT_NEAR(At(*imu0, 1.0).improvement_pct, -30.0, 3.0);
  EXPECT_NE(imu0->headline.find("worse"), std::string::npos);
  EXPECT_DOUBLE_EQ(summary_.Find("oracle")->better_up_to_s, 5.0);
  // BAC-2 is built equal to AVE: no horizon better (Holm keeps the family-wise error at 5%).
  const MethodSummary* bac2 = summary_.Find("bac2");
  EXPECT_TRUE(std::isnan(bac2->better_up_to_s));
  // No difference at every tested horizon: the headline says so, not "not better at the first".
  for (double h : summary_.test_horizons_s) EXPECT_EQ(At(*bac2, h).verdict, kVerdictNone) << h << " s";
  EXPECT_EQ(bac2->headline.rfind("bac2 is not significantly different from ave at any of the 9 tested horizons (", 0),
            0u)
      << bac2->headline;
}

TEST_F(SummaryTest, ResolvedMethodsHorizonsAndDescriptiveStats) {
  ASSERT_EQ(summary_.methods.size(), 6u);
  EXPECT_EQ(summary_.methods[0].method, "ave");
  EXPECT_TRUE(summary_.methods[0].is_baseline);
  const std::vector<std::string> order = {"bac", "bac2", "oracle", "imu0", "imu1"};
  EXPECT_EQ(summary_.options.tested, order);
  EXPECT_EQ(summary_.test_horizons_s, (std::vector<double>{0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0}));
  EXPECT_TRUE(summary_.missing_horizons_s.empty());
  // 101 grid points > max_curve_points = 100: every 2nd (51, with the last) plus 0.25 s.
  EXPECT_EQ(summary_.horizons_s.size(), 52u);
  // Horizon 0: every error 0, improvement undefined, no evidence.
  const HorizonStats& h0 = At(*summary_.Find("bac"), 0.0);
  EXPECT_TRUE(std::isnan(h0.improvement_pct));
  EXPECT_EQ(h0.wilcoxon.n, 0);
  EXPECT_FALSE(h0.tested);
  // Mean, median, p95 of the baseline at 1 s against a direct computation.
  std::vector<double> v;
  for (const auto& t : tracks_) {
    if (!t.excluded) v.push_back(t.angle_rad.at("ave")[20]);
  }
  double mean = 0.0;
  for (double x : v) mean += x / v.size();
  const HorizonStats& ave1 = At(summary_.methods[0], 1.0);
  EXPECT_NEAR(ave1.mean_rad, mean, 1e-15);
  EXPECT_DOUBLE_EQ(ave1.median_rad, Median(v));
  EXPECT_DOUBLE_EQ(ave1.p95_rad, Quantile(v, 0.95));
}

TEST_F(SummaryTest, ExclusionsAxisUsageAgreement) {
  EXPECT_EQ(summary_.tracks_total, 46);
  EXPECT_EQ(summary_.tracks_included, 44);
  ASSERT_EQ(summary_.excluded.size(), 2u);
  EXPECT_EQ(summary_.excluded[0].track, 44);
  EXPECT_EQ(summary_.exclusion_reasons.at("stage B diverged"), 1);
  const AxisUsage& u = summary_.axis_usage;
  ASSERT_EQ(u.imus.size(), 3u);  // imu2 only through the axis choices
  EXPECT_EQ(u.bac[0], (std::array<int, 3>{{44, 0, 0}}));
  EXPECT_EQ(u.bac[1], (std::array<int, 3>{{0, 22, 0}}));
  EXPECT_EQ(u.bac[2], (std::array<int, 3>{{0, 22, 44}}));
  EXPECT_EQ(u.oracle[0], (std::array<int, 3>{{44, 0, 44}}));
  EXPECT_EQ(u.oracle[1], (std::array<int, 3>{{0, 44, 0}}));
  EXPECT_EQ(u.bac_fallbacks, 4);  // tracks 0, 11, 22, 33
  const Agreement& g = summary_.agreement;
  EXPECT_EQ(g.tracks_compared, 44);
  EXPECT_DOUBLE_EQ(g.per_axis[0], 1.0);
  EXPECT_DOUBLE_EQ(g.per_axis[1], 0.5);
  EXPECT_DOUBLE_EQ(g.per_axis[2], 0.0);
  EXPECT_DOUBLE_EQ(g.all_axes, 0.0);
  EXPECT_DOUBLE_EQ(g.chance_per_axis, 1.0 / 3.0);
}

TEST_F(SummaryTest, DeterministicPerSeedAndPerMethodStream) {
  const ExperimentSummary again = ComputeSummary(tracks_, options_);
  const HorizonStats& a = At(*summary_.Find("bac"), 1.0);
  const HorizonStats& b = At(*again.Find("bac"), 1.0);
  EXPECT_EQ(a.improvement_ci.lo, b.improvement_ci.lo);
  EXPECT_EQ(a.improvement_ci.hi, b.improvement_ci.hi);
  // Testing fewer methods leaves BAC's interval unchanged (its own seed stream).
  SummaryOptions only_bac = options_;
  only_bac.tested = {"bac"};
  const ExperimentSummary solo = ComputeSummary(tracks_, only_bac);
  ASSERT_EQ(solo.methods.size(), 2u);
  EXPECT_EQ(At(*solo.Find("bac"), 1.0).improvement_ci.lo, a.improvement_ci.lo);
  SummaryOptions other = options_;
  other.seed = 6;
  EXPECT_NE(At(*ComputeSummary(tracks_, other).Find("bac"), 1.0).improvement_ci.lo, a.improvement_ci.lo);
}

TEST_F(SummaryTest, CurveSubsamplingKeepsTestedHorizonsAndReportsMissingOnes) {
  SummaryOptions o = options_;
  o.max_curve_points = 10;
  o.report_horizons_s = {0.5, 1.0, 7.0};
  o.tested = {"bac"};
  const ExperimentSummary s = ComputeSummary(tracks_, o);
  EXPECT_EQ(s.missing_horizons_s, (std::vector<double>{7.0}));
  EXPECT_LT(s.horizons_s.size(), 25u);
  EXPECT_DOUBLE_EQ(s.horizons_s.back(), 5.0);
  for (double h : s.test_horizons_s) EXPECT_NO_THROW(At(*s.Find("bac"), h));
}

TEST(SummaryHorizons, RequestedHorizonsSnapToASampleGrid) {
  // A 342 Hz grid (101 samples): 0.2 s is sample 68.4 and takes sample 68, 0.1 s takes 34;
  // 9 s is beyond the grid and is reported missing.
  auto tracks = testing::MakeSyntheticTracks(6, 3, 0);
  for (auto& t : tracks) {
    for (size_t k = 0; k < t.horizons_s.size(); ++k) t.horizons_s[k] = k / 342.0;
  }
  SummaryOptions o;
  o.tested = {"bac"};
  o.bootstrap = 50;
  o.report_horizons_s = {0.2, 0.1, 9.0};
  o.test_horizons_s = {0.2};
  const ExperimentSummary s = ComputeSummary(tracks, o);
  EXPECT_EQ(s.report_horizons_s, (std::vector<double>{68 / 342.0, 34 / 342.0}));
  EXPECT_EQ(s.test_horizons_s, (std::vector<double>{34 / 342.0, 68 / 342.0}));
  EXPECT_EQ(s.missing_horizons_s, (std::vector<double>{9.0}));
}

TEST(SummaryErrors, BadInputNamesTheTrack) {
  auto tracks = testing::MakeSyntheticTracks(6, 3, 0);
  SummaryOptions o;
  auto missing = tracks;
  missing[3].angle_rad.erase("bac");
  o.tested = {"bac"};
  try {
    ComputeSummary(missing, o);
    FAIL() << "no throw";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("track 3, method 'bac' missing"), std::string::npos) << e.what();
  }
  auto nan = tracks;
  nan[2].angle_rad["ave"][7] = std::nan("");
  EXPECT_THROW(ComputeSummary(nan, o), std::invalid_argument);
  auto grid = tracks;
  grid[4].horizons_s[5] += 0.01;
  EXPECT_THROW(ComputeSummary(grid, o), std::invalid_argument);
  o.tested = {"nonexistent"};
  EXPECT_THROW(ComputeSummary(tracks, o), std::invalid_argument);
  for (auto& t : tracks) t.excluded = true;
  EXPECT_THROW(ComputeSummary(tracks, SummaryOptions{}), std::invalid_argument);
}

// A failed stage A or most tracks excluded used to leave a confident verdict ("+33.6 %, better").
TEST(SummaryVerdict, MostTracksExcludedWithholdsTheVerdict) {
  const auto tracks = testing::MakeSyntheticTracks(20, 11, 21);  // 21 of 41 excluded
  SummaryOptions o;
  o.bootstrap = 200;
  const ExperimentSummary s = ComputeSummary(tracks, o);
  ASSERT_EQ(s.verdict_withheld.size(), 1u);
  EXPECT_EQ(s.verdict_withheld[0], "most tracks excluded: 21 of 41");
  const MethodSummary* bac = s.Find("bac");
  ASSERT_NE(bac, nullptr);
  EXPECT_EQ(bac->headline, "bac: no verdict: most tracks excluded: 21 of 41");
  EXPECT_TRUE(std::isnan(bac->better_up_to_s));
  int tested = 0;
  for (const auto& h : bac->horizons) {
    if (!h.tested) continue;
    ++tested;
    EXPECT_EQ(h.verdict, kVerdictWithheld) << h.horizon_s;
  }
  EXPECT_GT(tested, 0);
  // Half excluded still gives a verdict.
  EXPECT_TRUE(ComputeSummary(testing::MakeSyntheticTracks(20, 11, 20), o).verdict_withheld.empty());
}

TEST(SummaryVerdict, FailedStageAWithholdsEveryVerdict) {
  SummaryOptions o;
  o.bootstrap = 200;
  ExperimentSummary s = ComputeSummary(testing::MakeSyntheticTracks(30, 11, 0), o);
  ASSERT_TRUE(std::isfinite(s.Find("bac")->better_up_to_s));  // BAC is better before
  WithholdVerdict(&s, "stage A failed: imu1: R_m_i is 173 deg from the truth");
  for (const auto& m : s.methods) {
    if (m.is_baseline) continue;
    EXPECT_EQ(m.headline, m.method + ": no verdict: stage A failed: imu1: R_m_i is 173 deg from the truth");
    for (const auto& h : m.horizons) EXPECT_NE(h.verdict, kVerdictBetter);
  }
}

TEST(TypicalTrack, MedianRatio) {
  auto tracks = testing::MakeSyntheticTracks(5, 3, 1);
  std::vector<std::pair<double, int>> r;
  for (int i = 0; i < 5; ++i) {
    r.emplace_back(tracks[i].angle_rad["bac"][20] / tracks[i].angle_rad["ave"][20], i);
  }
  std::sort(r.begin(), r.end());
  EXPECT_EQ(ChooseTypicalTrack(tracks, "bac", "ave", 1.0), r[2].second);
  EXPECT_THROW(ChooseTypicalTrack(tracks, "bac", "ave", 9.0), std::invalid_argument);
}

// Fewer tracks than any Holm-corrected Wilcoxon verdict needs (2 / 2^n * 9 horizons >= 0.05 for
// n < 9): the verdict says so instead of "no significant difference"; from n = 9 on it is a verdict.
TEST(SummaryTooFew, VerdictNamesTooFewTracks) {
  EXPECT_TRUE(TooFewForVerdict(8, 9, 0.05));
  EXPECT_FALSE(TooFewForVerdict(9, 9, 0.05));
  EXPECT_TRUE(TooFewForVerdict(5, 1, 0.05));   // 2 / 32 = 0.0625
  EXPECT_FALSE(TooFewForVerdict(6, 1, 0.05));  // 2 / 64
  const auto few = ComputeSummary(testing::MakeSyntheticTracks(8, 11), SummaryOptions{});
  const MethodSummary* bac = few.Find("bac");
  ASSERT_NE(bac, nullptr);
  for (const auto& h : bac->horizons) {
    if (h.tested) {
      EXPECT_EQ(h.verdict, kVerdictTooFew) << h.horizon_s << " s";
    }
  }
  EXPECT_NE(bac->headline.find("too few tracks for a verdict"), std::string::npos) << bac->headline;
  const auto enough = ComputeSummary(testing::MakeSyntheticTracks(12, 11), SummaryOptions{});
  for (const auto& h : enough.Find("bac")->horizons) {
    if (h.tested) {
      EXPECT_NE(h.verdict, kVerdictTooFew) << h.horizon_s << " s";
    }
  }
}

}  // namespace
}  // namespace bacsim::results
