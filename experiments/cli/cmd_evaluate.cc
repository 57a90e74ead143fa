// bacsim evaluate DATASET --out DIR: the paper's protocol on a recording in the EuRoC layout.
#include <algorithm>
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "bacsim/pipeline/evaluate.h"
#include "commands.h"
#include "programs.h"

namespace bacsim::cli {
namespace {
struct EvaluateArgs {
  std::string dataset, out, segment;
  pipeline::EvaluateOptions opt;
  std::vector<std::string> time_offsets;
  bool no_report = false;
  bool accept_suspect = false;
};

// --time-offset STREAM=SECONDS into the declared offsets.
std::map<std::string, double> ParseTimeOffsets(const std::vector<std::string>& items) {
  std::map<std::string, double> out;
  for (const std::string& item : items) {
    const size_t eq = item.find('=');
    double v = 0.0;
    size_t used = 0;
    try {
      if (eq == std::string::npos || eq == 0) throw std::invalid_argument("no STREAM=");
      v = std::stod(item.substr(eq + 1), &used);
    } catch (const std::exception&) {
      used = 0;
    }
    if (eq == std::string::npos || eq == 0 || used == 0 || used != item.size() - eq - 1 || !std::isfinite(v) ||
        std::abs(v) > 1e6)
      throw std::invalid_argument("--time-offset '" + item +
                                  "': expected STREAM=SECONDS (imuK, reference or ground_truth; |seconds| <= 1e6)");
    if (!out.emplace(item.substr(0, eq), v).second)
      throw std::invalid_argument("--time-offset " + item.substr(0, eq) + ": given twice");
  }
  return out;
}

// --calibration-segment BEGIN:END [s] into *begin_s, *end_s: finite, 0 <= BEGIN < END <= a day.
void ParseSegment(const std::string& segment, double* begin_s, double* end_s) {
  const std::string expect =
      "'" + segment + "': expected BEGIN:END, 0 <= BEGIN < END <= 86400 seconds from the recording's start";
  const size_t c = segment.find(':');
  if (c == std::string::npos) throw std::invalid_argument(expect);
  const auto number = [&](const std::string& s) {
    char* end = nullptr;
    const double v = std::strtod(s.c_str(), &end);
    if (s.empty() || end != s.c_str() + s.size() || !std::isfinite(v)) throw std::invalid_argument(expect);
    return v;
  };
  const double b = number(segment.substr(0, c)), e = number(segment.substr(c + 1));
  if (!(b >= 0.0) || !(e > b) || e > scenario::limits::kMaxRecordingSeconds) throw std::invalid_argument(expect);
  *begin_s = b;
  *end_s = e;
}

// The scores at the report's horizons [mrad], one line per method.
void PrintScores(const results::ExperimentSummary& summary) {
  int width = 7;
  for (const auto& m : summary.methods) width = std::max(width, static_cast<int>(m.method.size()) + 1);
  std::cout << "mean open-loop error [mrad] at horizon:\n  " << std::left << std::setw(width) << "method" << std::right;
  for (double h : summary.report_horizons_s) std::cout << std::setw(9) << h << " s";
  std::cout << "\n";
  for (const auto& m : summary.methods) {
    std::cout << "  " << std::left << std::setw(width) << m.method << std::right;
    for (double h : summary.report_horizons_s) {
      std::string cell = "-";
      for (size_t q = 0; q < summary.horizons_s.size(); ++q)
        if (std::abs(summary.horizons_s[q] - h) < 1e-9 && q < m.horizons.size()) {
          std::ostringstream os;
          os << std::fixed << std::setprecision(3) << m.horizons[q].mean_rad * 1e3;
          cell = os.str();
        }
      std::cout << std::setw(11) << cell;
    }
    std::cout << "\n";
  }
}
}  // namespace

void RegisterEvaluateCommand(CLI::App& app) {
  auto a = std::make_shared<EvaluateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "evaluate",
      "The paper's protocol on a recording (mav0/imuK, a reference in attitude0, vicon0 or "
      "state_groundtruth_estimate0): clock offsets per IMU and for the reference, stage A, then windows of aided + "
      "open loop over the whole recording, every method scored against the ground truth (else the reference); "
      "tracks.csv, summary.json, report as bacsim run");
  cmd->add_option("dataset", a->dataset, "recording folder (holding mav0/)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out", a->out, "output folder")->required();
  cmd->add_option("--calib", a->opt.calib_file,
                  "stage-A calibration yaml (bacsim calibrate) instead of solving stage A")
      ->check(CLI::ExistingFile);
  cmd->add_option("--calibration", a->opt.calibration_dir, "a calibration recording: stage A on all of it")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--calibration-segment", a->segment,
                  "BEGIN:END seconds from the start of this recording: stage A there, windows skip it")
      ->type_name("BEGIN:END")
      ->check(CLI::Validator(
          [](std::string& s) -> std::string {
            double b = 0.0, e = 0.0;
            try {
              ParseSegment(s, &b, &e);
            } catch (const std::invalid_argument& ex) {
              return ex.what();
            }
            return "";
          },
          ""));
  AddRecordingOptions(cmd, &a->opt);
  cmd->add_option("--time-offset", a->time_offsets,
                  "STREAM=SECONDS: declare a stream's clock offset, t_STREAM = t_imu0 + SECONDS, instead of "
                  "estimating it (STREAM imuK, reference, ground_truth; before time_offset_s in its sensor.yaml); "
                  "repeatable")
      ->type_name("STREAM=SECONDS")
      ->check(CLI::Validator(
          [](std::string& item) -> std::string {
            try {
              ParseTimeOffsets({item});
            } catch (const std::invalid_argument& e) {
              return e.what();
            }
            return "";
          },
          ""));
  cmd->add_flag("--no-report", a->no_report, "skip the figures and report.html");
  AddAcceptSuspectFlag(cmd, &a->accept_suspect);
  cmd->callback([a] {
    a->opt.clocks.declared_s = ParseTimeOffsets(a->time_offsets);
    if (!a->segment.empty()) ParseSegment(a->segment, &a->opt.calibration_begin_s, &a->opt.calibration_end_s);
    a->opt.progress = [](const std::string& line) { std::cout << line << "\n" << std::flush; };
    const pipeline::EvaluateResult r = pipeline::EvaluateRecording(a->dataset, a->out, a->opt);
    for (const auto& w : r.warnings) std::cerr << "bacsim: warning: " << w << "\n";
    const pipeline::EvaluateDescription& d = r.description;
    if (!d.still_segment.empty()) std::cout << "still segment: " << d.still_segment << "\n";
    for (size_t i = 0; i < d.gyro_noise.size(); ++i)
      std::cout << "  imu" << i << " gyro noise: " << d.gyro_noise[i] << "\n";
    for (size_t q = 0; q < d.stage_a_fit.size(); ++q)
      std::cout << "  " << r.synced.track.imu_names[q] << " stage A: " << d.stage_a_fit[q] << "\n";
    std::cout << "scored against " << d.score_against << "; stage A: " << d.stage_a << "; windows: " << d.windows
              << " (" << r.summary.tracks_included << " included)\n";
    std::cout << "evaluated IMUs: " << d.evaluated_imus << "\n";
    if (!d.bac.empty()) std::cout << "BAC: " << d.bac << "\n";
    PrintScores(r.summary);
    if (!a->no_report) DrawReport("make_report.py", a->out);
    std::cout << "written: " << a->out << "/tracks.csv, axis_choice.csv, summary.json, calib.yaml, calib-imu.yaml"
              << (a->no_report ? "" : ", report.html") << "\n";
    if (!r.suspect.empty()) {
      std::cerr << "bacsim evaluate: the self-check finds these scores cannot be right; verdict withheld:\n";
      for (const auto& q : r.suspect) std::cerr << "  - " << q << "\n";
      if (!a->accept_suspect)
        std::cerr << "bacsim evaluate: exit 3 (pass --accept-suspect to exit 0; the verdict stays withheld)\n";
    }
    ExitIfWithheld(!r.suspect.empty(), a->accept_suspect);
  });
}

namespace {
const bool kRegistered = RegisterSubcommand(90, RegisterEvaluateCommand);
}  // namespace

}  // namespace bacsim::cli
