// Seed streams of the noise models: one independent std::mt19937_64 per (base seed, track, IMU,
// error term), derived by core::DeriveSeed (core/seed.h), so switching one term on or off never
// changes the draws of any other term, and tracks are independent and reproducible. This file
// names the streams; the derivation is core's.
#pragma once

#include <cstdint>
#include <random>

#include "bacsim/core/seed.h"

namespace bacsim::noise {

// Error terms with their own random stream. Values are part of the seed derivation: append new
// terms at the end, never renumber.
enum class NoiseTerm : std::uint64_t {
  kWhite = 1,             // white rate noise
  kRandomWalk = 2,        // bias random walk
  kTurnOn = 3,            // per-track constant bias
  kBiasGm = 4,            // Gauss-Markov bias of eq. (2)
  kBiasDrift = 5,         // systematic slowly drifting bias
  kScaleDrift = 6,        // systematic slowly drifting scale error
  kBiasRegime = 7,        // systematic regime-switching bias
  kScaleRegime = 8,       // systematic regime-switching scale error
  kAccelWhite = 9,        // accelerometer white noise
  kAccelRandomWalk = 10,  // accelerometer bias random walk
  kAccelTurnOn = 11,      // accelerometer per-track constant bias
};

// Seed of one stream: the path (track, IMU, term) below the base seed.
inline std::uint64_t SeedFor(std::uint64_t base_seed, std::uint64_t track, std::uint64_t imu, NoiseTerm term) {
  return core::DeriveSeed(base_seed, {track, imu, static_cast<std::uint64_t>(term)});
}

// Track-level streams (the one registry of them): the motion, the synthetic reference and the
// camera's pixel noise of track `track`, each seeded by TrackStreamSeed(base seed, track, id).
// The values are part of the seed derivation: never change them.
inline constexpr std::uint64_t kMotionStream = 0x6d6f74696f6eULL;  // "motion"
inline constexpr std::uint64_t kReferenceStream = 0x726566ULL;     // "ref"
inline constexpr std::uint64_t kCameraStream = 0x63616dULL;        // "cam"
// The track id of stage A's calibration track (tracks of a run are 0, 1, ...).
inline constexpr std::uint64_t kCalibrationTrack = 0xca11b000ULL;

inline std::uint64_t TrackStreamSeed(std::uint64_t base_seed, std::uint64_t track, std::uint64_t stream) {
  return core::DeriveSeed(base_seed, {track, stream});
}

// Where the streams of one IMU come from: the scenario seed, the track index and the IMU index
// (0-based).
struct SeedStream {
  std::uint64_t base_seed = 1;
  std::uint64_t track = 0;
  std::uint64_t imu = 0;
  std::mt19937_64 Engine(NoiseTerm term) const { return std::mt19937_64(SeedFor(base_seed, track, imu, term)); }
};

}  // namespace bacsim::noise
