// bacsim summarize DIR [--allow-missing] [--no-report]: the summary, figures and report of a run
// folder (or a sweep folder) from the tracks it holds, e.g. after the shards of a Slurm array.
// Both need bacsim::results only (summarize.h, sweep_grid.h), so it builds without the simulator.
#include <iostream>
#include <memory>
#include <stdexcept>

#include "bacsim/results/run_folder.h"
#include "bacsim/results/sequential.h"
#include "bacsim/results/summarize.h"
#include "bacsim/results/sweep_grid.h"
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
  CLI::App* cmd =
      app.add_subcommand("summarize",
                         "Summarise a run folder (or a sweep folder) from the tracks it holds, e.g. after the shards "
                         "of `run --shard K/N`: tracks.csv, summary.json (byte-identical to a single-process run), "
                         "figures and report.html");
  cmd->add_option("dir", args->dir, "run folder (holding run.json) or sweep folder (holding sweep.id)")->required();
  cmd->add_flag("--allow-missing", args->allow_missing,
                "summarise the finished tracks even when some are missing (they are listed in summary.json)");
  cmd->add_flag("--no-report", args->no_report, "skip the figures and the HTML/Markdown report");
  cmd->add_option("--threads", args->threads, "threads summarising a sweep's points (default: all cores)")
      ->check(WholeNumber(0, scenario::limits::kMaxThreads, "threads; 0 = all cores"));
  cmd->callback([args] {
    if (results::IsSweepFolder(args->dir)) {
      const auto r = results::SummarizeSweep(args->dir, args->allow_missing, args->threads);
      std::cout << r.points.size() << " points summarised\ntable: " << r.csv_path << "\n";
      std::string withheld;
      for (size_t i = 0; i < r.points.size(); ++i)
        if (!r.failures[i].empty()) withheld += "\n  " + r.points[i].name + ": " + r.failures[i];
      if (!withheld.empty()) std::cerr << "bacsim summarize: points withheld (no result):" << withheld << "\n";
      if (!args->no_report) {
        DrawReport("make_sweep_report.py", args->dir);
        std::cout << "report: " << args->dir << "/sweep.html\n";
      }
      return;
    }
    if (auto st = results::ReadSequentialState(args->dir)) {
      // A sequential run (`run --until-verdict`): its next look (or its last one again, when stopped).
      if (args->allow_missing)
        throw CLI::ValidationError("--allow-missing", "a look of the sequential run in " + args->dir +
                                                          " needs all its tracks; leave --allow-missing out");
      const auto r = results::TakeLook(args->dir, &*st);
      PrintLook(*st);
      if (!st->stopped)
        std::cout << "next look: rerun the shards (or `bacsim run ... --until-verdict --resume`) with the same options "
                     "for tracks up to "
                  << st->NextLookTracks() << ", then bacsim summarize " << args->dir << "\n";
      PrintHeadline(r.summary);
      if (!args->no_report) DrawReport("make_report.py", args->dir);
      return;
    }
    results::SummarizeOptions opt;
    opt.allow_missing = args->allow_missing;
    const auto r = results::SummarizeRun(args->dir, opt);
    if (!r.missing.empty())
      std::cerr << "bacsim summarize: " << r.missing.size() << " of " << r.tracks_total
                << " tracks missing, summarised without them: " << results::TrackList(r.missing) << "\n";
    PrintHeadline(r.summary);
    if (!args->no_report) {
      DrawReport("make_report.py", args->dir);  // it prints the report's path
    }
  });
}

namespace {
const bool kRegistered = RegisterSubcommand(30, RegisterSummarizeCommand);
}  // namespace

}  // namespace bacsim::cli
