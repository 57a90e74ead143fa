#include "bacsim/core/quantile.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <stdexcept>

namespace bacsim::core {

double Quantile(std::vector<double> x, double q) {
  if (x.empty()) throw std::invalid_argument("Quantile: empty sample");
  if (!(q >= 0.0 && q <= 1.0)) throw std::invalid_argument("Quantile: q outside [0, 1]");
  std::sort(x.begin(), x.end());
  const double h = (x.size() - 1) * q;
  const size_t lo = static_cast<size_t>(std::floor(h));
  const size_t hi = std::min(lo + 1, x.size() - 1);
  return x[lo] + (h - lo) * (x[hi] - x[lo]);
}

double Median(std::vector<double> x) { return Quantile(std::move(x), 0.5); }

double UpperMedian(std::vector<double> x) {
  if (x.empty()) return std::numeric_limits<double>::quiet_NaN();
  std::nth_element(x.begin(), x.begin() + x.size() / 2, x.end());
  return x[x.size() / 2];
}

}  // namespace bacsim::core
