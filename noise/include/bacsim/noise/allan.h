// Overlapping Allan deviation of a rate signal, for checking noise models against their
// parameters (IEEE Std 952 conventions): for white rate noise of density N, sigma(tau) =
// N / sqrt(tau); for a bias random walk of density K, sigma(tau) = K sqrt(tau / 3).
#pragma once

#include <vector>

namespace bacsim::noise {

struct AllanPoint {
  double tau_s = 0.0;      // [s] cluster time m / rate_hz
  double adev = 0.0;       // [unit of the rate] overlapping Allan deviation
  long long clusters = 0;  // number of overlapping second differences averaged
};

// Overlapping Allan deviation of samples y at rate_hz for each cluster size m (in samples):
//   theta_k = sum_{j<k} y_j / rate_hz,
//   AVAR(m) = sum_{k=0}^{K-2m} (theta_{k+2m} - 2 theta_{k+m} + theta_k)^2 / (2 tau^2 (K+1-2m)).
// Cluster sizes with 2m > number of samples are skipped. Throws on rate_hz <= 0 or m < 1.
std::vector<AllanPoint> OverlappingAllanDeviation(const std::vector<double>& y, double rate_hz,
                                                  const std::vector<long long>& cluster_sizes);

// Roughly log-spaced cluster sizes from 1 to n_samples / 2 (points_per_decade per decade).
std::vector<long long> LogSpacedClusterSizes(long long n_samples, int points_per_decade = 10);

// White rate-noise density N [unit of y / sqrt(Hz)] of a static record y at rate_hz, read off its
// Allan deviation where white noise dominates: the median of sigma(tau) sqrt(tau) over the
// log-spaced tau in [10 samples, min(max_tau_s, duration / 10)] (below 10 samples a sensor's
// anti-alias filter lowers sigma; at long tau bias instability and random walk raise it). Throws
// std::invalid_argument when the record is shorter than 100 samples or rate_hz <= 0.
double WhiteNoiseDensity(const std::vector<double>& y, double rate_hz, double max_tau_s = 1.0);

}  // namespace bacsim::noise
