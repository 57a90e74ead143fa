// Stage A end to end: the simulator's calibration track, rendered and measured by the AprilTag
// camera pipeline, calibrated by Ceres; the recovered C_i and R_m_i are compared with the truth.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cstdio>
#include <filesystem>

#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/data/calibration_io.h"
#include "bacsim/noise/imu_error_params.h"

namespace bsc = bacsim::scenario;
namespace brn = bacsim::runner;
namespace bf = bacsim::fusion;
namespace bc = bacsim::core;
namespace fs = std::filesystem;

// Stochastic errors only (white noise, bias random walk) plus constant scale and cross-axis errors
// of about 1 %: with camera references (~0.05 deg per frame) stage A must recover R_m_i within
// 0.05 deg and each element of C within 1e-3 (the targets for camera-like references).
TEST(CalibrationEndToEnd, RenderedCameraRecoversMountingAndScale) {
  bsc::Scenario s = bsc::LoadScenario(bsc::FindScenarioFile("white"));
  const std::vector<bc::Vec3> scale = {bc::Vec3(0.011, -0.007, 0.014), bc::Vec3(-0.009, 0.012, 0.006),
                                       bc::Vec3(0.005, 0.009, -0.012)};
  const std::vector<bc::Vec3> cross = {bc::Vec3(0.006, -0.004, 0.009), bc::Vec3(-0.005, 0.008, -0.003),
                                       bc::Vec3(0.007, 0.003, -0.006)};
  for (size_t i = 0; i < s.imus.size(); ++i)
    s.imus[i].errors.C = bacsim::noise::CFromScaleAndCrossAxis(scale[i], cross[i]);
  s.protocol.tracks = 1;
  s.protocol.aided_s = 2.0;
  s.protocol.open_loop_s = 0.5;
  s.protocol.calibration_s = 30.0;
  const fs::path out = fs::temp_directory_path() / ("bacsim_test_calibration_e2e_" + std::to_string(::getpid()));
  fs::remove_all(out);
  brn::RunOptions o;
  o.out_dir = out.string();
  o.progress = false;
  brn::RunExperiment(s, o);
  const bf::StageAResult a = bacsim::data::ReadCalibrationYaml((out / "calib.yaml").string());
  ASSERT_EQ(a.calibs.size(), s.imus.size());
  for (size_t i = 0; i < s.imus.size(); ++i) {
    const bf::GyroCalibration truth = s.imus[i].TrueCalibration();
    const double angle_deg = bc::AngleBetween(a.calibs[i].R_m_i, truth.R_m_i) * 180.0 / M_PI;
    const double dC = (a.calibs[i].C - truth.C).cwiseAbs().maxCoeff();
    std::printf("imu%zu: R_m_i error %.4f deg, max |dC| %.2e, R_m_i 1-sigma %.4f deg\n", i, angle_deg, dC,
                a.imus[i].sigma_R_m_i_rad.maxCoeff() * 180.0 / M_PI);
    EXPECT_LT(angle_deg, 0.05) << "imu " << i + 1;
    EXPECT_LT(dC, 1e-3) << "imu " << i + 1 << "\nC =\n" << a.calibs[i].C << "\ntrue C =\n" << truth.C;
    EXPECT_TRUE(a.imus[i].unobservable.empty()) << "imu " << i + 1;
  }
  fs::remove_all(out);
}
