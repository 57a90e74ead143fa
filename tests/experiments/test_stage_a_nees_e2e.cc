// Stage A's stated uncertainty means what it says on rendered data: over seeds of the `white`
// scenario's calibration track (its own 60 s, rendered camera, board-pose frame covariance, the
// true camera-IMU offset), the mean NEES of each IMU's R_m_i (3 dof), C (6) and the joint 9
// against the simulator's truth lie within 20 % of their degrees of freedom, widened by the Monte
// Carlo error of this test's 6 seeds x 3 IMUs = 18 values. The 20-seed measurement is
// bench/bench_reference_nees.cc (docs/reference-weighting.md: 3.35 / 5.96 / 9.50).
#include <gtest/gtest.h>

#include <Eigen/Core>

#include <unistd.h>

#include <cmath>
#include <cstdio>
#include <filesystem>
#include <string>
#include <vector>

#include "bacsim/data/stage_a_target.h"
#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/stage_a_nees.h"
#include "bacsim/core/so3.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"

namespace {

using namespace bacsim;  // NOLINT: test-local shorthand

TEST(StageANees, RenderedWhiteCalibrationIsConsistent) {
  const scenario::Scenario sc =
      scenario::LoadScenario(std::string(BACSIM_SOURCE_DIR) + "/experiments/scenarios/white.yaml");
  ASSERT_TRUE(sc.camera.render);
  const double seconds = sc.protocol.calibration_s;
  ASSERT_EQ(seconds, 60.0);
  const sim::RigSpec rig = runner::RigOf(sc);
  const sim::TagBoard board = sim::MakeTagBoard(sc.screen);
  const std::string texture =
      (std::filesystem::temp_directory_path() / ("bacsim_test_stage_a_nees_" + std::to_string(::getpid()) + ".png"))
          .string();
  const sim::ScreenModel screen = sim::MakeScreenModel(board, texture);
  sim::RigSimulator simulator(rig, screen);
  sim::CameraReference camera(simulator.mujoco().model(), sc.camera, board, 0);
  std::vector<fusion::ImuNoiseDensities> dens;
  for (const auto& imu : rig.imus) dens.push_back(runner::DensitiesOf(imu.errors));
  double sum_R = 0.0, sum_C = 0.0, sum_joint = 0.0, sum_info_R = 0.0;
  Eigen::Matrix<double, 9, 1> sum_z = Eigen::Matrix<double, 9, 1>::Zero();  // errors / their sigmas
  int n = 0;
  for (uint64_t seed = 101; seed < 107; ++seed) {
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
    std::vector<fusion::OrientationReference> refs;
    for (int j = 0; j < t.NumFrames(); ++j)
      if (t.ref_valid[j]) refs.push_back({t.t_cam_s[j] - t.time_offset_s, t.R_w_m_ref[j], cov[j]});
    double tb = 0.0, te = 0.0;
    data::ReferenceSpan(t, &tb, &te);
    const std::vector<fusion::CalibrationTarget> targets = data::ConstantCTargets(t, tb, te);
    const fusion::StageAResult r = fusion::CalibrateStageA(t.w_meas, refs, dens);
    for (size_t i = 0; i < r.imus.size(); ++i) {
      const fusion::StageAImu& m = r.imus[i];
      ASSERT_TRUE(m.converged);
      ASSERT_EQ(m.model, fusion::CovarianceModel::kSandwich);
      const fusion::StageANees e = fusion::NeesOf(m, targets[i]);
      sum_R += e.R_m_i;
      sum_info_R += e.R_m_i_information;
      sum_C += e.C;
      sum_joint += e.joint;
      sum_z += e.z;
      ++n;
    }
  }
  std::filesystem::remove(texture);
  ASSERT_EQ(n, 18);
  const double R = sum_R / n, C = sum_C / n, joint = sum_joint / n;
  std::printf(
      "white, 6 seeds x 3 IMUs, %.0f s: mean NEES R_m_i %.2f (3; information %.2f), C %.2f (6), joint %.2f (9)\n",
      seconds, R, sum_info_R / n, C, joint);
  // Bounds: 20 % of the dof plus two standard errors of an 18-value mean of chi2(k) values,
  // 2 sqrt(2 k / 18) (R_m_i 1.15, C 1.63, joint 2.0). Before stage A integrated the rates by the
  // cubic (StageAOptions::cubic_rates), C's NEES over 20 seeds was 7.92 (the trapezoid rule's
  // shrinking of the increments biased C(2,2) by +1.3 sigma). These seeds measured (2026-12-24)
  // R_m_i 3.65 (information 3.53), C 6.91, joint 9.98; largest mean error / sigma C(2,0) -0.46.
  // 79 s under ctest on 2 cores at a load average of 18 (330 s beside a build); rendering is most of it.
  EXPECT_NEAR(R, 3.0, 0.2 * 3.0 + 1.15);
  EXPECT_NEAR(C, 6.0, 0.2 * 6.0 + 1.63);
  EXPECT_NEAR(joint, 9.0, 0.2 * 9.0 + 2.0);
  // No bias: each parameter's mean standardised error within 3 standard errors (3 / sqrt(18)) of
  // 0. The trapezoid rule's C(2,2) bias was +1.35 over 20 seeds.
  for (int k = 0; k < 9; ++k) {
    std::printf("  %s: mean error / sigma %+.2f\n", fusion::CalibParamName(k), sum_z(k) / n);
    EXPECT_LT(std::abs(sum_z(k) / n), 3.0 / std::sqrt(18.0)) << fusion::CalibParamName(k);
  }
}

}  // namespace
