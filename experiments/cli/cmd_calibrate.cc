// bacsim calibrate DATASET --out calib.yaml: stage A (Ceres) on a calibration dataset folder.
// Writes our calibration file, the bias time series beside it (<stem>-bias.csv), and the same
// result as Kalibr writes it (<stem>-imu.yaml, <stem>-camchain-imucam.yaml).
#include <filesystem>
#include <iomanip>
#include <iostream>

#include "bacsim/pipeline/evaluate.h"
#include "bacsim/results/results.h"
#include "bacsim/core/text_io.h"
#include "bacsim/pipeline/stage_a.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/data/calibration_io.h"
#include "bacsim/data/dataset.h"
#include "bacsim/data/recording_source.h"
#include "bacsim/data/references.h"
#include "bacsim/data/stage_a_target.h"
#include "bacsim/fusion/protocol_defaults.h"
#include "commands.h"

namespace bacsim::cli {
namespace {
struct CalibrateArgs {
  std::string dataset, out;
  double ref_sigma_deg = fusion::kDefaultRefSigmaDeg;
  double noise_density = -1.0;  // default: each IMU's sensor.yaml
  double random_walk = -1.0;
  fusion::RateHold rate_hold = fusion::kDefaultRateHold;
  int threads = 0;
  bool accept_suspect = false;
  std::string format = data::kAutoFormat;  // --format
};
}  // namespace

namespace {
// A recording without the simulator's truth (a format other than bacsim): evaluate's reader of
// `format`, clock model and noise policy, stage A on all of it.
void CalibrateRecording(const CalibrateArgs& a, const std::string& format) {
  data::CheckCalibrationOutput(a.out);  // before stage A: a refused --out costs nothing
  pipeline::EvaluateOptions opt;
  opt.ref_sigma_deg = a.ref_sigma_deg;
  if (a.noise_density > 0) opt.gyro_noise_density = a.noise_density;
  if (a.random_walk > 0) opt.gyro_random_walk = a.random_walk;
  opt.stage_c.hold = a.rate_hold;
  opt.format = format;
  opt.progress = [](const std::string& line) { std::cout << line << "\n" << std::flush; };
  const pipeline::RecordingCalibration r = pipeline::CalibrateRecording(a.dataset, opt);
  for (const auto& w : r.warnings) std::cerr << "bacsim: warning: " << w << "\n";
  for (const auto& q : r.problems) std::cerr << "bacsim calibrate: stage A failed: " << q << "\n";
  if (!r.problems.empty() && !a.accept_suspect)
    throw results::SuspectResultError("stage A failed (" + std::to_string(r.problems.size()) + " problems above); " +
                                      a.out + " not written (pass --accept-suspect to write it anyway)");
  pipeline::WriteRecordingCalibration(r.recording, r.synced, r.stage_a, a.out);
  for (size_t q = 0; q < r.stage_a.imus.size(); ++q) {
    const auto& imu = r.stage_a.imus[q];
    std::cout << "  " << r.synced.track.imu_names[q] << ": " << imu.iterations << " iterations, chi2/dof "
              << std::setprecision(3) << imu.chi2_per_dof << ", R_m_i 1-sigma [deg] "
              << imu.sigma_R_m_i_rad.transpose() * 180.0 / M_PI << "\n";
  }
  const std::filesystem::path out(a.out);
  const std::string stem = (out.parent_path() / out.stem()).string();
  std::cout << "written: " << a.out << ", " << stem << "-bias.csv, " << stem << "-imu.yaml ("
            << r.synced.track.NumImus()
            << " IMUs: the evaluated ones, in their order; no camchain: a recording has no camera model)\n";
}

// Densities in stage A's one precedence (pipeline/stage_a.h): the options, then sensor.yaml.
std::vector<fusion::ImuNoiseDensities> DatasetNoise(const CalibrateArgs& a, const data::Dataset& data) {
  std::vector<pipeline::DensityEvidence> evidence;
  for (size_t i = 0; i < data.imu_sensors.size(); ++i)
    evidence.push_back({data.track.imu_names[i], data.imu_sensors[i].gyroscope_noise_density,
                        data.imu_sensors[i].gyroscope_random_walk, std::nullopt});
  std::vector<std::string> density_source, density_warnings;
  const std::vector<fusion::ImuNoiseDensities> dens =
      pipeline::ChooseDensities(evidence, {a.noise_density, a.random_walk, 0.0}, &density_source, &density_warnings);
  for (const auto& w : density_warnings) std::cerr << "bacsim: warning: " << w << "\n";
  return dens;
}

// Per IMU the solve's statistics and, where the dataset states it, the error against the truth.
void PrintStageA(const data::Track& t, const fusion::StageAResult& r,
                 const std::vector<fusion::CalibrationTarget>& targets, const fusion::StageACheck& check) {
  for (size_t i = 0; i < r.imus.size(); ++i) {
    const auto& imu = r.imus[i];
    std::cout << "  " << t.imu_names[i] << ": " << imu.iterations << " iterations, cost " << imu.final_cost
              << ", chi2/dof " << std::setprecision(3) << imu.chi2_per_dof << ", R_m_i 1-sigma [deg] "
              << imu.sigma_R_m_i_rad.transpose() * 180.0 / M_PI;
    if (i < targets.size())
      std::cout << ", error vs truth " << core::AngleBetween(imu.calib.R_m_i, targets[i].calib.R_m_i) * 180 / M_PI
                << " deg, max |dC| " << (imu.calib.C - targets[i].calib.C).cwiseAbs().maxCoeff()
                << " (against the constant C the track supports; "
                << (imu.calib.C - targets[i].C_nominal).cwiseAbs().maxCoeff() << " against the nominal C0)";
    std::cout << "\n";
  }
  if (!targets.empty())
    std::cout << "stage A check: worst error / tolerance " << std::setprecision(3) << check.worst_ratio << " ("
              << check.worst << ")\n";
}

// Stage A on a simulated dataset, checked against its truth, written as calib.yaml and Kalibr's files.
void CalibrateDataset(const CalibrateArgs& a, const data::Dataset& data) {
  const data::Track& t = data.track;
  // Each frame weighted by its own covariance where the dataset has one.
  data::ReferenceOptions ref_opt;
  ref_opt.time_offset_s = data.camera.time_offset_s;
  const std::vector<fusion::OrientationReference> refs =
      data::TrackReferences(t, data::FrameCovariances(data, a.ref_sigma_deg * M_PI / 180.0), ref_opt);
  int with_cov = 0;
  for (int j = 0; j < t.NumFrames(); ++j) with_cov += t.ref_valid[j] && data.ref_has_cov[j] ? 1 : 0;
  const std::vector<fusion::ImuNoiseDensities> dens = DatasetNoise(a, data);
  pipeline::StageARun run;
  run.solve.solve.num_threads = a.threads;
  run.solve.solve.rate_hold = a.rate_hold;
  // Checked against what a constant C can recover from the dataset's track (its C(t) varies), as
  // bacsim_truth.yaml states it, or computed from truth.csv for a dataset written before it did.
  run.targets = data.stage_a_targets;
  if (run.targets.size() != static_cast<size_t>(t.NumImus()) && !refs.empty())
    run.targets = data::ConstantCTargets(t, refs.front().t_s, refs.back().t_s);
  std::cout << "stage A: " << t.NumImus() << " IMUs, " << t.NumImuSamples() << " samples, " << refs.size() << " of "
            << t.NumFrames() << " camera frames valid (" << with_cov << " with their own covariance)\n";
  const pipeline::StageAOutcome outcome = pipeline::RunStageA(t.w_meas, refs, dens, run);
  const fusion::StageAResult& r = outcome.result;
  const std::vector<fusion::CalibrationTarget>& targets = run.targets;
  const fusion::StageACheck& check = outcome.check;
  const std::vector<std::string>& problems = check.problems;
  for (const auto& q : problems) std::cerr << "bacsim calibrate: stage A failed: " << q << "\n";
  if (!problems.empty() && !a.accept_suspect)
    throw results::SuspectResultError("stage A failed (" + std::to_string(problems.size()) + " problems above); " +
                                      a.out + " not written (pass --accept-suspect to write it anyway)");
  const std::filesystem::path out(a.out);
  const std::string stem = (out.parent_path() / out.stem()).string();
  data::WriteCalibrationYaml(r, a.out);
  pipeline::WriteDatasetKalibrView(data, r, stem);
  PrintStageA(t, r, targets, check);
  for (const auto& w : r.warnings) std::cerr << "bacsim: warning: " << w << "\n";
  std::cout << "time " << r.time_s << " s; written: " << a.out << ", " << stem << "-bias.csv, " << stem << "-imu.yaml, "
            << stem << "-camchain-imucam.yaml\n";
}

// calibrate's callback. --out and the files beside it are checked before any work: absent or
// regular files, not links, in an existing folder (calibrate creates no folder).
void RunCalibrate(const CalibrateArgs& a) {
  data::CheckCalibrationOutput(a.out);
  const data::RecordingSource& source = data::RecordingSourceFor(a.dataset, a.format);
  if (!source.HasSimulation()) {
    CalibrateRecording(a, source.Name());
    return;
  }
  CalibrateDataset(a, source.Simulation(a.dataset));
}
}  // namespace

void RegisterCalibrateCommand(CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate",
      "Stage A: estimate each IMU's C (scale-misalignment), R_m_i (mounting), biases over time and "
      "their uncertainties from a dataset folder (EuRoC layout; a simulated dataset, or any recording "
      "through evaluate's reader and clock model); writes calib.yaml, a bias CSV and Kalibr-style "
      "imu.yaml (+ camchain for a simulated dataset)");
  cmd->add_option("dataset", a->dataset, "dataset folder (as written by bacsim simulate)")
      ->required()
      ->check(CLI::ExistingDirectory);
  cmd->add_option("--out", a->out,
                  "calibration yaml to write (<stem>-bias.csv, <stem>-imu.yaml, "
                  "<stem>-camchain-imucam.yaml beside it)")
      ->required();
  cmd->add_option("--ref-sigma-deg", a->ref_sigma_deg,
                  "per-axis 1-sigma [deg] of reference frames that carry no covariance of their own "
                  "(attitude0 rows without covariance columns and no sigma_rad in its sensor.yaml)")
      ->capture_default_str()
      ->check(Number(0.0, scenario::limits::kMaxRefSigmaDeg, true, "degrees"));
  cmd->add_option("--noise-density", a->noise_density,
                  "gyro white-noise density [rad/s/sqrt(Hz)] (default: each IMU's sensor.yaml)")
      ->check(Number(0.0, scenario::limits::kMaxGyroNoise, true, "rad/s/sqrt(Hz)"));
  cmd->add_option("--random-walk", a->random_walk,
                  "gyro bias random walk [rad/s^2/sqrt(Hz)] (default: each IMU's sensor.yaml)")
      ->check(Number(0.0, scenario::limits::kMaxGyroNoise, true, "rad/s^2/sqrt(Hz)"));
  AddChoiceOption(cmd, "--rate-hold", &a->rate_hold, fusion::kRateHolds, "rate between samples");
  AddThreadsOption(cmd, &a->threads, "IMUs solved at once (0 = all cores); results do not depend on it");
  AddAcceptSuspectFlag(cmd, &a->accept_suspect);
  AddFormatOption(cmd, &a->format);
  cmd->callback([a] { RunCalibrate(*a); });
}

namespace {
const bool kRegistered = RegisterSubcommand(60, RegisterCalibrateCommand);
}  // namespace

}  // namespace bacsim::cli
