// What `run` and `summarize` print of a summary.
#pragma once

#include "bacsim/results/results.h"
#include "bacsim/results/sequential.h"

namespace bacsim::cli {

// Tracks included/excluded and each tested method's improvement over the baseline at the report
// horizons (mean, 95% CI, Holm-adjusted Wilcoxon p), with its verdict.
void PrintHeadline(const results::ExperimentSummary& s);

// The last look of a sequential run: "look k of at most L: n tracks, alpha ... : verdict | going on",
// and where it stopped.
void PrintLook(const results::SequentialState& st);

}  // namespace bacsim::cli
