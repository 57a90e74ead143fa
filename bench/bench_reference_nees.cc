// Consistency of stage A with the references' own uncertainty: over S seeds of a scenario's
// calibration track (rendered camera, true camera-IMU offset), NEES of each mounting,
//   NEES = d^T Cov(R_m_i)^-1 d,   d = Log(R_m_i,true^T R_m_i,est)  (right perturbation, IMU axes),
// with mean 3 when the reported covariance is right, and chi2/dof of the fit. Two weightings:
// each reference frame by its board-pose covariance (what the dataset carries), and one default
// sigma for every frame (the old behaviour).
//
// usage: bench_reference_nees [SCENARIO=white] [SEEDS=10] [SECONDS=calibration_s] [SIGMA_DEG=0.05]
#include <algorithm>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <memory>
#include <string>
#include <vector>

#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"

namespace {

using namespace bacsim;  // NOLINT: bench-local shorthand

struct Tally {
  double nees = 0.0, chi2 = 0.0;
  int n = 0;
};

}  // namespace

int main(int argc, char** argv) {
  const std::string name = argc > 1 ? argv[1] : "white";
  const int seeds = argc > 2 ? std::atoi(argv[2]) : 10;
  scenario::Scenario sc = scenario::LoadScenario(scenario::FindScenarioFile(name));
  const double seconds = argc > 3 ? std::atof(argv[3]) : sc.protocol.calibration_s;
  const double sigma_rad = (argc > 4 ? std::atof(argv[4]) : 0.05) * M_PI / 180.0;
  if (!sc.camera.render) {
    std::fprintf(stderr, "scenario '%s' has no rendered camera\n", name.c_str());
    return 2;
  }
  const sim::RigSpec rig = runner::RigOf(sc);
  const sim::TagBoard board = sim::MakeTagBoard(sc.screen);
  const std::string texture =
      (std::filesystem::temp_directory_path() / ("bacsim_nees_board_" + name + ".png")).string();
  const sim::ScreenModel screen = sim::MakeScreenModel(board, texture);
  sim::RigSimulator simulator(rig, screen);
  sim::CameraReference camera(simulator.mujoco().model(), sc.camera, board, 0);
  std::vector<fusion::ImuNoiseDensities> dens;
  for (const auto& imu : rig.imus) dens.push_back(runner::DensitiesOf(imu.errors));

  Tally own, fixed;
  double median_sigma_deg = 0.0;
  for (int s = 0; s < seeds; ++s) {
    const uint64_t seed = sc.seed + static_cast<uint64_t>(s);
    sim::SimOptions opt;
    opt.duration_s = seconds;
    opt.imu_rate_hz = sc.imu_rate_hz;
    const sim::Motion motion = sim::MakeMotion(sc.calibration_motion, sc.screen.distance_m, seconds,
                                               sim::TrackStreamSeed(seed, 0, sim::kMotionStream));
    camera.Reset(sim::TrackStreamSeed(seed, 0, noise::kCameraStream));
    std::vector<core::Mat3> cov;
    const sim::CameraHook hook = [&](const sim::CameraFrame& f) {
      sim::CameraReading r;
      if (static_cast<int>(cov.size()) <= f.index) cov.resize(f.index + 1, core::Mat3::Zero());
      const auto pose = camera.Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
      if (pose) {
        r.valid = true;
        r.R_w_m = pose->R_w_m;
        cov[f.index] = pose->cov_rot;
      }
      return r;
    };
    const data::Track t = simulator.Simulate(motion, opt, seed, 0, hook);
    std::vector<fusion::OrientationReference> refs_own, refs_fixed;
    std::vector<double> sig;
    for (int j = 0; j < t.NumFrames(); ++j) {
      if (!t.ref_valid[j]) continue;
      const double t_imu = t.t_cam_s[j] - t.time_offset_s;
      refs_own.push_back({t_imu, t.R_w_m_ref[j], cov[j]});
      refs_fixed.push_back({t_imu, t.R_w_m_ref[j], core::Mat3::Identity() * sigma_rad * sigma_rad});
      sig.push_back(std::sqrt(cov[j].trace() / 3.0));
    }
    std::nth_element(sig.begin(), sig.begin() + sig.size() / 2, sig.end());
    median_sigma_deg += sig[sig.size() / 2] * 180.0 / M_PI / seeds;
    for (int w = 0; w < 2; ++w) {
      const fusion::StageAResult r = fusion::CalibrateStageA(t.w_meas, w == 0 ? refs_own : refs_fixed, dens);
      Tally& tally = w == 0 ? own : fixed;
      for (size_t i = 0; i < r.imus.size(); ++i) {
        if (!r.imus[i].converged) {
          std::fprintf(stderr, "seed %llu imu%zu: stage A did not converge; left out\n",
                       static_cast<unsigned long long>(seed), i);
          continue;
        }
        const core::Vec3 d = core::Log(t.calib_true[i].R_m_i.transpose() * r.imus[i].calib.R_m_i);
        tally.nees += d.dot(r.imus[i].CovR().ldlt().solve(d));
        tally.chi2 += r.imus[i].chi2_per_dof;
        ++tally.n;
      }
    }
    std::fprintf(stderr, "seed %llu done (%d frames)\n", static_cast<unsigned long long>(seed), t.NumFrames());
  }
  std::printf("scenario %s, %d seeds x %zu IMUs, %.0f s calibration track, median reference sigma %.4f deg\n",
              name.c_str(), seeds, rig.imus.size(), seconds, median_sigma_deg);
  std::printf("  per-frame covariance: mean NEES(R_m_i) %.2f (expected 3), mean chi2/dof %.3f\n",
              own.nees / own.n, own.chi2 / own.n);
  std::printf("  fixed %.3f deg:        mean NEES(R_m_i) %.2f (expected 3), mean chi2/dof %.3f\n",
              sigma_rad * 180.0 / M_PI, fixed.nees / fixed.n, fixed.chi2 / fixed.n);
  return 0;
}
