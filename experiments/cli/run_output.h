// What `run` and `summarize` print of a summary, and the run controls `run` and `sweep` share.
#pragma once

#include "bacsim/results/results.h"
#include "bacsim/results/sequential.h"
#include "bacsim/results/run_folder.h"
#include "programs.h"

namespace bacsim::cli {

// Tracks included/excluded and each tested method's improvement over the baseline at the report
// horizons (mean, 95% CI, Holm-adjusted Wilcoxon p), with its verdict.
void PrintHeadline(const results::ExperimentSummary& s);

// The last look of a sequential run: "look k of at most L: n tracks, alpha ... : verdict | going on",
// and where it stopped.
void PrintLook(const results::SequentialState& st);

// The controls of a run folder that `run` and `sweep` take alike (--out, --threads, --resume,
// --quiet, --shard, --wait-stage-a, --accept-suspect, --truth-cache) into runner::RunOptions or
// runner::SweepOptions, which name them the same.
template <class Args, class Options>
void SetRunControls(const Args& args, Options* opt) {
  opt->out_dir = args.out;
  opt->threads = args.threads;
  opt->resume = args.resume;
  opt->progress = !args.quiet;
  if (!args.shard.empty()) opt->shard = results::ParseShard(args.shard, "--shard");
  opt->stage_a_wait_s = args.wait_stage_a_s;
  opt->interrupt = CatchInterrupts();
  opt->accept_suspect = args.accept_suspect;
  opt->truth_cache = args.truth_cache;
}

}  // namespace bacsim::cli
