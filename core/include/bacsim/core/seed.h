// Counter-based seed derivation: the seed of a random stream is a hash of a base seed and the
// stream's path of indices (a track, an IMU, an error term, a resampling size, ...), so that every
// stream is reproducible on its own, whatever else is drawn, in whatever order or thread. The hash
// is the output function of splitmix64 (Steele, Lea & Flood, OOPSLA 2014; the multipliers of
// Stafford's "Mix13"), a bijection on 64-bit words with full avalanche. The derivation is part of
// every result's numbers: never change it.
#pragma once

#include <cstdint>
#include <initializer_list>

namespace bacsim::core {

// splitmix64's output function of state x (the golden-ratio increment added first).
inline constexpr std::uint64_t SplitMix64(std::uint64_t x) {
  x += 0x9e3779b97f4a7c15ULL;
  x = (x ^ (x >> 30)) * 0xbf58476d1ce4e5b9ULL;
  x = (x ^ (x >> 27)) * 0x94d049bb133111ebULL;
  return x ^ (x >> 31);
}

// The seed of the stream at `path` below base_seed: the base mixed, then each index xored in and
// mixed in turn, so neighbouring indices give unrelated seeds and {1, 2} differs from {2, 1}.
inline constexpr std::uint64_t DeriveSeed(std::uint64_t base_seed, std::initializer_list<std::uint64_t> path) {
  std::uint64_t h = SplitMix64(base_seed);
  for (std::uint64_t index : path) h = SplitMix64(h ^ index);
  return h;
}

}  // namespace bacsim::core
