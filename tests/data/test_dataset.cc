// Dataset writer/reader: exact round trip, clear errors for malformed or missing files.
#include <gtest/gtest.h>

#include <filesystem>
#include <fstream>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>

#include "bacsim/fusion/so3.h"
#include "bacsim/data/dataset.h"
#include "synthetic_track.h"

namespace bacsim::data {
namespace {

namespace fs = std::filesystem;

class DatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) /
           ("bacsim_dataset_" + std::to_string(::getpid()) + "_" +
            ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    testing::SyntheticTrackOptions o;
    o.duration_s = 2.0;
    o.time_offset_s = 0.004;
    o.seed = 3;
    track_ = testing::SyntheticTrack(o);
    for (int i = 0; i < track_.NumImus(); ++i) {
      DatasetImu imu;
      imu.name = track_.imu_names[i];
      imu.R_m_i = track_.calib_true[i].R_m_i;
      imu.C0 = track_.calib_true[i].C;
      imu.position_m = Eigen::Vector3d(0.01 * i, -0.02, 0.003 * i);
      rig_.imus.push_back(imu);
    }
    DatasetCamera& c = rig_.camera;
    c.width_px = 640;
    c.height_px = 480;
    c.fovy_deg = 42.5;
    c.fx_px = c.fy_px = 0.5 * 480 / std::tan(0.5 * 42.5 * M_PI / 180.0);
    c.cx_px = 320;
    c.cy_px = 240;
    c.rate_hz = 30;
    c.time_offset_s = 0.004;
    for (size_t j = 0; j < track_.ref_valid.size(); j += 5) {
      track_.ref_valid[j] = false;
      track_.R_w_m_ref[j] = Eigen::Matrix3d::Identity();
    }
    DatasetWriteOptions w;
    w.seed = 3;
    WriteDataset(dir_.string(), track_, rig_, w);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }
  // Replaces line `line` (1-based) of a file.
  void EditLine(const fs::path& p, int line, const std::string& text) {
    std::ifstream in(p);
    std::stringstream out;
    std::string l;
    for (int n = 1; std::getline(in, l); ++n) out << (n == line ? text : l) << "\n";
    in.close();
    std::ofstream(p) << out.str();
  }
  std::string ReadError() {
    try {
      ReadDataset(dir_.string());
    } catch (const std::runtime_error& e) {
      return e.what();
    }
    return "";
  }

  fs::path dir_;
  DatasetRig rig_;
  Track track_;
};

TEST_F(DatasetTest, RoundTripIsExactToWrittenPrecision) {
  const Dataset ds = ReadDataset(dir_.string());
  const Track& r = ds.track;
  ASSERT_EQ(r.imu_names, track_.imu_names);
  ASSERT_EQ(r.NumImuSamples(), track_.NumImuSamples());
  ASSERT_EQ(r.NumFrames(), track_.NumFrames());
  EXPECT_EQ(ds.seed, 3u);
  EXPECT_DOUBLE_EQ(ds.camera.time_offset_s, 0.004);
  EXPECT_EQ(ds.camera.width_px, rig_.camera.width_px);
  EXPECT_NEAR(ds.camera.fy_px, 0.5 * 480 / std::tan(0.5 * 42.5 * M_PI / 180.0), 1e-9);
  // Numbers with 17 digits survive bit for bit; times to the nanosecond.
  EXPECT_EQ((r.w_meas.w - track_.w_meas.w).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.w_true.w - track_.w_true.w).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.f_true - track_.f_true).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.bias_true - track_.bias_true).cwiseAbs().maxCoeff(), 0.0);
  for (int i = 0; i < r.NumImus(); ++i) {
    EXPECT_EQ(r.calib_true[i].R_m_i, track_.calib_true[i].R_m_i);
    EXPECT_EQ(r.calib_true[i].C, track_.calib_true[i].C);
    EXPECT_EQ(ds.imu_positions_m[i], rig_.imus[i].position_m);
    for (int k = 0; k < r.NumImuSamples(); k += 37) EXPECT_EQ(r.C_true[i][k], track_.C_true[i][k]);
  }
  for (int k = 0; k < r.NumImuSamples(); ++k) {
    ASSERT_NEAR(r.t_imu_s[k], track_.t_imu_s[k], 0.5e-9 + 1e-15);
    // Orientations go through unit quaternions: exact up to the rounding of that conversion.
    ASSERT_LT(fusion::AngleBetween(r.R_w_m[k], track_.R_w_m[k]), 1e-14);
    ASSERT_EQ(r.p_w_m[k], track_.p_w_m[k]);
  }
  for (int j = 0; j < r.NumFrames(); ++j) {
    ASSERT_NEAR(r.t_cam_s[j], track_.t_cam_s[j], 0.5e-9 + 1e-15);
    ASSERT_NEAR(r.t_cam_exposure_s[j], track_.t_cam_exposure_s[j], 0.5e-9 + 1e-15);
    ASSERT_EQ(r.ref_valid[j], track_.ref_valid[j]);
    ASSERT_LT(fusion::AngleBetween(r.R_w_m_ref[j], track_.R_w_m_ref[j]), 1e-14);
    ASSERT_LT(fusion::AngleBetween(r.R_w_m_cam[j], track_.R_w_m_cam[j]), 1e-14);
    ASSERT_EQ(ds.frame_files[j], FrameFileName(track_.t_cam_s[j]));
  }
  // EuRoC header and TUM files exist.
  std::ifstream imu(dir_ / "imu1" / "data.csv");
  std::string header;
  std::getline(imu, header);
  EXPECT_EQ(header, "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]");
  EXPECT_TRUE(fs::exists(dir_ / "groundtruth.tum"));
  EXPECT_TRUE(fs::exists(dir_ / "camera.tum"));
}

TEST_F(DatasetTest, MalformedRowNamesFileAndLine) {
  const fs::path p = dir_ / "imu2" / "data.csv";
  EditLine(p, 5, "12345,0.1,0.2");
  std::string msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ":5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected 4 columns, got 3"), std::string::npos) << msg;

  EditLine(p, 5, "abc,0.1,0.2,0.3");
  msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ":5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("timestamp 'abc'"), std::string::npos) << msg;
}

TEST_F(DatasetTest, BadNumberAndTimestampMismatch) {
  const fs::path p = dir_ / "imu1" / "true.csv";
  std::ifstream in(p);
  std::string l1, l2, l3;
  std::getline(in, l1);
  std::getline(in, l2);
  std::getline(in, l3);
  in.close();
  std::string bad = l3;
  bad.replace(bad.find(',') + 1, 0, "x");  // column 2 becomes "x<number>"
  EditLine(p, 3, bad);
  std::string msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ":3: column 2"), std::string::npos) << msg;

  EditLine(p, 3, l3);
  const fs::path q = dir_ / "cam0" / "poses.csv";
  EditLine(q, 4, "1,1,1,0,0,0");
  msg = ReadError();
  EXPECT_NE(msg.find(q.string() + ":4: timestamp 1 differs"), std::string::npos) << msg;
}

TEST_F(DatasetTest, MissingFileIsNamed) {
  fs::remove(dir_ / "cam0" / "truth.csv");
  std::string msg = ReadError();
  EXPECT_NE(msg.find((dir_ / "cam0" / "truth.csv").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
  fs::remove(dir_ / "dataset.yaml");
  msg = ReadError();
  EXPECT_NE(msg.find("dataset.yaml"), std::string::npos) << msg;
  EXPECT_THROW(ReadDataset("/nonexistent/bacsim"), std::runtime_error);
}

TEST_F(DatasetTest, YamlErrorsNameTheKey) {
  std::ofstream(dir_ / "dataset.yaml") << "seed: 1\nimu_rate_hz: 342\nframes: false\n";
  const std::string msg = ReadError();
  EXPECT_NE(msg.find("dataset.yaml"), std::string::npos) << msg;
  EXPECT_NE(msg.find("'imus'"), std::string::npos) << msg;
}

TEST_F(DatasetTest, UnwritableOutputFolder) {
  if (::geteuid() == 0) {
    // root ignores permissions: a path through a regular file cannot be created by anyone.
    const fs::path file = dir_ / "plain_file";
    std::ofstream(file) << "x";
    try {
      WriteDataset((file / "out").string(), track_, rig_, {});
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("cannot create output folder"), std::string::npos)
          << e.what();
    }
    return;
  }
  const fs::path ro = dir_ / "readonly";
  fs::create_directories(ro);
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  EXPECT_THROW(WriteDataset((ro / "out").string(), track_, rig_, {}), std::runtime_error);
  EXPECT_THROW(PrepareDatasetDir(ro.string(), false), std::runtime_error);
  fs::permissions(ro, fs::perms::owner_all);
}

TEST_F(DatasetTest, RigThatDisagreesWithTheTrackIsNamed) {
  DatasetRig fewer = rig_;
  fewer.imus.pop_back();
  try {
    WriteDataset((dir_ / "fewer").string(), track_, fewer, {});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rig has 2 IMUs, track 3"), std::string::npos) << e.what();
  }
  DatasetRig renamed = rig_;
  renamed.imus[1].name = "other";
  try {
    WriteDataset((dir_ / "renamed").string(), track_, renamed, {});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rig IMU 1 is 'other', track IMU '" + track_.imu_names[1] + "'"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace bacsim::data
