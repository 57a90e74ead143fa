// Stages B and C through the library on a dataset folder: a synthetic track written, read back
// and fused with its true calibration.
#include <gtest/gtest.h>
#include <unistd.h>

#include <cmath>
#include <filesystem>

#include "bacsim/pipeline/fuse_dataset.h"
#include "data/synthetic_track.h"

namespace bacsim::data {
namespace {

namespace fs = std::filesystem;

class FuseDatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::temp_directory_path() / ("bacsim_fuse_dataset_" + std::to_string(::getpid()));
    fs::remove_all(dir_);
    testing::SyntheticTrackOptions o;
    o.duration_s = 12.5;
    o.time_offset_s = 0.0;
    o.seed = 11;
    const Track t = testing::SyntheticTrack(o);
    DatasetRig rig;
    for (int i = 0; i < t.NumImus(); ++i) {
      DatasetImu imu;
      imu.name = t.imu_names[i];
      imu.R_m_i = t.calib_true[i].R_m_i;
      imu.C0 = t.calib_true[i].C;
      imu.gyroscope_noise_density = 1e-4;  // sensor.yaml needs its noise figures
      imu.gyroscope_random_walk = 1e-5;
      imu.accelerometer_noise_density = 4e-3;
      imu.accelerometer_random_walk = 4e-4;
      rig.imus.push_back(imu);
    }
    rig.camera.rate_hz = 30.0;
    WriteDataset(dir_.string(), t, rig, {});
    truth_ = t;
    calib_.calibs = t.calib_true;
  }
  void TearDown() override { fs::remove_all(dir_); }
  fs::path dir_;
  Track truth_;
  fusion::StageAResult calib_;
};

TEST_F(FuseDatasetTest, BiasesRecoveredAndOpenLoopErrorsSmall) {
  const Dataset ds = ReadDataset(dir_.string());
  pipeline::FuseOptions opt;
  opt.aided_s = 10.0;
  opt.open_loop_s = 2.0;
  const fusion::TrackFusionResult r = pipeline::FuseDataset(ds, calib_, opt);
  // Stage B: the constant biases of the synthetic IMUs, to a few 1e-4 rad/s.
  const auto b = r.stage_b.FinalBiases();
  ASSERT_EQ(b.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    const core::Vec3 b_true = truth_.bias_true.block<3, 1>(3 * i, 0);
    EXPECT_LT((b[i] - b_true).norm(), 5e-4) << "IMU " << i << ": " << b[i].transpose() << " vs " << b_true.transpose();
  }
  // Stage C: every method scored; at 1 s and 2 s the errors are those of white noise (< 3 mrad).
  for (const char* m : {"bac", "ave", "bac2", "oracle", "imu0", "imu1", "imu2"}) {
    ASSERT_TRUE(r.stage_c.angle_rad.count(m)) << m;
  }
  const auto& h = r.stage_c.horizons_s;
  for (size_t q = 0; q < h.size(); ++q) {
    if (std::abs(h[q] - 1.0) > 1e-9 && std::abs(h[q] - 2.0) > 1e-9) continue;
    for (const char* m : {"bac", "ave"}) {
      const double e = r.stage_c.angle_rad.at(m)[q];
      EXPECT_TRUE(std::isfinite(e));
      EXPECT_LT(e, 3e-3) << m << " at " << h[q] << " s";
    }
  }
  EXPECT_NEAR(r.t_open_s, 10.0, 1.0 / 30.0 + 1e-9);
}

TEST_F(FuseDatasetTest, BadInputIsNamed) {
  const Dataset ds = ReadDataset(dir_.string());
  fusion::StageAResult two = calib_;
  two.calibs.pop_back();
  try {
    pipeline::FuseDataset(ds, two, {});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fuse: the calibration has 2 IMUs but the track 3"), std::string::npos)
        << e.what();
  }
  pipeline::FuseOptions shortened;
  shortened.aided_s = 12.49;
  try {
    pipeline::FuseDataset(ds, calib_, shortened);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("fuse: the track ends less than 0.05 s after its aided part"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace bacsim::data
