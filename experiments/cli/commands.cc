#include "commands.h"

#include <algorithm>
#include <charconv>
#include <cmath>
#include <cstdlib>
#include <filesystem>
#include <functional>
#include <iostream>
#include <limits>
#include <sstream>
#include <stdexcept>
#include <utility>

#include "bacsim/data/recording_source.h"
#include "bacsim/pipeline/evaluate.h"
#include "bacsim/scenario/limits.h"
#include "bacsim/results/results.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/core/number_text.h"
#include "bacsim/fusion/stage_c.h"
#ifdef BACSIM_CLI_WITH_SIM
#include "bacsim/runner/truth_cache.h"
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

namespace {
std::vector<std::pair<int, std::function<void(CLI::App&)>>>& Subcommands() {
  static std::vector<std::pair<int, std::function<void(CLI::App&)>>> subcommands;
  return subcommands;
}
}  // namespace

bool RegisterSubcommand(int rank, std::function<void(CLI::App&)> add) {
  Subcommands().emplace_back(rank, std::move(add));
  return true;
}

void RegisterAllCommands(CLI::App& app) {
  auto subcommands = Subcommands();
  std::stable_sort(subcommands.begin(), subcommands.end(),
                   [](const auto& a, const auto& b) { return a.first < b.first; });
  for (const auto& [rank, add] : subcommands) add(app);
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
  const std::string expect = "must be a number in " + std::string(lo_open ? "(" : "[") + G(lo) + ", " + G(hi) + "]" +
                             (what.empty() ? "" : " (" + what + ")");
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
      ->check(WholeNumber(1, scenario::limits::kMaxTracks, "tracks; a day of CPU at ~1 s per track"));
}

CLI::Option* AddThreadsOption(CLI::App* cmd, int* threads, const std::string& help) {
  return cmd->add_option("--threads", *threads, help)
      ->check(WholeNumber(0, scenario::limits::kMaxThreads, "0 = all cores; each worker holds ~60 MB"));
}

CLI::Option* AddAcceptSuspectFlag(CLI::App* cmd, bool* accept) {
  return cmd->add_flag("--accept-suspect", *accept,
                       "go on after a failed or suspect stage A (not converged, unobservable, off the truth "
                       "by more than its sigmas): the numbers are written, the verdict is withheld, exit 0");
}

#ifdef BACSIM_CLI_WITH_SIM
CLI::Option* AddTruthCacheOption(CLI::App* cmd, std::string* value, const std::string& help) {
  return cmd->add_option("--truth-cache", *value, help)
      ->type_name("DIR|off")
      ->check(CLI::Validator([](std::string& s) { return runner::TruthCacheProblem(s); }, ""));
}
#endif

void AddBacWindowOption(CLI::App* cmd, int* p) {
  cmd->add_option("--bac-window", *p, "BAC window p in reference samples (protocol.bac_window)")
      ->capture_default_str()
      ->check(WholeNumber(1, 1000000, "reference samples"));
  // The option's earlier name, kept for old scripts, with a warning.
  cmd->add_option_function<int>(
         "--window",
         [p](int v) {
           std::cerr << "bacsim: warning: --window is now --bac-window (the name of protocol.bac_window)\n";
           *p = v;
         },
         "the old name of --bac-window (deprecated)")
      ->check(WholeNumber(1, 1000000, "reference samples"));
}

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

CLI::Option* AddFormatOption(CLI::App* cmd, std::string* format) {
  return cmd
      ->add_option("--format", *format,
                   "recording format: " + std::string(data::kAutoFormat) + " (by detection), " +
                       data::RecordingFormatNames() + " (docs/formats.md)")
      ->capture_default_str()
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            if (s == data::kAutoFormat) return "";
            for (const auto& source : data::RecordingSources())
              if (source->Name() == s) return "";
            // The words of every choice option (AddChoiceOption).
            return "must be one of " + std::string(data::kAutoFormat) + ", " + data::RecordingFormatNames() +
                   ", got '" + s + "'";
          },
          "NAME"));
}

void AddRecordingOptions(CLI::App* cmd, pipeline::EvaluateOptions* opt) {
  const fusion::ImuNoiseDensities fallback;
  cmd->add_option("--aided-s", opt->aided_s, "aided (stage B) seconds per window")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxTrackSeconds, true, "seconds"));
  cmd->add_option("--open-loop-s", opt->open_loop_s, "scored open-loop seconds per window")
      ->capture_default_str()
      ->check(Number(scenario::limits::kHorizonStepS, scenario::limits::kMaxTrackSeconds, false,
                     "seconds; at least one horizon step"));
  cmd->add_option("--stride-s", opt->stride_s, "seconds between window starts (0 = one window length)")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxRecordingSeconds, false, "seconds"));
  cmd->add_option("--ref-sigma-deg", opt->ref_sigma_deg,
                  "per-axis 1-sigma of the reference where the recording gives neither covariances nor sigma_rad")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxRefSigmaDeg, true, "degrees"));
  AddChoiceOption(cmd, "--reference-weighting", &opt->reference_weighting, fusion::kReferenceWeightings,
                  "stage B's weighting of the reference frames: one fixed sigma (sigma_rad, else --ref-sigma-deg), "
                  "each frame's stated covariance, or that rescaled by stage B's chi2/dof");
  cmd->add_option("--gyro-noise-density", opt->gyro_noise_density,
                  "gyro white-noise density of every IMU for stage A [rad/s/sqrt(Hz)] (default: sensor.yaml, else "
                  "the Allan estimate over a still segment, else " +
                      core::ReadableNumber(fallback.noise_density) + " with a warning)")
      ->check(Number(0.0, scenario::limits::kMaxGyroNoise, true, "rad/s/sqrt(Hz)"));
  cmd->add_option("--gyro-random-walk", opt->gyro_random_walk,
                  "gyro bias random walk of every IMU [rad/s^2/sqrt(Hz)] (default: sensor.yaml, else " +
                      core::ReadableNumber(fallback.bias_random_walk) + " with a warning)")
      ->check(Number(0.0, scenario::limits::kMaxGyroNoise, true, "rad/s^2/sqrt(Hz)"));
  cmd->add_option("--static-min-s", opt->static_min_s, "shortest still segment for the Allan noise estimate [s]")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxRecordingSeconds, true, "seconds"));
  cmd->add_option("--max-offset-s", opt->clocks.sync.max_offset_s, "clock-offset search half-width [s]")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxClockOffsetS, true, "seconds"));
  cmd->add_option_function<double>(
         "--center-s", [opt](double v) { opt->clocks.sync.center_s = v; }, "clock-offset search center [s] (default 0)")
      ->check(Number(-1e9, 1e9, false, "seconds"));
  cmd->add_option("--lowpass-hz", opt->clocks.sync.lowpass_hz, "body-motion band for the offsets, 0 = none [Hz]")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxImuRateHz, false, "Hz, 0 = none"));
  cmd->add_option("--min-correlation", opt->clocks.sync.min_peak_correlation,
                  "an IMU whose rates correlate with imu0's below this peak is left out (with a warning), as is one "
                  "whose offset is refused; the reference's offset is refused below it")
      ->capture_default_str()
      ->check(Number(-1.0, 1.0, false, "a correlation"));
  cmd->add_flag("--require-all-imus", opt->clocks.require_all_imus,
                "an IMU that cannot be synchronised is an error instead of being left out");
  AddBacWindowOption(cmd, &opt->stage_c.bac_window);
  AddBac2Option(cmd, &opt->stage_c.bac2_imus,
                "the two 0-based IMUs of BAC-2, empty for none (none with fewer than 3 IMUs)")
      ->each([opt](const std::string&) { opt->bac2_given = true; });
  cmd->add_option("--seed", opt->seed, "bootstrap seed")->capture_default_str();
  AddFormatOption(cmd, &opt->format);
}

void RequireEmptyFolder(const std::string& dir, bool force, const std::string& option) {
  namespace fs = std::filesystem;
  std::error_code ec;
  if (force || !fs::exists(dir, ec)) return;
  if (!fs::is_directory(dir, ec)) throw std::invalid_argument(option + " " + dir + ": exists and is not a folder");
  if (!fs::is_empty(dir, ec))
    throw std::invalid_argument(option + " " + dir +
                                ": the folder is not empty; choose another or pass --force to overwrite");
}

void ExitIfWithheld(bool withheld, bool accept_suspect) {
  if (withheld && !accept_suspect) SetExitCode(results::kExitSuspect);
}

}  // namespace bacsim::cli
