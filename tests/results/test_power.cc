// The power estimate (power.h) against the analytic sample size of a paired test on normal
// differences.
#include <gtest/gtest.h>

#include <cmath>
#include <random>
#include <vector>

#include "bacsim/results/power.h"

namespace bacsim::results {
namespace {

// A pilot of m tracks at one horizon (1 s): AVE's error 4 + 0.1 N(0,1), BAC = AVE + N(0, sigma).
std::vector<TrackScores> NormalPilot(int m, double sigma, uint64_t seed) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::vector<TrackScores> tracks(m);
  for (int i = 0; i < m; ++i) {
    tracks[i].track = i;
    tracks[i].horizons_s = {1.0};
    const double ave = 4.0 + 0.1 * normal(rng);
    tracks[i].angle_rad["ave"] = {ave};
    tracks[i].angle_rad["bac"] = {ave + sigma * normal(rng)};
  }
  return tracks;
}

PowerOptions OneHorizon(double effect_pct) {
  PowerOptions o;
  o.effect_pct = effect_pct;
  o.summary.test_horizons_s = {1.0};
  o.summary.report_horizons_s = {};
  return o;
}

// Wilcoxon signed-rank on normal differences of mean delta and sd sigma, two-sided level alpha:
// n = (z_{1-alpha/2} + z_power)^2 (sigma / delta)^2 / (3 / pi), the paired z-test's n over the
// Wilcoxon test's asymptotic relative efficiency 3 / pi (Lehmann, Nonparametrics, 1975, ch. 4).
double AnalyticN(double delta, double sigma, double alpha, double power) {
  const double z = NormalQuantile(1.0 - alpha / 2) + NormalQuantile(power);
  return z * z * (sigma / delta) * (sigma / delta) * M_PI / 3.0;
}

TEST(Power, NormalDifferencesMatchTheAnalyticSampleSize) {
  // The mean AVE error is 4, so +5 % is a mean difference of -0.2: delta / sd = 0.526 and 0.263
  // (analytic n 29.7 and 118.7). Tolerance 15 %: the resampling error of n (R = 1000, power s.e.
  // 0.013, about 1.5 tracks at n = 33) plus the finite-n departure from the asymptotic formula.
  for (double sigma : {0.4, 0.8}) {
    const auto pilot = NormalPilot(3000, sigma, 17);
    const PowerResult r = EstimatePower(pilot, OneHorizon(5.0));
    ASSERT_EQ(r.horizons.size(), 1u);
    // BAC's errors scaled by c = 0.95 mean(AVE) / mean(BAC) ~ 0.95: d' = (c - 1) AVE + c sigma N,
    // of mean -0.2 and sd ~ 0.95 sigma (AVE's own 0.1 spread adds 0.005).
    const double want = AnalyticN(0.2, 0.95 * sigma, 0.05, 0.8);
    const PowerHorizon& h = r.horizons[0];
    std::printf("sigma %.1f (delta 0.2): estimated n %d (power %.3f +- %.3f, %.3f at n - 1), analytic %.1f\n", sigma,
                h.tracks, h.power_at, h.power_se, h.power_below, want);
    EXPECT_NEAR(h.tracks, want, 0.15 * want);
    EXPECT_GE(h.power_at, 0.8);
    EXPECT_LT(h.power_below, 0.8);
    EXPECT_GT(h.walsh_below_zero, 0.5);
  }
}

TEST(Power, DeterministicAndMonotoneInTheEffect) {
  const auto pilot = NormalPilot(200, 0.4, 3);
  const PowerResult a = EstimatePower(pilot, OneHorizon(5.0));
  const PowerResult b = EstimatePower(pilot, OneHorizon(5.0));
  EXPECT_EQ(a.horizons[0].tracks, b.horizons[0].tracks);
  EXPECT_EQ(a.horizons[0].power_at, b.horizons[0].power_at);
  const PowerResult big = EstimatePower(pilot, OneHorizon(10.0));
  EXPECT_LT(big.horizons[0].tracks, a.horizons[0].tracks);
}

TEST(Power, BadOptionsAreRefusedNamingThem) {
  const auto pilot = NormalPilot(20, 0.2, 3);
  PowerOptions o = OneHorizon(0.0);
  try {
    EstimatePower(pilot, o);
    FAIL() << "effect 0 accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("--effect"), std::string::npos) << e.what();
  }
  o = OneHorizon(10.0);
  o.power = 1.0;
  EXPECT_THROW(EstimatePower(pilot, o), std::invalid_argument);
  o = OneHorizon(10.0);
  o.method = "nope";
  EXPECT_THROW(EstimatePower(pilot, o), std::invalid_argument);
}

}  // namespace
}  // namespace bacsim::results
