// bacsim run SCENARIO --out DIR [--tracks N] [--seed S] [--threads T] [--resume] [--shard K/N]
//            [--truth-cache DIR|off]
#include <iomanip>
#include <iostream>

#include "bacsim/experiments/results.h"
#include "bacsim/experiments/runner.h"
#include "commands.h"
#include "usage.h"
#include "programs.h"
#include "run_output.h"

namespace bacsim::cli {
namespace {

// The stages' share of the run's wall time (timings.json's explained_wall / total_wall).
void PrintExplained(const experiments::RunResult& r) {
  const auto get = [&](const char* k) { return r.timings_s.count(k) ? r.timings_s.at(k) : 0.0; };
  std::cout << "timings: the stages explain " << std::fixed << std::setprecision(1) << get("explained_wall")
            << " s of the run's " << get("total_wall") << " s wall time (" << 100.0 * get("explained_fraction")
            << " %" << (r.timings_s.count("report") ? ", report included" : "") << ")\n"
            << std::defaultfloat;
}

void PrintTimings(const experiments::RunResult& r) {
  std::cout << "timings [s]:";
  for (const auto& [k, v] : r.timings_s) std::cout << " " << k << "=" << std::setprecision(3) << v;
  std::cout << "\n";
  PrintExplained(r);
}

struct RunArgs {
  std::string scenario;
  std::string out;
  int tracks = -1;
  long long seed = -1;
  int threads = 0;
  bool resume = false;
  bool no_report = false;
  bool quiet = false;
  std::string shard;
  double wait_stage_a_s = experiments::kStageAWaitS;
  bool accept_suspect = false;
  std::string truth_cache;  // empty = DIR/truth
};

}  // namespace

void RegisterRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run a Monte Carlo experiment: stage A once, then tracks of stage B + open-loop BAC, "
             "BAC-2, AVE, single IMUs, oracle; writes CSV, summary.json, figures and report.html");
  cmd->add_option("scenario", args->scenario,
                  "scenario YAML file, or the name of a shipped one (paper, white, fast-systematic, ...)")
      ->required()
      ->check(ScenarioName());
  cmd->add_option("--out", args->out, "output folder (created; refused if it holds a different run)")->required();
  AddTracksOption(cmd, &args->tracks, "number of tracks (default: the scenario's protocol.tracks)");
  AddSeedOption(cmd, &args->seed);
  AddThreadsOption(cmd, &args->threads, "worker threads (default: all cores); results do not depend on it");
  AddAcceptSuspectFlag(cmd, &args->accept_suspect);
  cmd->add_flag("--resume", args->resume, "continue an interrupted run in --out without redoing finished tracks");
  AddTruthCacheOption(cmd, &args->truth_cache,
                      "where the tracks' simulated truth (poses, true rates, camera references; ~70 MB for "
                      "`paper`) is cached, or 'off' to simulate in memory and write none; the numbers are the "
                      "same either way, and --resume works with any setting (default: DIR/truth in --out)");
  cmd->add_option("--shard", args->shard,
                  "K/N: run shard K of N (1 <= K <= N) of the tracks into the shared --out folder (tracks k with "
                  "k mod N = K-1); stage A runs once for all shards; `bacsim summarize DIR` merges them")
      ->type_name("K/N");
  cmd->add_option("--wait-stage-a", args->wait_stage_a_s,
                  "seconds a shard waits for stage A computed by another process")
      ->capture_default_str()
      ->check(Number(0.0, experiments::limits::kMaxStageAWaitS, true, "seconds; a week at most"));
  cmd->add_flag("--no-report", args->no_report, "skip the figures and the HTML/Markdown report");
  cmd->add_flag("--quiet", args->quiet, "no progress display");
  cmd->callback([args] {
    experiments::Scenario config = experiments::LoadScenario(experiments::FindScenarioFile(args->scenario));
    if (args->tracks > 0) config.protocol.tracks = args->tracks;
    if (args->seed >= 0) config.seed = static_cast<uint64_t>(args->seed);
    experiments::RunOptions opt;
    opt.out_dir = args->out;
    opt.threads = args->threads;
    opt.resume = args->resume;
    opt.progress = !args->quiet;
    if (!args->shard.empty()) opt.shard = experiments::ParseShard(args->shard, "--shard");
    opt.stage_a_wait_s = args->wait_stage_a_s;
    opt.interrupt = CatchInterrupts();
    opt.accept_suspect = args->accept_suspect;
    opt.truth_cache = args->truth_cache;
    auto r = experiments::RunExperiment(config, opt);
    const std::string part = !opt.shard.given ? "" : " (shard " + opt.shard.Label() + ")";
    if (r.interrupted) {
      std::cerr << "bacsim: interrupted" << part << ": the finished tracks are saved in " << args->out
                << "; rerun with --resume" << (!opt.shard.given ? "" : " or the same --shard") << " to finish\n";
      SetExitCode(130);
      return;
    }
    std::cout << "scenario " << config.name << ", seed " << config.seed << part << ": " << r.tracks_run
              << " tracks run, " << r.tracks_resumed << " resumed, " << r.tracks_busy
              << " left to another process, " << r.tracks_excluded << " excluded\n";
    PrintTimings(r);
    if (!r.summarized) {
      if (r.tracks_busy > 0)
        std::cerr << "bacsim: " << r.tracks_busy << " tracks are being run by another process in " << args->out
                  << "; the process that finishes the last track writes summary.json (if it stops first: bacsim run "
                  << "--resume with --out " << args->out << ")\n";
      else
        std::cout << "shard done; once every shard is: bacsim summarize " << args->out << "\n";
      return;
    }
    PrintHeadline(r.summary);
    if (!args->no_report) {
      const ReportTime t = DrawReport("make_report.py", args->out);  // it prints the report's path
      experiments::AddReportTime(&r, t.wall_s, t.cpu_s);
      PrintExplained(r);
    }
    ExitIfWithheld(!r.summary.verdict_withheld.empty(), args->accept_suspect);
  });
}

}  // namespace bacsim::cli
