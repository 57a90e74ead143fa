// CompareTracks / TruthDifferences on synthetic scores with a known answer: a method made 30 %
// worse in B is flagged at every horizon, identical runs pass, different track lists and truths
// are refused naming what differs, too few tracks give no verdict.
#include <gtest/gtest.h>

#include <functional>
#include <random>

#include "bacsim/results/compare.h"
#include "common/message_of.h"

namespace brs = bacsim::results;

namespace {

using bacsim::testutil::MessageOf;

std::vector<brs::TrackScores> Tracks(int n, uint64_t seed, double bac_factor) {
  std::mt19937_64 rng(seed);
  std::lognormal_distribution<double> g(0.0, 0.5);
  std::vector<brs::TrackScores> out(n);
  const std::vector<double> h = {0.25, 0.5, 1.0, 1.5, 2.0, 2.5, 3.0, 4.0, 5.0};
  for (int k = 0; k < n; ++k) {
    out[k].track = k;
    out[k].horizons_s = h;
    for (double hh : h) {
      const double ave = 1e-3 * hh * g(rng);
      out[k].angle_rad["ave"].push_back(ave);
      out[k].angle_rad["bac"].push_back(ave * (0.9 + 0.1 * g(rng)) * bac_factor);
    }
  }
  return out;
}

}  // namespace

TEST(Compare, FlagsADegradedMethodAndPassesIdenticalRuns) {
  const auto a = Tracks(30, 1, 1.0);
  auto b = a;
  for (auto& t : b)
    for (double& v : t.angle_rad["bac"]) v *= 1.3;
  const auto r = brs::CompareTracks(a, b, {});
  ASSERT_EQ(r.worse, std::vector<std::string>{"bac"});
  for (const auto& m : r.methods)
    for (const auto& c : m.cells) {
      if (m.method == "bac") {
        EXPECT_EQ(c.verdict, brs::kVerdictWorse) << c.horizon_s;
        EXPECT_NEAR(c.change_pct.estimate, 30.0, 1e-9);
        EXPECT_LT(c.change_pct.lo, 30.0 + 1e-9);
      } else {
        EXPECT_EQ(c.verdict, brs::kVerdictIdentical);
      }
    }
  const auto same = brs::CompareTracks(a, a, {});
  EXPECT_TRUE(same.worse.empty());
  // Too few tracks: 2 / 2^8 * 9 >= 0.05, no verdict however large the change.
  const auto few = brs::CompareTracks(Tracks(8, 2, 1.0),
                                      [&] {
                                        auto t = Tracks(8, 2, 1.0);
                                        for (auto& s : t)
                                          for (double& v : s.angle_rad["bac"]) v *= 2.0;
                                        return t;
                                      }(),
                                      {});
  EXPECT_TRUE(few.worse.empty());
  for (const auto& c : few.methods[1].cells) EXPECT_EQ(c.verdict, brs::kVerdictTooFew);
}

TEST(Compare, RefusesOtherTracksAndOtherTruths) {
  const auto a = Tracks(12, 1, 1.0);
  auto b = Tracks(13, 1, 1.0);
  EXPECT_NE(MessageOf([&] { brs::CompareTracks(a, b, {}); }).find("only in B: track 12"), std::string::npos);
  std::vector<std::string> notes;
  const auto diff = brs::TruthDifferences("name: x\nseed: 1\nprotocol: {bac_window: 30, tracks: 44}\n",
                                          "name: y\nseed: 7\nprotocol: {bac_window: 2, tracks: 44}\n", &notes);
  EXPECT_EQ(diff, std::vector<std::string>{"seed: 1 vs 7"});
  EXPECT_EQ(notes, (std::vector<std::string>{"name: x vs y", "protocol.bac_window: 30 vs 2"}));
  const auto imu = brs::TruthDifferences("imus: [{name: imu0, bias_drift: {sigma: [1, 2, 3]}}]\n",
                                         "imus: [{name: imu0, bias_drift: {sigma: [1, 5, 3]}}]\n", nullptr);
  EXPECT_EQ(imu, std::vector<std::string>{"imus[0].bias_drift.sigma[1]: 2 vs 5"});
}
