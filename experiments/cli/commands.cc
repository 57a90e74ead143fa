#include "commands.h"

#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <limits>
#include <sstream>
#include <stdexcept>

#include "bacsim/experiments/limits.h"
#include "bacsim/experiments/results.h"
#include "bacsim/experiments/scenario.h"
#include "bacsim/fusion/stage_c.h"
#if defined(BACSIM_HAVE_CMD_RUN) || defined(BACSIM_HAVE_CMD_SWEEP)
#include "bacsim/experiments/truth_cache.h"
#endif
#include "programs.h"

namespace bacsim::cli {
namespace {
int g_exit_code = 0;

std::string G(double x) {
  std::ostringstream os;
  os.precision(10);
  os << x;
  return os.str();
}
}  // namespace

void RegisterAllCommands(CLI::App& app) {
#ifdef BACSIM_HAVE_CMD_RUN
  RegisterRunCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_SWEEP
  RegisterSweepCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_SUMMARIZE
  RegisterSummarizeCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_SIMULATE
  RegisterSimulateCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_CALIBRATE
  RegisterCalibrateCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_FUSE
  RegisterFuseCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_SYNC
  RegisterSyncCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_EVALUATE
  RegisterEvaluateCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_NOISE
  RegisterNoiseCommand(app);
#endif
#ifdef BACSIM_HAVE_CMD_COMPARE
  RegisterCompareCommand(app);
#endif
}

int ExitCode() { return g_exit_code; }
void SetExitCode(int code) { g_exit_code = code; }

CLI::Validator WholeNumber(long long lo, long long hi, const std::string& what) {
  const std::string expect = "must be a whole number in " + std::to_string(lo) + ".." + std::to_string(hi) +
                             (what.empty() ? "" : " (" + what + ")");
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        long long v = 0;
        const char* end = s.data() + s.size();
        const auto r = std::from_chars(s.data(), end, v);
        if (s.empty() || r.ptr != end || (s[0] == '+')) return expect + ", got '" + s + "'";
        if (r.ec == std::errc::result_out_of_range || v < lo || v > hi) return expect + ", got " + s;
        return "";
      },
      "INT in " + std::to_string(lo) + ".." + std::to_string(hi));
}

CLI::Validator Number(double lo, double hi, bool lo_open, const std::string& what) {
  const std::string expect = "must be a number in " + std::string(lo_open ? "(" : "[") + G(lo) + ", " + G(hi) +
                             "]" + (what.empty() ? "" : " (" + what + ")");
  return CLI::Validator(
      [=](std::string& s) -> std::string {
        char* end = nullptr;
        const double v = std::strtod(s.c_str(), &end);
        if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) return expect + ", got '" + s + "'";
        if (!(lo_open ? v > lo : v >= lo) || !(v <= hi)) return expect + ", got " + s;
        return "";
      },
      "NUMBER");
}

CLI::Option* AddSeedOption(CLI::App* cmd, long long* seed) {
  return cmd->add_option("--seed", *seed, "base seed, 0..2^63-1 (default: the scenario's seed)")
      ->check(WholeNumber(0, std::numeric_limits<long long>::max(), "a seed"));
}

CLI::Option* AddTracksOption(CLI::App* cmd, int* tracks, const std::string& help) {
  return cmd->add_option("--tracks", *tracks, help)
      ->check(WholeNumber(1, experiments::limits::kMaxTracks, "tracks; a day of CPU at ~1 s per track"));
}

CLI::Option* AddThreadsOption(CLI::App* cmd, int* threads, const std::string& help) {
  return cmd->add_option("--threads", *threads, help)
      ->check(WholeNumber(0, experiments::limits::kMaxThreads,
                          "0 = all cores; each worker holds ~60 MB"));
}

CLI::Option* AddAcceptSuspectFlag(CLI::App* cmd, bool* accept) {
  return cmd->add_flag("--accept-suspect", *accept,
                       "go on after a failed or suspect stage A (not converged, unobservable, off the truth "
                       "by more than its sigmas): the numbers are written, the verdict is withheld, exit 0");
}

#if defined(BACSIM_HAVE_CMD_RUN) || defined(BACSIM_HAVE_CMD_SWEEP)
CLI::Option* AddTruthCacheOption(CLI::App* cmd, std::string* value, const std::string& help) {
  return cmd->add_option("--truth-cache", *value, help)
      ->type_name("DIR|off")
      ->check(CLI::Validator([](std::string& s) { return experiments::TruthCacheProblem(s); }, ""));
}
#endif

CLI::Option* AddBac2Option(CLI::App* cmd, std::vector<int>* bac2, const std::string& help) {
  auto* opt = cmd->add_option_function<std::string>(
      "--bac2", [bac2](const std::string& s) { *bac2 = fusion::ParseBac2Imus(s); },
      help + " (default \"" + fusion::Bac2ImusToString(*bac2) + "\")");
  opt->check(CLI::Validator(
      [](std::string& s) -> std::string {
        try {
          fusion::ParseBac2Imus(s);
        } catch (const std::invalid_argument& e) {
          return e.what();
        }
        return "";
      },
      "K,L"));
  return opt;
}

void RequireEmptyFolder(const std::string& dir, bool force, const std::string& option) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (force || !fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec))
    throw std::invalid_argument(option + " " + dir + ": exists and is not a folder");
  if (!fs::is_empty(dir, ec))
    throw std::invalid_argument(option + " " + dir + ": the folder is not empty; choose another or pass --force to overwrite");
}

void ExitIfWithheld(bool withheld, bool accept_suspect) {
  if (withheld && !accept_suspect) SetExitCode(experiments::kExitSuspect);
}

}  // namespace bacsim::cli
