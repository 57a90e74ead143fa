// bacsim sweep SCENARIO --out DIR --set KEY=V1,V2,... [--set KEY2=...] [--tracks N] [--seed S]
//              [--threads T] [--resume] [--truth-cache DIR|off] [--quiet]
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "bacsim/runner/sweep.h"
#include "commands.h"
#include "run_output.h"
#include "usage.h"
#include "programs.h"

namespace bacsim::cli {
namespace {

struct SweepArgs {
  std::string scenario;
  std::string out;
  std::vector<std::string> sets;
  int tracks = -1;
  long long seed = -1;
  int threads = 0;
  bool resume = false;
  bool point_reports = false;
  bool no_report = false;
  bool quiet = false;
  std::string shard;
  double wait_stage_a_s = results::kStageAWaitS;
  bool accept_suspect = false;
  std::string truth_cache;  // empty = DIR/truth
};

// BAC's improvement over AVE at 1 s per point: the line a person reads first.
void PrintTable(const runner::SweepResult& r) {
  std::cout << "BAC vs AVE at 1 s per point: improvement [%] (95% CI), verdict\n";
  for (size_t i = 0; i < r.results.size(); ++i) {
    const auto& s = r.results[i].run.summary;
    std::cout << "  " << r.points[i].name << ":";
    if (!r.results[i].failure.empty()) {
      std::cout << " withheld: the point failed (" << r.results[i].failure << ")\n";
      continue;
    }
    const auto* bac = s.Find("bac");
    bool found = false;
    if (bac)
      for (const auto& h : bac->horizons)
        if (std::abs(h.horizon_s - 1.0) < 1e-9) {
          std::cout << std::fixed << std::setprecision(1) << std::showpos << " " << h.improvement_pct << " ["
                    << h.improvement_ci.lo << ", " << h.improvement_ci.hi << "]" << std::noshowpos << ", " << h.verdict;
          found = true;
        }
    if (!found) std::cout << " (no 1 s horizon)";
    std::cout << std::fixed << std::setprecision(1) << "  (" << r.results[i].time_s << " s)\n";
  }
}
runner::SweepOptions SweepOptionsOf(const SweepArgs& args) {
  runner::SweepOptions opt;
  SetRunControls(args, &opt);
  opt.tracks = args.tracks;
  opt.seed = args.seed;
  return opt;
}

// sweep's callback: every point's run, the sweep's tables and report; exit 3 for a withheld
// verdict or a failed point.
void RunSweepPoints(const SweepArgs& args) {
  std::vector<results::SweepAxis> axes;
  for (const auto& s : args.sets) axes.push_back(results::ParseSweepAxis(s));
  const runner::SweepOptions opt = SweepOptionsOf(args);
  const auto r = runner::RunSweep(scenario::FindScenarioFile(args.scenario), axes, opt);
  if (r.interrupted) {
    std::cerr << "bacsim: interrupted: " << r.results.size() << " of " << r.points.size()
              << " points finished, the tracks run so far are saved in " << args.out
              << "; rerun with --resume to finish\n";
    SetExitCode(130);
    return;
  }
  if (!r.summarized) {
    std::cout << r.points.size() << " points, shard " << opt.shard.Label()
              << " done; once every shard is: bacsim summarize " << args.out << "\n";
    return;
  }
  std::cout << r.points.size() << " points\n";
  PrintTable(r);
  std::cout << "table: " << r.csv_path << "\n";
  if (args.point_reports)
    for (size_t i = 0; i < r.points.size(); ++i)
      if (r.results[i].failure.empty())
        DrawReport("make_report.py", (std::filesystem::path(args.out) / "points" / r.points[i].name).string());
  if (!args.no_report) {
    DrawReport("make_sweep_report.py", args.out);
    std::cout << "report: " << args.out << "/sweep.html\n";
  }
  bool withheld = false;
  std::string failed;
  for (size_t i = 0; i < r.results.size(); ++i) {
    withheld |= !r.results[i].run.summary.verdict_withheld.empty();
    if (!r.results[i].failure.empty()) failed += "\n  " + r.points[i].name + ": " + r.results[i].failure;
  }
  ExitIfWithheld(withheld, args.accept_suspect);
  if (!failed.empty()) {
    // Failed points have no result at all: exit 3 even with --accept-suspect.
    std::cerr << "bacsim sweep: points failed and withheld (the others are in the tables):" << failed << "\n";
    SetExitCode(results::kExitSuspect);
  }
}

}  // namespace

void RegisterSweepCommand(CLI::App& app) {
  auto args = std::make_shared<SweepArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sweep",
      "Run one experiment per point of a grid of scenario values (the cartesian product of the --set "
      "lists); writes sweep.csv, sweep.json, fig_sweep.png/.svg and sweep.md/.html: where BAC wins");
  cmd->add_option("scenario", args->scenario, "scenario YAML file, or the name of a shipped one (paper, white, ...)")
      ->required()
      ->check(ScenarioName());
  cmd->add_option("--out", args->out, "output folder (one run folder per point under points/)")->required();
  cmd->add_option("--set", args->sets,
                  "KEY=V1,V2,...: a dotted scenario key (protocol.bac_window, camera.synthetic_noise_deg, ...) "
                  "or systematic_scale (factor on every IMU's drift, regime and schedule magnitudes); repeatable")
      ->required()
      ->allow_extra_args(false);
  AddTracksOption(cmd, &args->tracks, "tracks per point (default: the scenario's protocol.tracks)");
  AddSeedOption(cmd, &args->seed);
  AddThreadsOption(cmd, &args->threads, "worker threads per point (default: all cores); results do not depend on it");
  AddAcceptSuspectFlag(cmd, &args->accept_suspect);
  cmd->add_flag("--resume", args->resume, "continue an interrupted sweep in --out, keeping finished points and tracks");
  AddTruthCacheOption(cmd, &args->truth_cache,
                      "where the tracks' simulated truth is cached for every point (the first point simulates "
                      "it, the others read it), or 'off' to write none: every point then simulates and renders "
                      "its tracks again (about points x one run); the same numbers either way (default: "
                      "DIR/truth in --out)");
  cmd->add_option("--shard", args->shard,
                  "K/N: run shard K of N (1 <= K <= N) of every point's tracks into the shared --out folder "
                  "(points x shards); `bacsim summarize DIR` merges them")
      ->type_name("K/N");
  cmd->add_option("--wait-stage-a", args->wait_stage_a_s,
                  "seconds a shard waits for a point's stage A computed by another process")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxStageAWaitS, true, "seconds; a week at most"));
  cmd->add_flag("--point-reports", args->point_reports, "also draw each point's own figures and report.html");
  cmd->add_flag("--no-report", args->no_report, "skip fig_sweep.* and sweep.md/.html");
  cmd->add_flag("--quiet", args->quiet, "no progress display");
  cmd->callback([args] { RunSweepPoints(*args); });
}

namespace {
const bool kRegistered = RegisterSubcommand(20, RegisterSweepCommand);
}  // namespace

}  // namespace bacsim::cli
