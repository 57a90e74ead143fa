// What `run` and `summarize` print of a summary.
#pragma once

#include "bacsim/experiments/results.h"

namespace bacsim::cli {

// Tracks included/excluded and each tested method's improvement over the baseline at the report
// horizons (mean, 95% CI, Holm-adjusted Wilcoxon p), with its verdict.
void PrintHeadline(const experiments::ExperimentSummary& s);

}  // namespace bacsim::cli
