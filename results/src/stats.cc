#include "bacsim/results/stats.h"
#include "bacsim/core/quantile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <random>
#include <stdexcept>
#include <string>

namespace bacsim::results {
using core::Quantile;
namespace {

constexpr double kNaN = std::numeric_limits<double>::quiet_NaN();
constexpr double kSqrt2 = 1.41421356237309504880;
constexpr double kSqrt2Pi = 2.50662827463100050242;

// Lower-tail quantile for p in (0, 0.5]: the rational start of Abramowitz & Stegun 26.2.23
// (|error| < 4.5e-4), refined by Halley steps on Phi(x) - p.
double LowerQuantile(double p) {
  const double t = std::sqrt(-2.0 * std::log(p));
  double x = -(t - (2.515517 + t * (0.802853 + t * 0.010328)) / (1.0 + t * (1.432788 + t * (0.189269 + t * 0.001308))));
  for (int it = 0; it < 3; ++it) {
    const double e = NormalCdf(x) - p;
    const double u = e * kSqrt2Pi * std::exp(0.5 * x * x);
    x -= u / (1.0 + 0.5 * x * u);
  }
  return x;
}

// An unbiased integer in [0, bound) from the 64-bit generator, by rejection of the
// 2^64 mod bound lowest values.
uint64_t UniformIndex(std::mt19937_64& rng, uint64_t bound) {
  const uint64_t threshold = (0 - bound) % bound;
  uint64_t r = rng();
  while (r < threshold) r = rng();
  return r % bound;
}

double Mean(const std::vector<double>& x, const std::vector<int>& idx) {
  double s = 0.0;
  for (int i : idx) s += x[i];
  return s / static_cast<double>(idx.size());
}

void CheckSameSize(const std::vector<double>& a, const std::vector<double>& b, const char* where) {
  if (a.size() != b.size()) {
    throw std::invalid_argument(std::string(where) + ": paired samples differ in size (" + std::to_string(a.size()) +
                                " vs " + std::to_string(b.size()) + ")");
  }
  if (a.empty()) throw std::invalid_argument(std::string(where) + ": empty sample");
}

}  // namespace

double NormalCdf(double z) { return 0.5 * std::erfc(-z / kSqrt2); }

double NormalQuantile(double p) {
  if (!(p > 0.0 && p < 1.0)) {
    if (p == 0.0) return -std::numeric_limits<double>::infinity();
    if (p == 1.0) return std::numeric_limits<double>::infinity();
    throw std::invalid_argument("NormalQuantile: p = " + std::to_string(p) + " outside [0, 1]");
  }
  return p <= 0.5 ? LowerQuantile(p) : -LowerQuantile(1.0 - p);
}

WilcoxonResult WilcoxonSignedRank(const std::vector<double>& d, double zero_tol) {
  WilcoxonResult r;
  std::vector<std::pair<double, bool>> abs_pos;  // |d|, d > 0
  abs_pos.reserve(d.size());
  for (size_t i = 0; i < d.size(); ++i) {
    if (!std::isfinite(d[i])) {
      throw std::invalid_argument("WilcoxonSignedRank: difference " + std::to_string(i) + " is not finite");
    }
    if (std::abs(d[i]) <= zero_tol) {
      ++r.n_zero;
    } else {
      abs_pos.emplace_back(std::abs(d[i]), d[i] > 0.0);
    }
  }
  const int n = static_cast<int>(abs_pos.size());
  r.n = n;
  if (n == 0) return r;
  std::sort(abs_pos.begin(), abs_pos.end(), [](const auto& a, const auto& b) { return a.first < b.first; });

  // Average ranks over runs of equal |d|; tie term sum(t^3 - t) for the variance.
  double tie_term = 0.0;
  for (int i = 0; i < n;) {
    int j = i;
    while (j + 1 < n && abs_pos[j + 1].first == abs_pos[i].first) ++j;
    const double rank = 0.5 * (i + j) + 1.0;
    const double t = j - i + 1;
    if (t > 1) {
      r.ties = true;
      tie_term += t * t * t - t;
    }
    for (int k = i; k <= j; ++k) (abs_pos[k].second ? r.w_plus : r.w_minus) += rank;
    i = j + 1;
  }

  const double mean = n * (n + 1.0) / 4.0;
  const double var = n * (n + 1.0) * (2.0 * n + 1.0) / 24.0 - tie_term / 48.0;
  const double sd = std::sqrt(var);
  const double diff = r.w_plus - mean;
  const double corrected = std::max(0.0, std::abs(diff) - 0.5);
  r.z = (diff >= 0.0 ? corrected : -corrected) / sd;

  if (!r.ties && r.n_zero == 0 && n <= kWilcoxonExactMaxN) {
    // Exact null: each rank enters W+ with probability 1/2 independently; count[s] = number of
    // subsets of {1..n} with rank sum s.
    r.exact = true;
    const int max_sum = n * (n + 1) / 2;
    std::vector<double> count(max_sum + 1, 0.0);
    count[0] = 1.0;
    for (int k = 1; k <= n; ++k) {
      for (int s = max_sum; s >= k; --s) count[s] += count[s - k];
    }
    const double total = std::ldexp(1.0, n);
    const int w = static_cast<int>(std::lround(r.w_plus));
    double le = 0.0, ge = 0.0;
    for (int s = 0; s <= max_sum; ++s) {
      if (s <= w) le += count[s];
      if (s >= w) ge += count[s];
    }
    r.p_less = le / total;
    r.p_greater = ge / total;
    r.p_two_sided = std::min(1.0, 2.0 * std::min(r.p_less, r.p_greater));
  } else {
    r.p_greater = NormalCdf(-(diff - 0.5) / sd);
    r.p_less = NormalCdf((diff + 0.5) / sd);
    r.p_two_sided = std::min(1.0, 2.0 * NormalCdf(-corrected / sd));
  }
  return r;
}

std::vector<double> HolmAdjust(const std::vector<double>& p) {
  const size_t m = p.size();
  for (size_t i = 0; i < m; ++i) {
    if (!(p[i] >= 0.0 && p[i] <= 1.0)) {
      throw std::invalid_argument("HolmAdjust: p[" + std::to_string(i) + "] = " + std::to_string(p[i]) +
                                  " is not a probability");
    }
  }
  std::vector<size_t> order(m);
  std::iota(order.begin(), order.end(), 0);
  std::stable_sort(order.begin(), order.end(), [&](size_t a, size_t b) { return p[a] < p[b]; });
  std::vector<double> adj(m);
  double running = 0.0;
  for (size_t k = 0; k < m; ++k) {
    running = std::max(running, std::min(1.0, static_cast<double>(m - k) * p[order[k]]));
    adj[order[k]] = running;
  }
  return adj;
}

std::vector<std::vector<int>> BootstrapIndices(int n, int resamples, uint64_t seed) {
  if (n < 1) throw std::invalid_argument("BootstrapIndices: n must be >= 1");
  return ResampleIndices(n, n, resamples, seed);
}

std::vector<std::vector<int>> ResampleIndices(int population, int size, int resamples, uint64_t seed) {
  if (population < 1 || size < 1) throw std::invalid_argument("ResampleIndices: population and size must be >= 1");
  if (resamples < 1) throw std::invalid_argument("BootstrapIndices: resamples must be >= 1");
  std::mt19937_64 rng(seed);
  std::vector<std::vector<int>> idx(resamples, std::vector<int>(size));
  for (auto& row : idx) {
    for (int& i : row) i = static_cast<int>(UniformIndex(rng, static_cast<uint64_t>(population)));
  }
  return idx;
}

namespace {
// The levels q[0], q[1] of the BCa interval's ends (Efron 1987): bias correction z0 from the share
// of resamples below the estimate (ties count half), acceleration a from the jackknife skewness.
// False when they do not exist (the percentile interval then).
bool BcaLevels(const IndexStatistic& statistic, int n, const std::vector<double>& stats, double estimate, double alpha,
               double q[2]) {
  double below = 0.0;
  for (double s : stats) below += s < estimate ? 1.0 : (s == estimate ? 0.5 : 0.0);
  const double share = below / static_cast<double>(stats.size());
  if (share <= 0.0 || share >= 1.0) return false;
  const double z0 = NormalQuantile(share);
  std::vector<double> jack(n);
  std::vector<int> loo(n - 1);
  for (int i = 0; i < n; ++i) {
    for (int k = 0, j = 0; k < n; ++k) {
      if (k != i) loo[j++] = k;
    }
    jack[i] = statistic(loo);
  }
  const double jack_mean = std::accumulate(jack.begin(), jack.end(), 0.0) / n;
  double num = 0.0, den = 0.0;
  for (double t : jack) {
    const double u = jack_mean - t;
    num += u * u * u;
    den += u * u;
  }
  const double a = den > 0.0 ? num / (6.0 * std::pow(den, 1.5)) : 0.0;
  if (!std::isfinite(a)) return false;
  const double z_tail[2] = {NormalQuantile(alpha), NormalQuantile(1.0 - alpha)};
  for (int k = 0; k < 2; ++k) {
    const double zz = z0 + z_tail[k];
    const double denom = 1.0 - a * zz;
    if (denom <= 0.0) return false;
    q[k] = NormalCdf(z0 + zz / denom);
  }
  return true;
}
}  // namespace

ConfidenceInterval BootstrapCi(const IndexStatistic& statistic, int n, const std::vector<std::vector<int>>& resamples,
                               double level, CiMethod method) {
  if (n < 1) throw std::invalid_argument("BootstrapCi: n must be >= 1");
  if (!(level > 0.0 && level < 1.0)) throw std::invalid_argument("BootstrapCi: level outside (0, 1)");
  ConfidenceInterval ci;
  ci.level = level;
  std::vector<int> all(n);
  std::iota(all.begin(), all.end(), 0);
  ci.estimate = statistic(all);
  if (!std::isfinite(ci.estimate) || resamples.empty()) {
    ci.lo = ci.hi = kNaN;
    ci.method = "none";
    return ci;
  }
  std::vector<double> stats;
  stats.reserve(resamples.size());
  for (const auto& idx : resamples) {
    const double s = statistic(idx);
    if (std::isfinite(s)) stats.push_back(s);
  }
  if (stats.size() * 2 < resamples.size()) {
    ci.lo = ci.hi = kNaN;
    ci.method = "none";
    return ci;
  }
  std::sort(stats.begin(), stats.end());
  const double alpha = 0.5 * (1.0 - level);
  double q[2];
  if (method == CiMethod::kPercentile || n < 2 || stats.front() == stats.back() ||
      !BcaLevels(statistic, n, stats, ci.estimate, alpha, q)) {
    ci.lo = Quantile(stats, alpha);
    ci.hi = Quantile(stats, 1.0 - alpha);
    ci.method = "percentile";
    return ci;
  }
  ci.lo = Quantile(stats, q[0]);
  ci.hi = Quantile(stats, q[1]);
  ci.method = "bca";
  return ci;
}

ConfidenceInterval MeanCi(const std::vector<double>& x, const BootstrapOptions& options) {
  if (x.empty()) throw std::invalid_argument("MeanCi: empty sample");
  const int n = static_cast<int>(x.size());
  return BootstrapCi([&](const std::vector<int>& idx) { return Mean(x, idx); }, n,
                     BootstrapIndices(n, options.resamples, options.seed), options.level, options.method);
}

ConfidenceInterval MeanDifferenceCi(const std::vector<double>& a, const std::vector<double>& b,
                                    const BootstrapOptions& options) {
  CheckSameSize(a, b, "MeanDifferenceCi");
  std::vector<double> d(a.size());
  for (size_t i = 0; i < a.size(); ++i) d[i] = a[i] - b[i];
  return MeanCi(d, options);
}

double ImprovementPercent(const std::vector<double>& err_method, const std::vector<double>& err_baseline) {
  CheckSameSize(err_method, err_baseline, "ImprovementPercent");
  const double sm = std::accumulate(err_method.begin(), err_method.end(), 0.0);
  const double sb = std::accumulate(err_baseline.begin(), err_baseline.end(), 0.0);
  if (!(sb > 0.0)) return kNaN;
  return 100.0 * (1.0 - sm / sb);
}

ConfidenceInterval ImprovementCi(const std::vector<double>& err_method, const std::vector<double>& err_baseline,
                                 const BootstrapOptions& options) {
  CheckSameSize(err_method, err_baseline, "ImprovementCi");
  const int n = static_cast<int>(err_method.size());
  auto statistic = [&](const std::vector<int>& idx) {
    double sm = 0.0, sb = 0.0;
    for (int i : idx) {
      sm += err_method[i];
      sb += err_baseline[i];
    }
    return sb > 0.0 ? 100.0 * (1.0 - sm / sb) : kNaN;
  };
  return BootstrapCi(statistic, n, BootstrapIndices(n, options.resamples, options.seed), options.level, options.method);
}

}  // namespace bacsim::results
