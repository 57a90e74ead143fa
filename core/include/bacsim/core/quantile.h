// The one median and quantile. Two medians, because two rooms need two: the mean of the two middle
// values of an even count (Median, the statistics of a run), and the upper of the two (UpperMedian,
// the recording reader's stamp spacing, the board pose's outlier limit, the benchmarks), which
// needs no sort and is always one of the values.
#pragma once

#include <vector>

namespace bacsim::core {

// Sample quantile with linear interpolation between order statistics (Hyndman-Fan type 7);
// an empty sample or q outside [0, 1] is std::invalid_argument.
double Quantile(std::vector<double> x, double q);
// Quantile(x, 0.5): for an even count the mean of the two middle values.
double Median(std::vector<double> x);
// The value of rank n/2 (0-based) in sorted order: for an even count the upper of the two middle
// values. NaN for an empty sample.
double UpperMedian(std::vector<double> x);

}  // namespace bacsim::core
