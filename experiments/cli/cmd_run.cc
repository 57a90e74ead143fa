// bacsim run SCENARIO --out DIR [--tracks N] [--seed S] [--threads T] [--resume]
#include <csignal>
#include <iomanip>
#include <iostream>

#include "bacsim/experiments/results.h"
#include "bacsim/experiments/runner.h"
#include "commands.h"

namespace bacsim::cli {
namespace {
std::atomic<bool> g_interrupt{false};
extern "C" void OnSigint(int) { g_interrupt.store(true); }

struct RunArgs {
  std::string scenario;
  std::string out;
  int tracks = -1;
  long long seed = -1;
  int threads = 0;
  bool resume = false;
  bool no_report = false;
  bool quiet = false;
  bool accept_suspect = false;
};

// The table a person reads first: improvement over AVE at the report horizons.
void PrintHeadline(const experiments::ExperimentSummary& s) {
  const auto& opt = s.options;
  std::cout << "tracks: " << s.tracks_included << " included, " << s.excluded.size() << " excluded\n";
  std::cout << "improvement over AVE [%] (mean, 95% CI; Holm-adjusted Wilcoxon p; verdict)\n";
  for (const auto& m : s.methods) {
    if (m.is_baseline) continue;
    std::cout << "  " << std::left << std::setw(7) << m.method << std::right;
    for (const auto& h : m.horizons) {
      bool report = false;
      for (double r : opt.report_horizons_s) report |= std::abs(r - h.horizon_s) < 1e-9;
      if (!report) continue;
      std::cout << std::fixed << std::setprecision(1) << "  " << h.horizon_s << " s: " << std::showpos
                << h.improvement_pct << " [" << h.improvement_ci.lo << ", " << h.improvement_ci.hi << "]"
                << std::noshowpos;
    }
    std::cout << "\n          " << m.headline << "\n";
  }
}
}  // namespace

void RegisterRunCommand(CLI::App& app) {
  auto args = std::make_shared<RunArgs>();
  CLI::App* cmd = app.add_subcommand(
      "run", "Run a Monte Carlo experiment: stage A once, then tracks of stage B + open-loop BAC, "
             "BAC-2, AVE, single IMUs, oracle; writes CSV, summary.json, figures and report.html");
  cmd->add_option("scenario", args->scenario,
                  "scenario YAML file, or the name of a shipped one (paper, white, fast-systematic, ...)")
      ->required();
  cmd->add_option("--out", args->out, "output folder (created; refused if it holds a different run)")->required();
  AddTracksOption(cmd, &args->tracks, "number of tracks (default: the scenario's protocol.tracks)");
  AddSeedOption(cmd, &args->seed);
  AddThreadsOption(cmd, &args->threads, "worker threads (default: all cores); results do not depend on it");
  AddAcceptSuspectFlag(cmd, &args->accept_suspect);
  cmd->add_flag("--resume", args->resume, "continue an interrupted run in --out without redoing finished tracks");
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
    opt.report = !args->no_report;
    opt.interrupt = &g_interrupt;
    opt.accept_suspect = args->accept_suspect;
    std::signal(SIGINT, OnSigint);
    std::signal(SIGTERM, OnSigint);
    const auto r = experiments::RunExperiment(config, opt);
    if (r.interrupted) {
      std::cerr << "bacsim: interrupted: " << r.tracks_run + r.tracks_resumed << " of " << r.tracks_total
                << " tracks are saved in " << args->out << "; rerun with --resume to finish\n";
      SetExitCode(130);
      return;
    }
    std::cout << "scenario " << config.name << ", seed " << config.seed << ": " << r.tracks_run << " tracks run, "
              << r.tracks_resumed << " resumed, " << r.tracks_excluded << " excluded\n";
    PrintHeadline(r.summary);
    std::cout << "timings [s]:";
    for (const auto& [k, v] : r.timings_s) std::cout << " " << k << "=" << std::setprecision(3) << v;
    std::cout << "\n";
    if (!r.report_path.empty()) std::cout << "report: " << r.report_path << "\n";
    ExitIfWithheld(!r.summary.verdict_withheld.empty(), args->accept_suspect);
  });
}

}  // namespace bacsim::cli
