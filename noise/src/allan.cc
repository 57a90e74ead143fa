#include "bacsim/noise/allan.h"

#include <algorithm>
#include <cmath>
#include <stdexcept>

namespace bacsim::noise {

std::vector<AllanPoint> OverlappingAllanDeviation(const std::vector<double>& y, double rate_hz,
                                                  const std::vector<long long>& cluster_sizes) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("OverlappingAllanDeviation: rate_hz must be > 0");
  const long long n = static_cast<long long>(y.size());
  const double dt_s = 1.0 / rate_hz;
  // theta has n + 1 entries: the integral of y up to each sample boundary. Summed in long double
  // so the second differences of large sums keep their digits.
  std::vector<long double> theta(n + 1, 0.0L);
  for (long long k = 0; k < n; ++k) theta[k + 1] = theta[k] + static_cast<long double>(y[k]) * dt_s;
  std::vector<AllanPoint> out;
  for (const long long m : cluster_sizes) {
    if (m < 1) throw std::invalid_argument("OverlappingAllanDeviation: cluster size must be >= 1");
    if (2 * m > n) continue;
    const long long terms = n + 1 - 2 * m;
    long double sum = 0.0L;
    for (long long k = 0; k < terms; ++k) {
      const long double d = theta[k + 2 * m] - 2.0L * theta[k + m] + theta[k];
      sum += d * d;
    }
    const double tau_s = m * dt_s;
    AllanPoint p;
    p.tau_s = tau_s;
    p.clusters = terms;
    p.adev = std::sqrt(static_cast<double>(sum / (2.0L * tau_s * tau_s * terms)));
    out.push_back(p);
  }
  return out;
}

std::vector<long long> LogSpacedClusterSizes(long long n_samples, int points_per_decade) {
  std::vector<long long> m;
  if (points_per_decade < 1) throw std::invalid_argument("LogSpacedClusterSizes: points_per_decade < 1");
  for (int i = 0;; ++i) {
    const long long v = static_cast<long long>(std::llround(std::pow(10.0, double(i) / points_per_decade)));
    if (2 * v > n_samples) break;
    if (m.empty() || v > m.back()) m.push_back(v);
  }
  return m;
}

double WhiteNoiseDensity(const std::vector<double>& y, double rate_hz, double max_tau_s) {
  if (!(rate_hz > 0.0)) throw std::invalid_argument("WhiteNoiseDensity: rate_hz must be > 0");
  const long long n = static_cast<long long>(y.size());
  if (n < 100) throw std::invalid_argument("WhiteNoiseDensity: " + std::to_string(n) + " samples, need >= 100");
  const double tau_max = std::min(max_tau_s, 0.1 * static_cast<double>(n) / rate_hz);
  std::vector<long long> m;
  for (long long v : LogSpacedClusterSizes(n, 10))
    if (v >= 10 && static_cast<double>(v) / rate_hz <= tau_max) m.push_back(v);
  if (m.empty()) m.push_back(10);
  std::vector<double> N;
  for (const AllanPoint& p : OverlappingAllanDeviation(y, rate_hz, m)) N.push_back(p.adev * std::sqrt(p.tau_s));
  std::nth_element(N.begin(), N.begin() + N.size() / 2, N.end());
  return N[N.size() / 2];
}

}  // namespace bacsim::noise
