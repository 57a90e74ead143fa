// bacsim sessions COLLECTION.yaml --out DIR [--shard K/N] [--resume] [--accept-suspect] [--no-report]
// plus the window options of evaluate: a collection of sessions (a calibration recording or
// stage-A file, then the recordings flown with it) evaluated and pooled (experiments/sessions.h).
#include <cmath>
#include <iomanip>
#include <iostream>
#include <memory>
#include <sstream>

#include "bacsim/pipeline/sessions.h"
#include "commands.h"
#include "programs.h"
#include "run_output.h"

namespace bacsim::cli {
namespace {
struct SessionsArgs {
  std::string collection, out, shard;
  pipeline::SessionsOptions opt;
  bool no_report = false;
};

// Per session: each tested method's improvement over the baseline at the report horizons.
void PrintSessions(const pipeline::SessionsResult& r) {
  std::cout << "per session: improvement over AVE [%] (verdict) at the report horizons\n";
  for (const auto& b : r.sessions) {
    std::cout << "  " << b.name << ": " << b.recordings << " recordings, " << b.windows_included << " of " << b.windows
              << " windows included\n";
    if (!b.summarized) continue;
    const auto& s = b.summary;
    for (const auto& m : s.methods) {
      if (m.is_baseline) continue;
      std::cout << "    " << std::left << std::setw(7) << m.method << std::right;
      for (double h : s.report_horizons_s)
        for (size_t q = 0; q < s.horizons_s.size() && q < m.horizons.size(); ++q)
          if (std::abs(s.horizons_s[q] - h) < 1e-9) {
            std::ostringstream cell;
            cell << std::fixed << std::setprecision(1) << h << " s: " << std::showpos << m.horizons[q].improvement_pct
                 << std::noshowpos << " (" << (m.horizons[q].verdict.empty() ? "-" : m.horizons[q].verdict) << ")";
            std::cout << "  " << cell.str();
          }
      std::cout << "\n";
    }
    for (const auto& w : s.verdict_withheld) std::cout << "    no verdict: " << w << "\n";
  }
}
}  // namespace

void RegisterSessionsCommand(CLI::App& app) {
  auto a = std::make_shared<SessionsArgs>();
  CLI::App* cmd = app.add_subcommand(
      "sessions",
      "A collection of sessions (each a calibration recording or stage-A file, then the recordings flown with "
      "it): stage A once per session, every recording evaluated as `evaluate` does with it, then one pool over "
      "all windows (tracks.csv, summary.json with the paired tests, report) and a per-session breakdown "
      "(sessions.csv); resumable and shardable");
  cmd->add_option("collection", a->collection,
                  "collection YAML: sessions: [{name, calibration: FOLDER | calib: FILE, recordings: [FOLDER, ...]}], "
                  "paths relative to its folder")
      ->required()
      ->check(CLI::ExistingFile);
  cmd->add_option("--out", a->out, "output folder (created; refused if it holds anything but this collection's run)")
      ->required();
  cmd->add_option("--shard", a->shard,
                  "K/N: evaluate only the recordings i (0-based, session order then recording order) with i mod N = "
                  "K-1 (1 <= K <= N) into the shared --out; whichever process finds every recording done pools")
      ->type_name("K/N");
  cmd->add_flag("--resume", a->opt.resume,
                "continue the collection's run in --out (an error if it holds none); any rerun skips the finished "
                "recordings");
  cmd->add_flag("--accept-suspect", a->opt.accept_suspect,
                "leave failed and suspect recordings out of the pool (each named on stderr and in summary.json) and "
                "give the verdicts over the others, exit 0; without it they are named, suspect ones pooled, the "
                "verdict withheld and the exit status 3");
  cmd->add_option("--wait-stage-a", a->opt.stage_a_wait_s,
                  "seconds to wait for a session's stage A computed by another process")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxStageAWaitS, true, "seconds; a week at most"));
  AddRecordingOptions(cmd, &a->opt.evaluate);
  cmd->add_flag("--no-report", a->no_report, "skip the figures and report.html");
  cmd->callback([a] {
    if (!a->shard.empty()) a->opt.shard = results::ParseShard(a->shard, "--shard");
    a->opt.log = [](const std::string& s) { std::cout << s << std::endl; };
    a->opt.warn = [](const std::string& s) { std::cerr << "bacsim sessions: warning: " << s << std::endl; };
    if (!a->no_report) a->opt.after_pool = [](const std::string& dir) { DrawReport("make_report.py", dir); };
    const pipeline::SessionsResult r = pipeline::RunSessions(a->collection, a->out, a->opt);
    const std::string part = a->opt.shard.given ? " (shard " + a->opt.shard.Label() + ")" : "";
    std::cout << r.recordings_total << " recordings" << part << ": " << r.evaluated << " evaluated, " << r.resumed
              << " done already, " << r.busy << " left to another process\n";
    if (!r.pooled) {
      std::cout << "not pooled yet: " << r.missing.size() << " of " << r.recordings_total << " recordings not done:";
      for (size_t i = 0; i < r.missing.size(); ++i) std::cout << (i ? ", " : " ") << r.missing[i];
      std::cout << "\nonce they are (the other shards, or a rerun), any run of the same command pools\n";
      return;
    }
    for (const auto& l : r.left_out)
      std::cerr << "bacsim sessions: warning: LEFT OUT of the pool (--accept-suspect): " << l << "\n";
    PrintHeadline(r.summary);
    PrintSessions(r);
    for (const auto& w : r.summary.verdict_withheld) std::cerr << "bacsim sessions: no verdict: " << w << "\n";
    std::cout << "written: " << a->out << "/tracks.csv, axis_choice.csv, exclusions.csv, summary.json, sessions.csv"
              << (a->no_report ? "" : ", report.html") << "\n";
    ExitIfWithheld(!r.summary.verdict_withheld.empty(), a->opt.accept_suspect);
  });
}

namespace {
const bool kRegistered = RegisterSubcommand(100, RegisterSessionsCommand);
}  // namespace

}  // namespace bacsim::cli
