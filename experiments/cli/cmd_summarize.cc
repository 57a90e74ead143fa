// bacsim summarize DIR [--allow-missing] [--no-report]: the summary, figures and report of a run
// folder (or a sweep folder) from the tracks it holds, e.g. after the shards of a Slurm array.
// Run folders need bacsim::results only; sweep folders rebuild their grid with the runner's sweep
// code (sweep.h), which comes with the simulator (BACSIM_HAVE_CMD_SWEEP).
#include <iostream>
#include <memory>
#include <stdexcept>

#include "bacsim/experiments/run_folder.h"
#include "bacsim/experiments/summarize.h"
#ifdef BACSIM_HAVE_CMD_SWEEP
#include "bacsim/experiments/sweep.h"
#endif
#include "commands.h"
#include "programs.h"
#include "run_output.h"

namespace bacsim::cli {
namespace {
struct SummarizeArgs {
  std::string dir;
  bool allow_missing = false;
  bool no_report = false;
  int threads = 0;
};
}  // namespace

void RegisterSummarizeCommand(CLI::App& app) {
  auto args = std::make_shared<SummarizeArgs>();
#ifdef BACSIM_HAVE_CMD_SWEEP
  const std::string what = "a run folder (or a sweep folder)";
  const std::string dir_help = "run folder (holding run.json) or sweep folder (holding sweep.id)";
#else
  const std::string what = "a run folder (a sweep folder needs the simulator build)";
  const std::string dir_help = "run folder (holding run.json)";
#endif
  CLI::App* cmd = app.add_subcommand(
      "summarize", "Summarise " + what + " from the tracks it holds, e.g. after the shards "
                   "of `run --shard K/N`: tracks.csv, summary.json (byte-identical to a single-process run), "
                   "figures and report.html");
  cmd->add_option("dir", args->dir, dir_help)->required();
  cmd->add_flag("--allow-missing", args->allow_missing,
                "summarise the finished tracks even when some are missing (they are listed in summary.json)");
  cmd->add_flag("--no-report", args->no_report, "skip the figures and the HTML/Markdown report");
#ifdef BACSIM_HAVE_CMD_SWEEP
  cmd->add_option("--threads", args->threads, "threads summarising a sweep's points (default: all cores)")
      ->check(CLI::NonNegativeNumber);
#endif
  cmd->callback([args] {
#ifndef BACSIM_HAVE_CMD_SWEEP
    if (experiments::IsSweepFolder(args->dir))
      throw std::invalid_argument(args->dir + " is a sweep folder (sweep.id): summarising one needs the bacsim built "
                                  "with the simulator (BACSIM_WITH_SIM=ON); this one summarises run folders only");
#else
    if (experiments::IsSweepFolder(args->dir)) {
      const auto r = experiments::SummarizeSweep(args->dir, args->allow_missing, args->threads);
      std::cout << r.points.size() << " points summarised\ntable: " << r.csv_path << "\n";
      if (!args->no_report) {
        DrawReport("make_sweep_report.py", args->dir);
        std::cout << "report: " << args->dir << "/sweep.html\n";
      }
      return;
    }
#endif
    experiments::SummarizeOptions opt;
    opt.allow_missing = args->allow_missing;
    const auto r = experiments::SummarizeRun(args->dir, opt);
    if (!r.missing.empty())
      std::cerr << "bacsim summarize: " << r.missing.size() << " of " << r.tracks_total
                << " tracks missing, summarised without them: " << experiments::TrackList(r.missing) << "\n";
    PrintHeadline(r.summary);
    if (!args->no_report) {
      DrawReport("make_report.py", args->dir);
      std::cout << "report: " << args->dir << "/report.html\n";
    }
  });
}

}  // namespace bacsim::cli
