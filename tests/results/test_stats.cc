// Statistics: Wilcoxon signed-rank (exact and normal), Holm, bootstrap CIs, normal quantile.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <random>
#include <vector>

#include "bacsim/results/stats.h"

namespace bacsim::results {
namespace {

TEST(NormalTest, QuantileKnownValuesAndRoundTrip) {
  EXPECT_NEAR(NormalQuantile(0.975), 1.959963984540054, 1e-12);
  EXPECT_NEAR(NormalQuantile(0.5), 0.0, 1e-15);
  EXPECT_NEAR(NormalQuantile(1e-10), -6.361340902404056, 1e-9);
  for (double p : {1e-300, 1e-12, 0.001, 0.1, 0.3, 0.7, 0.99, 1 - 1e-12}) {
    EXPECT_NEAR(NormalCdf(NormalQuantile(p)) / p, 1.0, 1e-10) << "p = " << p;
  }
  EXPECT_THROW(NormalQuantile(1.5), std::invalid_argument);
}

TEST(WilcoxonTest, FiveAllPositiveExact) {
  const WilcoxonResult r = WilcoxonSignedRank({0.3, 1.2, 0.7, 2.0, 0.1});
  EXPECT_TRUE(r.exact);
  EXPECT_EQ(r.n, 5);
  EXPECT_DOUBLE_EQ(r.w_plus, 15.0);
  EXPECT_DOUBLE_EQ(r.p_greater, 1.0 / 32.0);  // only the all-positive pattern reaches 15
  EXPECT_DOUBLE_EQ(r.p_less, 1.0);
  EXPECT_DOUBLE_EQ(r.p_two_sided, 1.0 / 16.0);
}

TEST(WilcoxonTest, HandComputedExact) {
  // Ranks 1..5, rank 2 negative: W+ = 13. P(W+ >= 13) = #subsets of {1..5} with sum >= 13 / 32
  // = #complements with sum <= 2 ({}, {1}, {2}) / 32 = 3/32; P(W+ <= 13) = 1 - 2/32.
  const WilcoxonResult r = WilcoxonSignedRank({1.0, -2.0, 3.0, 4.0, 5.0});
  EXPECT_EQ(r.n, 5);
  EXPECT_TRUE(r.exact);
  EXPECT_DOUBLE_EQ(r.w_plus, 13.0);
  EXPECT_DOUBLE_EQ(r.w_minus, 2.0);
  EXPECT_DOUBLE_EQ(r.p_greater, 3.0 / 32.0);
  EXPECT_DOUBLE_EQ(r.p_less, 30.0 / 32.0);
  EXPECT_DOUBLE_EQ(r.p_two_sided, 6.0 / 32.0);
}

TEST(WilcoxonTest, ZerosDroppedThenNormalApproximation) {
  // The same ranks with two zero differences: dropped (n = 5), and with zeros the exact untied
  // distribution is not the null one, so the normal approximation is used (as SciPy's default
  // does): z = (|13 - 7.5| - 0.5) / sqrt(5 * 6 * 11 / 24), p = erfc(z / sqrt 2).
  const WilcoxonResult r = WilcoxonSignedRank({0.0, 1.0, -2.0, 0.0, 3.0, 4.0, 5.0});
  EXPECT_EQ(r.n, 5);
  EXPECT_EQ(r.n_zero, 2);
  EXPECT_FALSE(r.exact);
  EXPECT_DOUBLE_EQ(r.w_plus, 13.0);
  const double z = 5.0 / std::sqrt(13.75);
  EXPECT_NEAR(r.z, z, 1e-12);
  EXPECT_NEAR(r.p_two_sided, std::erfc(z / std::sqrt(2.0)), 1e-12);
}

TEST(WilcoxonTest, ExactMatchesBruteForceEnumeration) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> normal(0.3, 1.0);
  for (int n : {1, 2, 6, 12}) {
    std::vector<double> d(n);
    for (double& v : d) v = normal(rng);
    const WilcoxonResult r = WilcoxonSignedRank(d);
    ASSERT_TRUE(r.exact);
    // Ranks of |d| (no ties with continuous data), then all 2^n sign patterns.
    std::vector<int> rank(n);
    for (int i = 0; i < n; ++i) {
      rank[i] = 1;
      for (int j = 0; j < n; ++j) rank[i] += std::abs(d[j]) < std::abs(d[i]);
    }
    double ge = 0, le = 0;
    for (unsigned mask = 0; mask < (1u << n); ++mask) {
      int w = 0;
      for (int i = 0; i < n; ++i) w += (mask >> i & 1u) ? rank[i] : 0;
      ge += w >= r.w_plus;
      le += w <= r.w_plus;
    }
    EXPECT_DOUBLE_EQ(r.p_greater, ge / (1u << n)) << "n = " << n;
    EXPECT_DOUBLE_EQ(r.p_less, le / (1u << n)) << "n = " << n;
  }
}

TEST(WilcoxonTest, TiesAverageRanksAndNormalWithTieCorrection) {
  // |d| = 1,1,2,2,3 -> ranks 1.5,1.5,3.5,3.5,5; W+ = 13.5. Var = 5*6*11/24 - (2*(8-2))/48 = 13.5.
  // p-values computed independently (Python, math.erfc) from z = (|W+ - 7.5| - 0.5) / sqrt(13.5).
  const WilcoxonResult r = WilcoxonSignedRank({-1.0, 1.0, 2.0, 2.0, 3.0});
  EXPECT_TRUE(r.ties);
  EXPECT_FALSE(r.exact);
  EXPECT_DOUBLE_EQ(r.w_plus, 13.5);
  EXPECT_DOUBLE_EQ(r.w_minus, 1.5);
  EXPECT_NEAR(r.z, 1.4969103983674976, 1e-12);
  EXPECT_NEAR(r.p_two_sided, 0.13441657417036035, 1e-12);
  EXPECT_NEAR(r.p_greater, 0.06720828708518017, 1e-12);
  EXPECT_NEAR(r.p_less, 0.9615593975456473, 1e-12);
}

TEST(WilcoxonTest, NormalApproximationKnownValueAboveExactLimit) {
  // n = 60 > 50: d = +-i with ranks {49..60, 8} negative, W- = 654 + 8 = 662, W+ = 1168; mean
  // 915, var 18452.5. Reference p-values from Python (math.erfc), continuity corrected.
  std::vector<double> d;
  for (int i = 1; i <= 60; ++i) d.push_back((i >= 49 || i == 8) ? -i : i);
  const WilcoxonResult r = WilcoxonSignedRank(d);
  EXPECT_FALSE(r.exact);
  EXPECT_DOUBLE_EQ(r.w_plus, 1168.0);
  const double z = 252.5 / std::sqrt(18452.5);
  EXPECT_NEAR(r.z, z, 1e-12);
  EXPECT_NEAR(r.p_two_sided, std::erfc(z / std::sqrt(2.0)), 1e-12);
  EXPECT_NEAR(r.p_greater, 0.5 * std::erfc(z / std::sqrt(2.0)), 1e-12);
}

TEST(WilcoxonTest, ExactUpToFiftyWithoutTies) {
  // n = 40 (exact since the limit is SciPy's 50): d = +-i with ranks {33..40, 8} negative,
  // W+ = 520. The exact tail differs from the normal approximation's 0.1411.
  std::vector<double> d;
  for (int i = 1; i <= 40; ++i) d.push_back((i >= 33 || i == 8) ? -i : i);
  const WilcoxonResult r = WilcoxonSignedRank(d);
  EXPECT_TRUE(r.exact);
  EXPECT_DOUBLE_EQ(r.w_plus, 520.0);
  EXPECT_DOUBLE_EQ(r.p_two_sided, 2.0 * r.p_greater);
  EXPECT_NEAR(r.p_two_sided, 0.1423485195809917, 1e-12);  // scipy.stats.wilcoxon(d), SciPy 1.10
  d.push_back(41.0);                                      // 41 ... 50 exact, 51 normal
  for (int i = 42; i <= 51; ++i) d.push_back(i);
  EXPECT_FALSE(WilcoxonSignedRank(d).exact);
  d.pop_back();
  EXPECT_TRUE(WilcoxonSignedRank(d).exact);
}

TEST(WilcoxonTest, ExactAndNormalAgreeNearTheLimit) {
  // At n = 30 the exact tail and the continuity-corrected normal differ by well under 0.005.
  std::vector<double> d;
  for (int i = 1; i <= 30; ++i) d.push_back((i % 5 == 0) ? -i : i);
  const WilcoxonResult r = WilcoxonSignedRank(d);
  ASSERT_TRUE(r.exact);
  const double mean = 30 * 31 / 4.0, sd = std::sqrt(30 * 31 * 61 / 24.0);
  const double p_normal = 2.0 * NormalCdf(-(std::abs(r.w_plus - mean) - 0.5) / sd);
  EXPECT_NEAR(r.p_two_sided, p_normal, 0.005);
  EXPECT_LT(r.p_two_sided, 0.05);
}

TEST(WilcoxonTest, AllZeroGivesNoEvidence) {
  const WilcoxonResult r = WilcoxonSignedRank({0.0, 0.0, 0.0});
  EXPECT_EQ(r.n, 0);
  EXPECT_EQ(r.n_zero, 3);
  EXPECT_DOUBLE_EQ(r.p_two_sided, 1.0);
  EXPECT_THROW(WilcoxonSignedRank({1.0, NAN}), std::invalid_argument);
}

TEST(HolmTest, KnownVector) {
  // Sorted 0.005, 0.01, 0.03, 0.04 times 4, 3, 2, 1 = 0.02, 0.03, 0.06, 0.04 -> monotone 0.06.
  const std::vector<double> adj = HolmAdjust({0.01, 0.04, 0.03, 0.005});
  ASSERT_EQ(adj.size(), 4u);
  EXPECT_NEAR(adj[0], 0.03, 1e-15);
  EXPECT_NEAR(adj[1], 0.06, 1e-15);
  EXPECT_NEAR(adj[2], 0.06, 1e-15);
  EXPECT_NEAR(adj[3], 0.02, 1e-15);
  const std::vector<double> capped = HolmAdjust({0.5, 0.6});
  EXPECT_DOUBLE_EQ(capped[0], 1.0);
  EXPECT_DOUBLE_EQ(capped[1], 1.0);
  EXPECT_TRUE(HolmAdjust({}).empty());
  EXPECT_THROW(HolmAdjust({0.1, 1.2}), std::invalid_argument);
}

// Coverage of the 95% interval of a normal mean, n = 30, over 1000 samples (fixed seeds). A
// bootstrap interval of a mean is about a z-interval with the biased sd, so its true coverage is
// P(|t_29| < 1.96 sqrt(29/30)) = 0.936; binomial sd over 1000 samples is 0.008, so the band
// [0.91, 0.96] is more than 3 sd on either side.
void ExpectCoverage(CiMethod method) {
  std::mt19937_64 rng(2024);
  std::normal_distribution<double> normal(1.0, 2.0);
  const int samples = 1000;
  int covered = 0;
  for (int s = 0; s < samples; ++s) {
    std::vector<double> x(30);
    for (double& v : x) v = normal(rng);
    BootstrapOptions o;
    o.resamples = 1000;
    o.seed = 1000 + s;
    o.method = method;
    const ConfidenceInterval ci = MeanCi(x, o);
    ASSERT_LE(ci.lo, ci.estimate);
    ASSERT_GE(ci.hi, ci.estimate);
    covered += ci.lo <= 1.0 && 1.0 <= ci.hi;
  }
  const double coverage = static_cast<double>(covered) / samples;
  ::testing::Test::RecordProperty("coverage", std::to_string(coverage));
  std::printf("coverage %.3f\n", coverage);
  EXPECT_GT(coverage, 0.91);
  EXPECT_LT(coverage, 0.96);
}

TEST(BootstrapTest, PercentileCoverage) { ExpectCoverage(CiMethod::kPercentile); }
TEST(BootstrapTest, BcaCoverage) { ExpectCoverage(CiMethod::kBca); }

TEST(BootstrapTest, DeterministicForASeed) {
  std::vector<double> a(20), b(20);
  for (int i = 0; i < 20; ++i) {
    a[i] = 1.0 + 0.1 * std::sin(i);
    b[i] = 1.3 + 0.1 * std::cos(i);
  }
  BootstrapOptions o;
  o.seed = 99;
  const ConfidenceInterval c1 = ImprovementCi(a, b, o), c2 = ImprovementCi(a, b, o);
  EXPECT_EQ(c1.lo, c2.lo);
  EXPECT_EQ(c1.hi, c2.hi);
  EXPECT_EQ(c1.method, "bca");
  EXPECT_NEAR(c1.estimate, ImprovementPercent(a, b), 1e-12);
  EXPECT_LT(c1.lo, c1.estimate);
  EXPECT_GT(c1.hi, c1.estimate);
  o.seed = 100;
  EXPECT_NE(ImprovementCi(a, b, o).lo, c1.lo);
  EXPECT_EQ(BootstrapIndices(5, 3, 42), BootstrapIndices(5, 3, 42));
}

TEST(BootstrapTest, DegenerateCases) {
  BootstrapOptions o;
  const ConfidenceInterval constant = MeanCi({2.0, 2.0, 2.0}, o);
  EXPECT_DOUBLE_EQ(constant.lo, 2.0);
  EXPECT_DOUBLE_EQ(constant.hi, 2.0);
  const ConfidenceInterval zero_base = ImprovementCi({1.0, 2.0}, {0.0, 0.0}, o);
  EXPECT_TRUE(std::isnan(zero_base.estimate));
  EXPECT_EQ(zero_base.method, "none");
  EXPECT_THROW(MeanDifferenceCi({1.0}, {1.0, 2.0}, o), std::invalid_argument);
}

}  // namespace
}  // namespace bacsim::results
