// The rendered camera's stated frame covariance means what it says: over a long rendered track
// (the white scenario's rig and camera, a seed and motion other than the 30 s paper track the
// frame covariance was first checked on; the border-line model, factor 1), the mean NEES of the measured frames'
// rotation against the simulator's exact exposure pose lies within 20 % of its 3 degrees of freedom.
#include <gtest/gtest.h>

#include <unistd.h>

#include <cmath>
#include <filesystem>
#include <string>
#include <vector>

#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "bacsim/core/so3.h"
#include "bacsim/sim/camera_reference.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/rig_model.h"
#include "bacsim/sim/tag_board.h"

namespace {

using namespace bacsim;  // NOLINT: test-local shorthand

TEST(RenderedFrameCovariance, MeanNeesIsItsDegreesOfFreedom) {
  const scenario::Scenario sc =
      scenario::LoadScenario(std::string(BACSIM_SOURCE_DIR) + "/experiments/scenarios/white.yaml");
  ASSERT_TRUE(sc.camera.render);
  const double seconds = 40.0;  // 1200 frames
  const uint64_t seed = 7;
  const sim::RigSpec rig = runner::RigOf(sc);
  const sim::TagBoard board = sim::MakeTagBoard(sc.screen);
  const std::string texture =
      (std::filesystem::temp_directory_path() / ("bacsim_test_frame_nees_" + std::to_string(::getpid()) + ".png"))
          .string();
  const sim::ScreenModel screen = sim::MakeScreenModel(board, texture);
  sim::RigSimulator simulator(rig, screen);
  sim::CameraReference camera(simulator.mujoco().model(), sc.camera, board, 0);
  sim::SimOptions opt;
  opt.duration_s = seconds;
  opt.imu_rate_hz = sc.imu_rate_hz;
  const sim::Motion motion =
      sim::MakeMotion(sc.motion, sc.screen.distance_m, seconds, sim::TrackStreamSeed(seed, 0, sim::kMotionStream));
  camera.Reset(sim::TrackStreamSeed(seed, 0, noise::kCameraStream));
  double sum = 0.0;
  int n = 0;
  const sim::CameraHook hook = [&](const sim::CameraFrame& f) {
    sim::CameraReading r;
    const auto pose = camera.Measure(f.data, f.t_exposure_s, static_cast<uint64_t>(f.index));
    if (!pose) return r;
    r.valid = true;
    r.R_w_m = pose->R_w_m;
    const core::Vec3 d = core::Log(f.R_w_m.transpose() * pose->R_w_m);
    sum += d.dot(pose->cov_rot.ldlt().solve(d));
    ++n;
    return r;
  };
  simulator.Simulate(motion, opt, seed, 0, hook);
  std::filesystem::remove(texture);
  ASSERT_GT(n, 1000);
  const double mean = sum / n;
  std::printf("mean frame NEES %.3f over %d frames (3 expected)\n", mean, n);
  EXPECT_GT(mean, 0.8 * 3.0);
  EXPECT_LT(mean, 1.2 * 3.0);
}

}  // namespace
