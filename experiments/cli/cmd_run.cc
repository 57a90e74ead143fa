// bacsim run SCENARIO --out DIR [--tracks N] [--seed S] [--threads T] [--resume] [--shard K/N]
//            [--truth-cache DIR|off] [--until-verdict [--look-every K] [--max-tracks N] [--spending S]]
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "bacsim/results/results.h"
#include "bacsim/runner/runner.h"
#include "bacsim/results/sequential.h"
#include "commands.h"
#include "usage.h"
#include "programs.h"
#include "run_output.h"

namespace bacsim::cli {
namespace {

// The stages' share of the run's wall time (timings.json's explained_wall / total_wall).
void PrintExplained(const runner::RunResult& r) {
  const auto get = [&](const char* k) { return r.timings_s.count(k) ? r.timings_s.at(k) : 0.0; };
  std::cout << "timings: the stages explain " << std::fixed << std::setprecision(1) << get("explained_wall")
            << " s of the run's " << get("total_wall") << " s wall time (" << 100.0 * get("explained_fraction") << " %"
            << (r.timings_s.count("report") ? ", report included" : "") << ")\n"
            << std::defaultfloat;
}

void PrintTimings(const runner::RunResult& r) {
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
  double wait_stage_a_s = results::kStageAWaitS;
  bool accept_suspect = false;
  std::string truth_cache;  // empty = DIR/truth
  bool until_verdict = false;
  int look_every = results::kDefaultLookEvery;
  int max_tracks = -1;  // -1 = --tracks, else the scenario's protocol.tracks
  results::Spending spending = results::SequentialPlan{}.spending;
};

// `run --until-verdict`: looks of look_every tracks until the method reaches a verdict or the last
// look (sequential.h); each look runs the missing tracks below it, then summarises them.
void RunUntilVerdict(scenario::Scenario config, runner::RunOptions opt, const RunArgs& args) {
  results::SequentialPlan plan;
  plan.look_every = args.look_every;
  plan.max_tracks = args.max_tracks > 0 ? args.max_tracks : config.protocol.tracks;
  plan.spending = args.spending;
  config.protocol.tracks = plan.max_tracks;  // the run's identity: that of the run of max tracks
  results::SequentialState st = results::OpenSequential(args.out, plan);
  const std::string part = !opt.shard.given ? "" : " (shard " + opt.shard.Label() + ")";
  const std::string state_file = (std::filesystem::path(args.out) / "sequential.json").string();
  for (int round = 0;; ++round) {
    if (st.stopped) {
      if (opt.shard.given) {
        std::cout << "sequential run in " << args.out << " stopped (" << st.stop_reason << "): nothing to run" << part
                  << "\n";
        return;
      }
      const auto s = results::TakeLook(args.out, &st);  // the last look again: the same summary
      PrintLook(st);
      PrintHeadline(s.summary);
      if (!args.no_report) DrawReport("make_report.py", args.out);
      ExitIfWithheld(!s.summary.verdict_withheld.empty(), args.accept_suspect);
      return;
    }
    const int n = st.NextLookTracks();
    opt.track_limit = n;
    opt.resume = args.resume || round > 0;
    const auto r = runner::RunExperiment(config, opt);
    if (!std::filesystem::exists(state_file)) results::WriteSequentialState(args.out, st);
    if (r.interrupted) {
      std::cerr << "bacsim: interrupted" << part << ": the finished tracks are saved in " << args.out
                << "; rerun with --resume" << (!opt.shard.given ? "" : " or the same --shard")
                << " and the same options to continue from look " << st.looks.size() + 1 << "\n";
      SetExitCode(130);
      return;
    }
    std::cout << "scenario " << config.name << ", seed " << config.seed << part << ", look " << st.looks.size() + 1
              << " (tracks 0.." << n - 1 << "): " << r.tracks_run << " tracks run, " << r.tracks_resumed << " resumed, "
              << r.tracks_busy << " left to another process, " << r.tracks_excluded << " excluded\n";
    if (opt.shard.given) {
      std::cout << "shard done for look " << st.looks.size() + 1 << "; once every shard is: bacsim summarize "
                << args.out << " (takes the look; then rerun the shards for the next one, if any)\n";
      return;
    }
    if (r.tracks_busy > 0) {
      std::cerr << "bacsim: " << r.tracks_busy << " tracks of look " << st.looks.size() + 1
                << " are being run by another process in " << args.out << "; once they are done: bacsim summarize "
                << args.out << " (or rerun with --resume)\n";
      return;
    }
    const auto s = results::TakeLook(args.out, &st);
    PrintLook(st);
    if (st.stopped) {
      PrintHeadline(s.summary);
      if (!args.no_report) DrawReport("make_report.py", args.out);
      ExitIfWithheld(!s.summary.verdict_withheld.empty(), args.accept_suspect);
      return;
    }
  }
}

runner::RunOptions RunOptionsOf(const RunArgs& args) {
  runner::RunOptions opt;
  SetRunControls(args, &opt);
  return opt;
}

// run's callback: the scenario's tracks (or --until-verdict's looks), their summary and report.
void RunScenario(const RunArgs& args) {
  scenario::Scenario config = scenario::LoadScenario(scenario::FindScenarioFile(args.scenario));
  if (args.tracks > 0) config.protocol.tracks = args.tracks;
  if (args.seed >= 0) config.seed = static_cast<uint64_t>(args.seed);
  const runner::RunOptions opt = RunOptionsOf(args);
  if (args.until_verdict) {
    RunUntilVerdict(config, opt, args);
    return;
  }
  if (std::filesystem::exists(std::filesystem::path(args.out) / "sequential.json"))
    throw CLI::ValidationError("--until-verdict",
                               args.out +
                                   " holds a sequential run (sequential.json): continue it "
                                   "with --until-verdict --resume and its options, or choose another --out");
  auto r = runner::RunExperiment(config, opt);
  const std::string part = !opt.shard.given ? "" : " (shard " + opt.shard.Label() + ")";
  if (r.interrupted) {
    std::cerr << "bacsim: interrupted" << part << ": the finished tracks are saved in " << args.out
              << "; rerun with --resume" << (!opt.shard.given ? "" : " or the same --shard") << " to finish\n";
    SetExitCode(130);
    return;
  }
  std::cout << "scenario " << config.name << ", seed " << config.seed << part << ": " << r.tracks_run << " tracks run, "
            << r.tracks_resumed << " resumed, " << r.tracks_busy << " left to another process, " << r.tracks_excluded
            << " excluded\n";
  PrintTimings(r);
  if (!r.summarized) {
    if (r.tracks_busy > 0)
      std::cerr << "bacsim: " << r.tracks_busy << " tracks are being run by another process in " << args.out
                << "; the process that finishes the last track writes summary.json (if it stops first: bacsim run "
                << "--resume with --out " << args.out << ")\n";
    else
      std::cout << "shard done; once every shard is: bacsim summarize " << args.out << "\n";
    return;
  }
  PrintHeadline(r.summary);
  if (!args.no_report) {
    const ReportTime t = DrawReport("make_report.py", args.out);  // it prints the report's path
    runner::AddReportTime(&r, t.wall_s, t.cpu_s);
    PrintExplained(r);
  }
  ExitIfWithheld(!r.summary.verdict_withheld.empty(), args.accept_suspect);
}

}  // namespace

void RegisterRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd =
      app.add_subcommand("run",
                         "Run a Monte Carlo experiment: stage A once, then tracks of stage B + open-loop BAC, "
                         "BAC-2, AVE, single IMUs, oracle; writes CSV, summary.json, figures and report.html");
  cmd->add_option("scenario", args->scenario,
                  "scenario YAML file, or the name of a shipped one (paper, white, fast-systematic, ...)")
      ->required()
      ->check(ScenarioName());
  cmd->add_option("--out", args->out, "output folder (created; refused if it holds a different run)")->required();
  CLI::Option* tracks_opt =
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
      ->check(Number(0.0, scenario::limits::kMaxStageAWaitS, true, "seconds; a week at most"));
  cmd->add_flag("--no-report", args->no_report, "skip the figures and the HTML/Markdown report");
  cmd->add_flag("--quiet", args->quiet, "no progress display");
  CLI::Option* until = cmd->add_flag(
      "--until-verdict", args->until_verdict,
      "sequential testing: run the tracks in groups of --look-every and stop at the first look where BAC's "
      "per-horizon tests against AVE reach a verdict, the overall false-verdict rate kept at 0.05 by alpha "
      "spending (Lan & DeMets 1983) with Bonferroni over the looks; sequential.json records the looks; "
      "--resume continues from the last look, shards run a look's tracks and `bacsim summarize` takes it");
  cmd->add_option("--look-every", args->look_every, "tracks per look of --until-verdict")
      ->capture_default_str()
      ->check(WholeNumber(1, scenario::limits::kMaxTracks, "tracks"))
      ->needs(until);
  cmd->add_option("--max-tracks", args->max_tracks,
                  "the most tracks --until-verdict runs, its last look (default: --tracks, else the scenario's "
                  "protocol.tracks); the tracks are those of a run of this many")
      ->check(WholeNumber(1, scenario::limits::kMaxTracks, "tracks"))
      ->needs(until)
      ->excludes(tracks_opt);
  AddChoiceOption(cmd, "--spending", &args->spending, results::kAllSpendings,
                  "the alpha-spending function of --until-verdict")
      ->needs(until);
  cmd->callback([args] { RunScenario(*args); });
}

namespace {
const bool kRegistered = RegisterSubcommand(10, RegisterRunCommand);
}  // namespace

}  // namespace bacsim::cli
