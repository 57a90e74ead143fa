// bacsim evaluate DATASET --out DIR: the paper's protocol on a recording in the EuRoC layout.
#include <cmath>
#include <iomanip>
#include <iostream>
#include <map>
#include <memory>
#include <sstream>

#include "bacsim/experiments/evaluate.h"
#include "commands.h"
#include "programs.h"

namespace bacsim::cli {
namespace {
struct EvaluateArgs {
  std::string dataset, out, segment;
  experiments::EvaluateOptions opt;
  double center_s = 0.0;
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

// The scores at the report's horizons [mrad], one line per method.
void PrintScores(const experiments::ExperimentSummary& summary) {
  std::cout << "mean open-loop error [mrad] at horizon:\n  method ";
  for (double h : summary.report_horizons_s) std::cout << std::setw(9) << h << " s";
  std::cout << "\n";
  for (const auto& m : summary.methods) {
    std::cout << "  " << std::left << std::setw(7) << m.method << std::right;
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
  cmd->add_option("--calib", a->opt.calib_file, "stage-A calibration yaml (bacsim calibrate) instead of solving stage A")
      ->check(CLI::ExistingFile);
  cmd->add_option("--calibration", a->opt.calibration_dir, "a calibration recording: stage A on all of it")
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--calibration-segment", a->segment,
                  "BEGIN:END seconds from the start of this recording: stage A there, windows skip it");
  cmd->add_option("--aided-s", a->opt.aided_s, "aided (stage B) seconds per window")->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--open-loop-s", a->opt.open_loop_s, "scored open-loop seconds per window")->capture_default_str()
      ->check(CLI::PositiveNumber);
  cmd->add_option("--stride-s", a->opt.stride_s, "seconds between window starts (0 = one window length)")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--ref-sigma-deg", a->opt.ref_sigma_deg,
                  "per-axis 1-sigma of the reference where the recording gives neither covariances nor sigma_rad")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--gyro-noise-density", a->opt.gyro_noise_density,
                  "gyro white-noise density of every IMU for stage A [rad/s/sqrt(Hz)] (default: sensor.yaml, else "
                  "the Allan estimate over a still segment, else 8.7e-5 with a warning)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--gyro-random-walk", a->opt.gyro_random_walk,
                  "gyro bias random walk of every IMU [rad/s^2/sqrt(Hz)] (default: sensor.yaml, else 2e-5 with a warning)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--static-min-s", a->opt.static_min_s, "shortest still segment for the Allan noise estimate [s]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--max-offset-s", a->opt.clocks.sync.max_offset_s, "clock-offset search half-width [s]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  auto* center = cmd->add_option("--center-s", a->center_s, "clock-offset search center [s] (default 0)");
  cmd->add_option("--lowpass-hz", a->opt.clocks.sync.lowpass_hz, "body-motion band for the offsets, 0 = none [Hz]")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--min-correlation", a->opt.clocks.sync.min_peak_correlation,
                  "an IMU whose rates correlate with imu0's below this peak is left out (with a warning), as is one "
                  "whose offset is refused; the reference's offset is refused below it")
      ->capture_default_str()->check(Number(-1.0, 1.0, false, "a correlation"));
  cmd->add_flag("--require-all-imus", a->opt.clocks.require_all_imus,
                "an IMU that cannot be synchronised is an error instead of being left out");
  cmd->add_option("--time-offset", a->time_offsets,
                  "STREAM=SECONDS: declare a stream's clock offset, t_STREAM = t_imu0 + SECONDS, instead of "
                  "estimating it (STREAM imuK, reference, ground_truth; before time_offset_s in its sensor.yaml); "
                  "repeatable")
      ->type_name("STREAM=SECONDS");
  cmd->add_option("--window", a->opt.stage_c.window, "BAC window p in reference samples")->capture_default_str()
      ->check(CLI::PositiveNumber);
  auto* bac2 = AddBac2Option(cmd, &a->opt.stage_c.bac2_imus, "the two 0-based IMUs of BAC-2, empty for none (none with fewer than 3 IMUs)");
  cmd->add_option("--seed", a->opt.seed, "bootstrap seed")->capture_default_str();
  cmd->add_flag("--no-report", a->no_report, "skip the figures and report.html");
  AddAcceptSuspectFlag(cmd, &a->accept_suspect);
  cmd->callback([a, center, bac2] {
    if (center->count() > 0) a->opt.clocks.sync.center_s = a->center_s;
    a->opt.clocks.declared_s = ParseTimeOffsets(a->time_offsets);
    if (!a->segment.empty()) {
      const size_t c = a->segment.find(':');
      try {
        if (c == std::string::npos) throw std::invalid_argument("no ':'");
        a->opt.calibration_begin_s = std::stod(a->segment.substr(0, c));
        a->opt.calibration_end_s = std::stod(a->segment.substr(c + 1));
      } catch (const std::exception&) {
        throw std::invalid_argument("--calibration-segment '" + a->segment + "': expected BEGIN:END in seconds");
      }
      if (!std::isfinite(a->opt.calibration_begin_s) || !std::isfinite(a->opt.calibration_end_s) ||
          a->opt.calibration_begin_s < 0.0 || !(a->opt.calibration_end_s > a->opt.calibration_begin_s))
        throw std::invalid_argument("--calibration-segment '" + a->segment +
                                    "': expected 0 <= BEGIN < END, in seconds from the recording's start");
    }
    a->opt.bac2_given = bac2->count() > 0;
    a->opt.progress = [](const std::string& line) { std::cout << line << "\n" << std::flush; };
    const experiments::EvaluateResult r = experiments::EvaluateRecording(a->dataset, a->out, a->opt);
    for (const auto& w : r.warnings) std::cerr << "bacsim: warning: " << w << "\n";
    if (r.metadata.count("still_segment")) std::cout << "still segment: " << r.metadata.at("still_segment") << "\n";
    for (size_t i = 0; i < r.densities.size(); ++i)
      std::cout << "  imu" << i << " gyro noise: " << r.metadata.at("gyro_noise_imu" + std::to_string(i)) << "\n";
    for (const auto& name : r.synced.track.imu_names)
      if (r.metadata.count("stage_a_" + name)) std::cout << "  " << name << " stage A: " << r.metadata.at("stage_a_" + name) << "\n";
    std::cout << "scored against " << r.metadata.at("score_against") << "; stage A: " << r.metadata.at("stage_a")
              << "; windows: " << r.metadata.at("windows") << " (" << r.summary.tracks_included << " included)\n";
    std::cout << "evaluated IMUs: " << r.metadata.at("evaluated_imus") << "\n";
    if (r.metadata.count("bac")) std::cout << "BAC: " << r.metadata.at("bac") << "\n";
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

}  // namespace bacsim::cli
