// Summarising a run folder: the per-track files merged (tracks.csv, axis_choice.csv,
// exclusions), the statistics and summary.json, from what the folder holds alone (run.json,
// stage_a.json, the finished tracks). A single-process run and `bacsim summarize` over the
// folders of its shards call this same function, so their summary.json are byte-identical.
#pragma once

#include <string>
#include <vector>

#include "bacsim/results/results.h"

namespace bacsim::results {

struct SummarizeOptions {
  // Summarise the finished tracks even when some are missing (named in summary.json); otherwise
  // missing tracks are an error.
  bool allow_missing = false;
  // Summarise tracks 0..track_limit-1 only (0 = all): a look of a sequential run (sequential.h);
  // missing tracks are then those below the limit.
  int track_limit = 0;
  double alpha = kDefaultAlpha;  // the level of the tests (a sequential look's share of alpha)
  SequentialInfo sequential;     // a sequential look (SummaryOptions::sequential)
};

struct SummarizeResult {
  ExperimentSummary summary;
  int tracks_total = 0;
  int tracks_excluded = 0;
  std::vector<int> missing;  // tracks not finished (only when allow_missing)
};

// Throws std::invalid_argument naming the folder when it holds no run, stage A is not done, or
// tracks are missing (listing them) without allow_missing.
SummarizeResult SummarizeRun(const std::string& dir, const SummarizeOptions& options = {});

// "track_0001, track_0003, ... (N more)": a list of tracks for messages.
std::string TrackList(const std::vector<int>& tracks);

}  // namespace bacsim::results
