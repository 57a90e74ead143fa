// bacsim evaluate DATASET --out DIR: the paper's protocol on a recording in the EuRoC layout.
#include <cmath>
#include <iomanip>
#include <iostream>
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
  bool no_report = false;
};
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
  cmd->add_option("--max-offset-s", a->opt.sync.max_offset_s, "clock-offset search half-width [s]")->capture_default_str()
      ->check(CLI::PositiveNumber);
  auto* center = cmd->add_option("--center-s", a->center_s, "clock-offset search center [s] (default 0)");
  cmd->add_option("--lowpass-hz", a->opt.sync.lowpass_hz, "body-motion band for the offsets, 0 = none [Hz]")
      ->capture_default_str()->check(CLI::NonNegativeNumber);
  cmd->add_option("--window", a->opt.stage_c.window, "BAC window p in reference samples")->capture_default_str()
      ->check(CLI::PositiveNumber);
  auto* bac2 = AddBac2Option(cmd, &a->opt.stage_c.bac2_imus, "the two 0-based IMUs of BAC-2, empty for none (none with fewer than 3 IMUs)");
  cmd->add_option("--seed", a->opt.seed, "bootstrap seed")->capture_default_str();
  cmd->add_flag("--no-report", a->no_report, "skip the figures and report.html");
  cmd->callback([a, center, bac2] {
    if (center->count() > 0) a->opt.sync.center_s = a->center_s;
    if (!a->segment.empty()) {
      const size_t c = a->segment.find(':');
      try {
        if (c == std::string::npos) throw std::invalid_argument("no ':'");
        a->opt.calibration_begin_s = std::stod(a->segment.substr(0, c));
        a->opt.calibration_end_s = std::stod(a->segment.substr(c + 1));
      } catch (const std::exception&) {
        throw std::invalid_argument("--calibration-segment '" + a->segment + "': expected BEGIN:END in seconds");
      }
    }
    a->opt.bac2_given = bac2->count() > 0;
    const experiments::EvaluateResult r = experiments::EvaluateRecording(a->dataset, a->out, a->opt);
    for (const auto& w : r.warnings) std::cerr << "bacsim: warning: " << w << "\n";
    std::cout << "clock offsets (t_X = t_imu0 + offset):\n";
    for (const auto& [k, v] : r.metadata)
      if (k.rfind("time_offset_", 0) == 0) std::cout << "  " << k.substr(12) << ": " << v << "\n";
    for (const auto& [k, v] : r.metadata)
      if (k.rfind("samples_", 0) == 0) std::cout << "  " << k.substr(8) << " samples: " << v << "\n";
    if (r.metadata.count("still_segment")) std::cout << "still segment: " << r.metadata.at("still_segment") << "\n";
    for (const auto& [k, v] : r.metadata)
      if (k.rfind("gyro_noise_", 0) == 0) std::cout << "  " << k.substr(11) << " gyro noise: " << v << "\n";
    for (const auto& [k, v] : r.metadata)
      if (k.rfind("stage_a_", 0) == 0) std::cout << "  " << k.substr(8) << " stage A: " << v << "\n";
    std::cout << "scored against " << r.metadata.at("score_against") << "; stage A: " << r.metadata.at("stage_a")
              << "; windows: " << r.metadata.at("windows") << " (" << r.summary.tracks_included << " included)\n";
    if (r.metadata.count("bac")) std::cout << "BAC: " << r.metadata.at("bac") << "\n";
    std::cout << "mean open-loop error [mrad] at horizon:\n  method ";
    for (double h : r.summary.report_horizons_s) std::cout << std::setw(9) << h << " s";
    std::cout << "\n";
    for (const auto& m : r.summary.methods) {
      std::cout << "  " << std::left << std::setw(7) << m.method << std::right;
      for (double h : r.summary.report_horizons_s) {
        std::string cell = "-";
        for (size_t q = 0; q < r.summary.horizons_s.size(); ++q)
          if (std::abs(r.summary.horizons_s[q] - h) < 1e-9 && q < m.horizons.size()) {
            std::ostringstream os;
            os << std::fixed << std::setprecision(3) << m.horizons[q].mean_rad * 1e3;
            cell = os.str();
          }
        std::cout << std::setw(11) << cell;
      }
      std::cout << "\n";
    }
    if (!a->no_report) DrawReport("make_report.py", a->out);
    std::cout << "written: " << a->out << "/tracks.csv, axis_choice.csv, summary.json"
              << (a->no_report ? "" : ", report.html") << "\n";
  });
}

}  // namespace bacsim::cli
