// bacsim calibrate DATASET --out calib.yaml: stage A (Ceres) on a calibration dataset folder.
#include <iomanip>
#include <iostream>

#include "bacsim/experiments/results.h"
#include "bacsim/data/text_io.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/calibration_io.h"
#include "bacsim/noise/imu_error_params.h"
#include "bacsim/data/dataset.h"
#include "bacsim/data/references.h"
#include "commands.h"

namespace bacsim::cli {
namespace {
struct CalibrateArgs {
  std::string dataset, out;
  double ref_sigma_deg = 0.05;
  double noise_density = -1.0;   // default: the mpu9150 preset
  double random_walk = -1.0;
  std::string rate_hold = "linear";
  int threads = 0;
  bool accept_suspect = false;
};
}  // namespace

void RegisterCalibrateCommand(CLI::App& app) {
  auto a = std::make_shared<CalibrateArgs>();
  CLI::App* cmd = app.add_subcommand(
      "calibrate", "Stage A: estimate each IMU's C (scale-misalignment), R_m_i (mounting), biases over time and "
                   "their uncertainties from a dataset folder (EuRoC layout); writes a Kalibr-style yaml");
  cmd->add_option("dataset", a->dataset, "dataset folder (as written by bacsim simulate)")->required()->check(CLI::ExistingDirectory);
  cmd->add_option("--out", a->out, "calibration yaml to write")->required();
  cmd->add_option("--ref-sigma-deg", a->ref_sigma_deg, "per-axis 1-sigma of the camera references [deg]")
      ->capture_default_str()->check(CLI::PositiveNumber);
  cmd->add_option("--noise-density", a->noise_density, "gyro white-noise density [rad/s/sqrt(Hz)] (default: MPU-9150 preset)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--random-walk", a->random_walk, "gyro bias random walk [rad/s^2/sqrt(Hz)] (default: MPU-9150 preset)")
      ->check(CLI::PositiveNumber);
  cmd->add_option("--rate-hold", a->rate_hold, "rate between samples")->capture_default_str()->check(CLI::IsMember({"linear", "zero_order"}));
  AddThreadsOption(cmd, &a->threads, "IMUs solved at once (0 = all cores); results do not depend on it");
  AddAcceptSuspectFlag(cmd, &a->accept_suspect);
  cmd->callback([a] {
    const data::Dataset data = data::ReadDataset(a->dataset);
    const data::Track& t = data.track;
    data::ReferenceOptions ref_opt;
    ref_opt.time_offset_s = data.camera.time_offset_s;
    const std::vector<fusion::OrientationReference> refs =
        data::TrackReferences(t, data::UniformFrameCovariance(t, a->ref_sigma_deg * M_PI / 180.0), ref_opt);
    const noise::ImuErrorParams preset = noise::Preset("mpu9150");
    fusion::ImuNoiseDensities d;
    d.noise_density = a->noise_density > 0 ? a->noise_density : preset.gyroscope_noise_density.maxCoeff();
    d.bias_random_walk = a->random_walk > 0 ? a->random_walk : std::max(preset.gyroscope_random_walk.maxCoeff(), 1e-7);
    fusion::StageAOptions opt;
    opt.solve.num_threads = a->threads;
    opt.solve.rate_hold = a->rate_hold == "linear" ? fusion::RateHold::kLinear : fusion::RateHold::kZeroOrder;
    std::cout << "stage A: " << t.NumImus() << " IMUs, " << t.NumImuSamples() << " samples, " << refs.size() << " of "
              << t.NumFrames() << " camera frames valid\n";
    const fusion::StageAResult r = fusion::CalibrateStageA(t.w_meas, refs, {d}, opt);
    // Checked against the dataset's true calibration when it has one.
    const auto problems = fusion::StageAProblems(r, t.calib_true.size() == r.imus.size() ? t.calib_true
                                                                                         : std::vector<fusion::GyroCalibration>{});
    for (const auto& q : problems) std::cerr << "bacsim calibrate: stage A failed: " << q << "\n";
    if (!problems.empty() && !a->accept_suspect)
      throw experiments::SuspectResultError("stage A failed (" + std::to_string(problems.size()) +
                                            " problems above); " + a->out +
                                            " not written (pass --accept-suspect to write it anyway)");
    data::WriteAtomically(a->out, fusion::CalibrationToYaml(r));
    for (size_t i = 0; i < r.imus.size(); ++i) {
      const auto& imu = r.imus[i];
      std::cout << "  " << t.imu_names[i] << ": " << imu.iterations << " iterations, cost " << imu.final_cost
                << ", chi2/dof " << std::setprecision(3) << imu.chi2_per_dof << ", R_m_i 1-sigma [deg] "
                << imu.sigma_R_m_i_rad.transpose() * 180.0 / M_PI;
      if (i < t.calib_true.size())
        std::cout << ", error vs truth " << fusion::AngleBetween(imu.calib.R_m_i, t.calib_true[i].R_m_i) * 180 / M_PI
                  << " deg, max |dC| " << (imu.calib.C - t.calib_true[i].C).cwiseAbs().maxCoeff();
      std::cout << "\n";
    }
    for (const auto& w : r.warnings) std::cerr << "bacsim: warning: " << w << "\n";
    std::cout << "time " << r.time_s << " s; written: " << a->out << "\n";
  });
}

}  // namespace bacsim::cli
