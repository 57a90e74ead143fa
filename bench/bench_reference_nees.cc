// Consistency of stage A's stated uncertainty: over S seeds of a scenario's calibration track
// (rendered camera, true camera-IMU offset), the NEES of each IMU's calibration,
//   NEES = d^T Cov^-1 d,   d = (C - C_target lower triangle, Log(R_m_i,true^T R_m_i,est)),
// of R_m_i (3 dof), of C (6: stage A's lower-triangular C) and of the joint 9, whose means are 3,
// 6 and 9 when the reported covariance is right, and the chi2/dof of the fit. C_target is the
// constant C the track supports (data::ConstantCTargets; the true C where it is constant).
// Frames weighted by their board-pose covariance (what the dataset carries) with stage A's
// covariance models: the information I^-1, the sandwich with the bandwidth from the data, and
// the sandwich with a few fixed bandwidths; and one fixed sigma for every frame (information and
// sandwich). Each line: mean NEES +- its standard error over the IMUs x seeds.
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

#include "bacsim/data/stage_a_target.h"
#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/stage_a_nees.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"

namespace {

using namespace bacsim;  // NOLINT: bench-local shorthand

struct Tally {
  std::string name;
  fusion::StageAOptions options;
  bool fixed = false;
  std::vector<double> nees_R, nees_C, nees_joint, chi2, bandwidth;
};

void MeanSe(const std::vector<double>& v, double* mean, double* se) {
  double m = 0.0, q = 0.0;
  for (double x : v) m += x;
  m /= static_cast<double>(v.size());
  for (double x : v) q += (x - m) * (x - m);
  *mean = m;
  *se = v.size() > 1 ? std::sqrt(q / static_cast<double>(v.size() - 1) / static_cast<double>(v.size())) : 0.0;
}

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

  std::vector<Tally> tallies;
  const auto add = [&](const std::string& n, fusion::CovarianceModel model, int bandwidth, bool fixed) {
    Tally t;
    t.name = n;
    t.options.model = model;
    t.options.hac_bandwidth = bandwidth;
    t.fixed = fixed;
    tallies.push_back(t);
  };
  add("board pose, information", fusion::CovarianceModel::kInformation, 0, false);
  add("board pose, sandwich L auto", fusion::CovarianceModel::kSandwich, 0, false);
  for (int L : {5, 30}) add("board pose, sandwich L " + std::to_string(L), fusion::CovarianceModel::kSandwich, L, false);
  add("fixed sigma, information", fusion::CovarianceModel::kInformation, 0, true);
  add("fixed sigma, sandwich L auto", fusion::CovarianceModel::kSandwich, 0, true);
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
    double tb = 0.0, te = 0.0;
    data::ReferenceSpan(t, &tb, &te);
    const std::vector<fusion::CalibrationTarget> targets = data::ConstantCTargets(t, tb, te);
    for (Tally& tally : tallies) {
      const fusion::StageAResult r = fusion::CalibrateStageA(t.w_meas, tally.fixed ? refs_fixed : refs_own, dens,
                                                             tally.options);
      for (size_t i = 0; i < r.imus.size(); ++i) {
        const fusion::StageAImu& m = r.imus[i];
        if (!m.converged) {
          std::fprintf(stderr, "seed %llu imu%zu: stage A did not converge; left out\n",
                       static_cast<unsigned long long>(seed), i);
          continue;
        }
        const fusion::StageANees e = fusion::NeesOf(m, targets[i]);
        tally.nees_R.push_back(e.R_m_i);
        tally.nees_C.push_back(e.C);
        tally.nees_joint.push_back(e.joint);
        tally.chi2.push_back(m.chi2_per_dof);
        tally.bandwidth.push_back(m.hac_bandwidth);
      }
    }
    std::fprintf(stderr, "seed %llu done (%d frames)\n", static_cast<unsigned long long>(seed), t.NumFrames());
  }
  std::printf("scenario %s, %d seeds x %zu IMUs, %.0f s calibration track, median reference sigma %.4f deg\n",
              name.c_str(), seeds, rig.imus.size(), seconds, median_sigma_deg);
  for (const Tally& tally : tallies) {
    double r, r_se, c, c_se, j, j_se, x, x_se, l, l_se;
    MeanSe(tally.nees_R, &r, &r_se);
    MeanSe(tally.nees_C, &c, &c_se);
    MeanSe(tally.nees_joint, &j, &j_se);
    MeanSe(tally.chi2, &x, &x_se);
    MeanSe(tally.bandwidth, &l, &l_se);
    std::printf("  %-30s NEES R_m_i %6.2f +- %.2f (3)  C %6.2f +- %.2f (6)  joint %6.2f +- %.2f (9)  chi2/dof %.3f  L %.1f  (n %zu)\n",
                tally.name.c_str(), r, r_se, c, c_se, j, j_se, x, l, tally.nees_R.size());
  }
  std::printf("  (fixed sigma: %.3f deg per axis)\n", sigma_rad * 180.0 / M_PI);
  return 0;
}
