// Synthetic per-track scores with a known answer, shared by the summary tests and the report
// fixture: BAC 20% better than AVE up to 1 s, 10% better at 1.5 s, equal from 2 s on (with 5%
// independent per-track noise); BAC-2 equal to AVE; imu0 30% worse everywhere; imu1 equal;
// the oracle 25% better everywhere.
#pragma once

#include <algorithm>
#include <cmath>
#include <random>
#include <vector>

#include "bacsim/results/results.h"

namespace bacsim::results::testing {

inline double BacFactor(double h_s) {  // 1 - 0.2 f(h), f = 1 up to 1 s, linear to 0 at 2 s
  return 1.0 - 0.2 * std::clamp(2.0 - h_s, 0.0, 1.0);
}

inline std::vector<TrackScores> MakeSyntheticTracks(int n_tracks, uint64_t seed, int n_excluded = 2) {
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> normal(0.0, 1.0);
  std::uniform_real_distribution<double> uniform(0.5, 1.5);
  std::vector<double> grid;
  for (int k = 0; k <= 100; ++k) grid.push_back(0.05 * k);
  std::vector<TrackScores> tracks;
  for (int i = 0; i < n_tracks; ++i) {
    TrackScores t;
    t.track = i;
    t.horizons_s = grid;
    const double scale = 1e-3 * uniform(rng);  // [rad/s] this track's drift rate
    for (double h : grid) {
      const double ave = scale * h * (1.0 + 0.1 * normal(rng));
      auto noisy = [&](double factor) { return std::max(0.0, ave * factor * (1.0 + 0.05 * normal(rng))); };
      t.angle_rad["ave"].push_back(std::max(0.0, ave));
      t.angle_rad["bac"].push_back(noisy(BacFactor(h)));
      t.angle_rad["bac2"].push_back(noisy(1.0));
      t.angle_rad["oracle"].push_back(noisy(0.75));
      t.angle_rad["imu0"].push_back(noisy(1.3));
      t.angle_rad["imu1"].push_back(noisy(1.0));
    }
    // Axis choices: x always IMU 0, y alternates 1/2, z IMU 2; the oracle agrees on x always,
    // on y for even tracks only (it picks 1), never on z (it picks 0).
    t.bac_imu = {{0, 1 + i % 2, 2}};
    t.oracle_imu = {{0, 1, 0}};
    t.bac_fallback = i % 11 == 0;
    t.bac_condition = 1.0 + 0.1 * i;
    tracks.push_back(std::move(t));
  }
  for (int j = 0; j < n_excluded; ++j) {
    TrackScores t;
    t.track = n_tracks + j;
    t.excluded = true;
    t.exclusion_reason = j % 2 == 0 ? "camera lost the screen, 12 frames" : "stage B diverged";
    tracks.push_back(std::move(t));
  }
  return tracks;
}

}  // namespace bacsim::results::testing
