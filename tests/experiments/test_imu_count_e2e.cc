// The runner end to end with the fewest (2) and the most (16) IMUs the rig model holds: a short run
// through the real MuJoCo, OSMesa, AprilTag and Ceres path.
#include <gtest/gtest.h>

#include <filesystem>

#include "bacsim/runner/runner.h"
#include "bacsim/scenario/scenario.h"
#include "common/temp_path.h"

namespace bsc = bacsim::scenario;
namespace brn = bacsim::runner;
namespace fs = std::filesystem;

namespace {

// The paper scenario with n IMUs: the paper's three error models and mountings cycled, each copy
// turned and moved a little more, so that no two IMUs are alike.
bsc::Scenario WithImus(int n) {
  bsc::Scenario s = bsc::LoadScenario(bsc::FindScenarioFile("paper"));
  const std::vector<bsc::ScenarioImu> paper = s.imus;
  s.imus.clear();
  for (int k = 0; k < n; ++k) {
    bsc::ScenarioImu imu = paper[k % paper.size()];
    imu.name = "imu" + std::to_string(k);
    imu.mounting_rpy_deg += Eigen::Vector3d(0.7, -0.4, 1.1) * (k / 3);
    imu.position_m += Eigen::Vector3d(0.004, -0.003, 0.002) * (k / 3);
    s.imus.push_back(imu);
  }
  s.protocol.tracks = 2;
  s.protocol.aided_s = 3.0;
  s.protocol.open_loop_s = 1.0;
  s.protocol.calibration_s = 12.0;
  s.protocol.bac2_imus = {0, 1};
  return s;
}

}  // namespace

TEST(ImuCount, TwoAndSixteenImusRunEndToEnd) {
  for (int n : {2, 16}) {
    const bsc::Scenario s = WithImus(n);
    const fs::path out = bacsim::testutil::TempPath("bacsim_test_imus_" + std::to_string(n));
    fs::remove_all(out);
    brn::RunOptions o;
    o.out_dir = out.string();
    o.threads = 2;
    o.progress = false;
    const brn::RunResult r = brn::RunExperiment(s, o);
    EXPECT_EQ(r.tracks_run, 2) << n;
    EXPECT_EQ(r.summary.tracks_included, 2) << n;
    // BAC and AVE fuse all IMUs, and every IMU is scored on its own (the methods besides the
    // fused ones); each starts from zero error and drifts.
    for (const char* m : {"bac", "ave"}) ASSERT_NE(r.summary.Find(m), nullptr) << m << ", " << n << " IMUs";
    int singles = 0;
    for (const auto& ms : r.summary.methods) {
      EXPECT_LT(ms.horizons.front().mean_rad, 1e-9) << ms.method;
      EXPECT_GT(ms.horizons.back().mean_rad, 1e-5) << ms.method;
      singles += ms.method.rfind("imu", 0) == 0;
    }
    EXPECT_EQ(singles, n);
    fs::remove_all(out);
  }
}
