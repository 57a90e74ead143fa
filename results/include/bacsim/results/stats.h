// Statistics for paired Monte Carlo comparisons of orientation estimators: the Wilcoxon
// signed-rank test, bootstrap confidence intervals (percentile and BCa) and the Holm-Bonferroni
// correction. Standard library only; deterministic for a given seed on every platform (the
// resampling draws its own unbiased integers from std::mt19937_64 instead of relying on the
// implementation-defined std::uniform_int_distribution).
#pragma once

#include <cstdint>
#include <functional>
#include <string>
#include <vector>

namespace bacsim::results {

// Standard normal CDF Phi(z) and its inverse (|error| < 1e-14 relative for p in [1e-300, 1 - 1e-16]).
double NormalCdf(double z);
double NormalQuantile(double p);

// Wilcoxon signed-rank test of paired differences d_i (e.g. err_method - err_baseline).
// Zero differences (|d| <= zero_tol) are dropped before ranking (Wilcoxon's convention), ties in
// |d| get average ranks. Without ties and zeros and with n <= kWilcoxonExactMaxN the p-values come
// from the exact null distribution of W+ (all 2^n sign patterns, by dynamic programming over rank
// sums), the limit SciPy's wilcoxon uses by default; otherwise from the normal approximation with
// tie-corrected variance and continuity correction. (SciPy's default also takes the untied exact
// distribution when there are ties, which is then not the null distribution; here ties go to the
// normal approximation. tests/results/check_stats_scipy.py compares both with SciPy.)
inline constexpr int kWilcoxonExactMaxN = 50;

struct WilcoxonResult {
  double w_plus = 0.0;       // sum of the ranks of positive differences
  double w_minus = 0.0;      // sum of the ranks of negative differences
  int n = 0;                 // differences used (non-zero)
  int n_zero = 0;            // zero differences dropped
  bool exact = false;        // p-values from the exact distribution
  bool ties = false;         // some |d| were tied (average ranks used)
  double z = 0.0;            // normal-approximation z of W+ (continuity corrected; 0 when n = 0)
  double p_two_sided = 1.0;  // H1: the differences are not centred on zero
  double p_less = 1.0;       // H1: differences tend to be negative (method error smaller)
  double p_greater = 1.0;    // H1: differences tend to be positive
};

WilcoxonResult WilcoxonSignedRank(const std::vector<double>& d, double zero_tol = 0.0);

// Holm-Bonferroni step-down adjusted p-values, in the input order: with p sorted ascending,
// p_adj(j) = max_{k <= j} min(1, (m - k + 1) p(k)). Rejecting where p_adj < alpha controls the
// family-wise error rate at alpha. Throws on p outside [0, 1] or NaN.
std::vector<double> HolmAdjust(const std::vector<double>& p);

// Bootstrap confidence intervals over n paired items (tracks).
enum class CiMethod { kPercentile, kBca };

struct BootstrapOptions {
  int resamples = 2000;  // B
  uint64_t seed = 1;     // std::mt19937_64 seed of the resampling
  double level = 0.95;   // two-sided coverage
  CiMethod method = CiMethod::kBca;
};

struct ConfidenceInterval {
  double estimate = 0.0;  // the statistic on the full sample
  double lo = 0.0;
  double hi = 0.0;
  double level = 0.95;
  std::string method;  // "bca", "percentile" (also when BCa was degenerate), "none"
};

// B resamples of n indices drawn uniformly with replacement from std::mt19937_64(seed).
std::vector<std::vector<int>> BootstrapIndices(int n, int resamples, uint64_t seed);
// B resamples of `size` indices drawn uniformly with replacement from 0..population-1 (BootstrapIndices
// is the case size = population: the same draws).
std::vector<std::vector<int>> ResampleIndices(int population, int size, int resamples, uint64_t seed);

// The interval of `statistic` (evaluated on index sets into the n items) over the given
// resamples. BCa uses the jackknife over the n items for the acceleration; when BCa is
// degenerate (all resamples on one side of the estimate) the percentile interval is returned and
// `method` says so. A non-finite estimate gives a NaN interval with method "none".
using IndexStatistic = std::function<double(const std::vector<int>& idx)>;
ConfidenceInterval BootstrapCi(const IndexStatistic& statistic, int n, const std::vector<std::vector<int>>& resamples,
                               double level, CiMethod method);

// The mean of x.
ConfidenceInterval MeanCi(const std::vector<double>& x, const BootstrapOptions& options);
// The mean paired difference mean(a_i - b_i).
ConfidenceInterval MeanDifferenceCi(const std::vector<double>& a, const std::vector<double>& b,
                                    const BootstrapOptions& options);
// The paper's Fig.-3 improvement in percent, 100 (1 - mean(err_method) / mean(err_baseline)),
// resampling the pairs (tracks) together.
double ImprovementPercent(const std::vector<double>& err_method, const std::vector<double>& err_baseline);
ConfidenceInterval ImprovementCi(const std::vector<double>& err_method, const std::vector<double>& err_baseline,
                                 const BootstrapOptions& options);

}  // namespace bacsim::results
