// core/seed.h: splitmix64's reference output, the derivation's path rule, and its avalanche.
#include "bacsim/core/seed.h"

#include <gtest/gtest.h>

#include <bitset>
#include <cstdint>
#include <set>

namespace bacsim::core {
namespace {

TEST(Seed, SplitMix64GivesTheReferenceOutput) {
  // The first output of splitmix64 seeded with 0 (its published reference value).
  EXPECT_EQ(SplitMix64(0), 0xe220a8397b1dcdafULL);
  static_assert(SplitMix64(0) == 0xe220a8397b1dcdafULL, "constexpr");
}

TEST(Seed, DeriveSeedMixesTheBaseThenEachIndexInTurn) {
  EXPECT_EQ(DeriveSeed(7, {}), SplitMix64(7));
  EXPECT_EQ(DeriveSeed(7, {3, 9}), SplitMix64(SplitMix64(SplitMix64(7) ^ 3) ^ 9));
  EXPECT_NE(DeriveSeed(7, {3, 9}), DeriveSeed(7, {9, 3}));  // a path, not a set
  // Values of an independent implementation (Python, 64-bit wrap-around arithmetic): the seeds of
  // noise::SeedFor(1, track 0, imu 0, kWhite) and TrackStreamSeed(42, track 3, kMotionStream).
  EXPECT_EQ(DeriveSeed(1, {0, 0, 1}), 0x3fa25e1657e024c1ULL);
  EXPECT_EQ(DeriveSeed(42, {3, 0x6d6f74696f6eULL}), 0x5cdca0743184e6b0ULL);
}

TEST(Seed, NeighbouringIndicesGiveUnrelatedSeeds) {
  // 10,000 consecutive indices: all seeds distinct, and one flipped input bit flips half of the
  // output bits on average (32 of 64; over 64 x 1000 flips the mean's standard error is ~0.016).
  std::set<uint64_t> seen;
  for (uint64_t i = 0; i < 10000; ++i) seen.insert(DeriveSeed(5, {i}));
  EXPECT_EQ(seen.size(), 10000u);
  double flipped = 0.0;
  int n = 0;
  for (uint64_t x = 0; x < 1000; ++x) {
    for (int bit = 0; bit < 64; ++bit, ++n)
      flipped += std::bitset<64>(SplitMix64(x) ^ SplitMix64(x ^ (1ULL << bit))).count();
  }
  EXPECT_NEAR(flipped / n, 32.0, 0.1);
}

}  // namespace
}  // namespace bacsim::core
