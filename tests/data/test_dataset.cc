// Dataset writer/reader: the mav0/ layout, exact round trip, clear errors for malformed or missing
// files. A synthetic track (no simulator); the accelerometer columns are given.
#include <gtest/gtest.h>

#include <cmath>
#include <filesystem>
#include <fstream>
#include <functional>
#include <sstream>
#include <sys/stat.h>
#include <unistd.h>
#include <yaml-cpp/yaml.h>

#include "bacsim/data/dataset.h"
#include "bacsim/data/recording.h"
#include "bacsim/core/so3.h"
#include "synthetic_track.h"

namespace bacsim::data {
namespace {

namespace fs = std::filesystem;

DatasetRig RigFor(const Track& t) {
  DatasetRig rig;
  for (int i = 0; i < t.NumImus(); ++i) {
    DatasetImu imu;
    imu.name = t.imu_names[i];
    imu.R_m_i = t.calib_true[i].R_m_i;
    imu.C0 = t.calib_true[i].C;
    imu.position_m = Eigen::Vector3d(0.01 * i, -0.02, 0.003 * i);
    imu.gyroscope_noise_density = 1e-4 * (i + 1);
    imu.gyroscope_random_walk = 1e-5;
    imu.accelerometer_noise_density = 4e-3;
    imu.accelerometer_random_walk = 4e-4;
    rig.imus.push_back(imu);
  }
  DatasetCamera& c = rig.camera;
  c.width_px = 640;
  c.height_px = 480;
  c.fovy_deg = 42.5;
  c.fx_px = c.fy_px = 0.5 * 480 / std::tan(0.5 * 42.5 * M_PI / 180.0);
  c.cx_px = 320;
  c.cy_px = 240;
  c.rate_hz = 30;
  c.time_offset_s = 0.004;
  return rig;
}

DatasetWriteOptions OptionsFor(const Track& t) {
  DatasetWriteOptions w;
  w.seed = 3;
  w.track = 1;
  const int n = t.NumImus(), K = t.NumImuSamples();
  w.a_meas.resize(3 * n, K);
  w.a_bias.resize(3 * n, K);
  for (int r = 0; r < 3 * n; ++r)
    for (int k = 0; k < K; ++k) {
      w.a_meas(r, k) = (r % 3 == 2 ? 9.81 : 0.0) + 0.01 * std::sin(0.1 * k + r);
      w.a_bias(r, k) = 1e-3 * r + 1e-6 * k;
    }
  for (int j = 0; j < t.NumFrames(); ++j) {
    Eigen::Matrix3d S;
    S << 4.0, 0.5, -0.25, 0.5, 3.0, 0.125, -0.25, 0.125, 2.0;
    w.ref_cov.push_back(S * 1e-9 * (1 + j % 3));
  }
  return w;
}

class DatasetTest : public ::testing::Test {
 protected:
  void SetUp() override {
    dir_ = fs::path(::testing::TempDir()) / ("bacsim_dataset_" + std::to_string(::getpid()) + "_" +
                                             ::testing::UnitTest::GetInstance()->current_test_info()->name());
    fs::remove_all(dir_);
    testing::SyntheticTrackOptions o;
    o.duration_s = 2.0;
    o.time_offset_s = 0.004;
    o.seed = 3;
    track_ = testing::SyntheticTrack(o);
    rig_ = RigFor(track_);
    for (size_t j = 0; j < track_.ref_valid.size(); j += 5) {
      track_.ref_valid[j] = false;
      track_.R_w_m_ref[j] = Eigen::Matrix3d::Identity();
    }
    options_ = OptionsFor(track_);
    WriteDataset(dir_.string(), track_, rig_, options_);
  }
  void TearDown() override {
    std::error_code ec;
    fs::permissions(dir_, fs::perms::owner_all, fs::perm_options::add, ec);
    fs::remove_all(dir_, ec);
  }
  fs::path Mav0() const { return dir_ / "mav0"; }
  // Rewrites a file line by line: line n (1-based) becomes edit(n, line).
  void RewriteLines(const fs::path& p, const std::function<std::string(int, const std::string&)>& edit) {
    std::ifstream in(p);
    std::stringstream out;
    std::string l;
    for (int n = 1; std::getline(in, l); ++n) out << edit(n, l) << "\n";
    in.close();
    std::ofstream(p) << out.str();
  }
  // Replaces line `line` (1-based) of a file.
  void EditLine(const fs::path& p, int line, const std::string& text) {
    RewriteLines(p, [&](int n, const std::string& l) { return n == line ? text : l; });
  }
  // Replaces every row of a CSV file but its header line by edit(row).
  void EditRows(const fs::path& p, const std::function<std::string(const std::string&)>& edit) {
    RewriteLines(p, [&](int n, const std::string& l) { return n == 1 ? l : edit(l); });
  }
  std::string Line(const fs::path& p, int line) {
    std::ifstream in(p);
    std::string l;
    for (int n = 1; std::getline(in, l); ++n)
      if (n == line) return l;
    return "";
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
  DatasetWriteOptions options_;
};

TEST_F(DatasetTest, RoundTripIsExactToWrittenPrecision) {
  const Dataset ds = ReadDataset(dir_.string());
  const Track& r = ds.track;
  ASSERT_EQ(r.imu_names, track_.imu_names);
  ASSERT_EQ(r.NumImuSamples(), track_.NumImuSamples());
  ASSERT_EQ(r.NumFrames(), track_.NumFrames());
  EXPECT_EQ(ds.seed, 3u);
  EXPECT_EQ(ds.track_index, 1u);
  EXPECT_EQ(ds.epoch_ns, kDefaultEpochNs);
  EXPECT_DOUBLE_EQ(ds.camera.time_offset_s, 0.004);
  EXPECT_EQ(ds.camera.width_px, rig_.camera.width_px);
  EXPECT_NEAR(ds.camera.fy_px, 0.5 * 480 / std::tan(0.5 * 42.5 * M_PI / 180.0), 1e-9);
  EXPECT_EQ(ds.camera.rate_hz, rig_.camera.rate_hz);
  EXPECT_EQ((ds.a_meas - options_.a_meas).cwiseAbs().maxCoeff(), 0.0);
  // Numbers with 17 digits survive bit for bit; times to the nanosecond.
  EXPECT_EQ((r.w_meas.w - track_.w_meas.w).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.w_true.w - track_.w_true.w).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.f_true - track_.f_true).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((r.bias_true - track_.bias_true).cwiseAbs().maxCoeff(), 0.0);
  ASSERT_EQ(ds.imu_sensors.size(), rig_.imus.size());
  for (int i = 0; i < r.NumImus(); ++i) {
    EXPECT_EQ(r.calib_true[i].R_m_i, track_.calib_true[i].R_m_i);
    EXPECT_EQ(r.calib_true[i].C, track_.calib_true[i].C);
    EXPECT_EQ(ds.imu_positions_m[i], rig_.imus[i].position_m);
    EXPECT_EQ(ds.imu_sensors[i].R_b_s, rig_.imus[i].R_m_i);
    EXPECT_EQ(ds.imu_sensors[i].gyroscope_noise_density, rig_.imus[i].gyroscope_noise_density);
    EXPECT_EQ(ds.imu_sensors[i].accelerometer_noise_density, rig_.imus[i].accelerometer_noise_density);
    for (int k = 0; k < r.NumImuSamples(); k += 37) EXPECT_EQ(r.C_true[i][k], track_.C_true[i][k]);
  }
  for (int k = 0; k < r.NumImuSamples(); ++k) {
    ASSERT_NEAR(r.t_imu_s[k], track_.t_imu_s[k], 0.5e-9 + 1e-15);
    // Orientations go through unit quaternions: exact up to the rounding of that conversion.
    ASSERT_LT(core::AngleBetween(r.R_w_m[k], track_.R_w_m[k]), 1e-14);
    ASSERT_EQ(r.p_w_m[k], track_.p_w_m[k]);
  }
  const std::vector<Eigen::Matrix3d> cov = FrameCovariances(ds, 0.01);
  ASSERT_EQ(static_cast<int>(cov.size()), r.NumFrames());
  for (int j = 0; j < r.NumFrames(); ++j) {
    ASSERT_NEAR(r.t_cam_s[j], track_.t_cam_s[j], 0.5e-9 + 1e-15);
    ASSERT_NEAR(r.t_cam_exposure_s[j], track_.t_cam_exposure_s[j], 0.5e-9 + 1e-15);
    ASSERT_EQ(r.ref_valid[j], track_.ref_valid[j]);
    ASSERT_EQ(ds.ref_has_cov[j], track_.ref_valid[j]);
    if (r.ref_valid[j]) {
      ASSERT_LT(core::AngleBetween(r.R_w_m_ref[j], track_.R_w_m_ref[j]), 1e-14);
      ASSERT_EQ(ds.ref_cov[j], options_.ref_cov[j]);
      ASSERT_EQ(cov[j], options_.ref_cov[j]);
    } else {
      // No reference row: the default sigma.
      ASSERT_EQ(cov[j], Eigen::Matrix3d::Identity() * 1e-4);
    }
    ASSERT_LT(core::AngleBetween(r.R_w_m_cam[j], track_.R_w_m_cam[j]), 1e-14);
    ASSERT_EQ(ds.frame_files[j], FrameFileName(track_.t_cam_s[j]));
  }
  EXPECT_TRUE(fs::exists(dir_ / "groundtruth.tum"));
  EXPECT_TRUE(fs::exists(dir_ / "attitude0.tum"));
  EXPECT_TRUE(fs::exists(Mav0() / "body.yaml"));
}

TEST_F(DatasetTest, EurocLayoutHeadersAndAbsoluteStamps) {
  for (int i = 0; i < track_.NumImus(); ++i) {
    const fs::path p = Mav0() / ("imu" + std::to_string(i)) / "data.csv";
    std::ifstream imu(p);
    std::string line;
    std::getline(imu, line);
    EXPECT_EQ(line,
              "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1],"
              "a_RS_S_x [m s^-2],a_RS_S_y [m s^-2],a_RS_S_z [m s^-2]");
    long long prev = 0;
    int rows = 0;
    while (std::getline(imu, line)) {
      const long long ns = std::stoll(line.substr(0, line.find(',')));
      ASSERT_EQ(line.find(','), 19u) << "19-digit stamps: " << line;
      ASSERT_GT(ns, prev);
      ASSERT_GE(ns, kDefaultEpochNs);
      prev = ns;
      ++rows;
    }
    EXPECT_EQ(rows, track_.NumImuSamples());
  }
  EXPECT_EQ(Line(Mav0() / "attitude0" / "data.csv", 1),
            "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],cov_xx [rad^2],cov_xy [rad^2],"
            "cov_xz [rad^2],cov_yy [rad^2],cov_yz [rad^2],cov_zz [rad^2]");
  // Ground truth: EuRoC's 17 columns, velocity close to the true motion's.
  const std::string gt = Line(Mav0() / "state_groundtruth_estimate0" / "data.csv", 100);
  EXPECT_EQ(std::count(gt.begin(), gt.end(), ','), 16);
  const YAML::Node cam = YAML::LoadFile((Mav0() / "cam0" / "sensor.yaml").string());
  EXPECT_EQ(cam["sensor_type"].as<std::string>(), "camera");
  EXPECT_EQ(cam["camera_model"].as<std::string>(), "pinhole");
  EXPECT_EQ(cam["distortion_model"].as<std::string>(), "radial-tangential");
  const YAML::Node att = YAML::LoadFile((Mav0() / "attitude0" / "sensor.yaml").string());
  EXPECT_EQ(att["sensor_type"].as<std::string>(), "attitude");
  EXPECT_EQ(att["source"].as<std::string>(), "camera");
}

TEST_F(DatasetTest, FourColumnImuFilesAreRead) {
  const fs::path p = Mav0() / "imu0" / "data.csv";
  std::ifstream in(p);
  std::stringstream out;
  std::string l;
  while (std::getline(in, l)) {
    int commas = 0;
    size_t cut = l.size();
    for (size_t c = 0; c < l.size(); ++c)
      if (l[c] == ',' && ++commas == 4) cut = c;
    out << l.substr(0, cut) << "\n";
  }
  in.close();
  std::ofstream(p) << out.str();
  const Dataset ds = ReadDataset(dir_.string());
  EXPECT_EQ((ds.track.w_meas.w - track_.w_meas.w).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(ds.a_meas.topRows(3).cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ((ds.a_meas.bottomRows(3 * (track_.NumImus() - 1)) - options_.a_meas.bottomRows(3 * (track_.NumImus() - 1)))
                .cwiseAbs()
                .maxCoeff(),
            0.0);  // the other IMUs keep their accelerometers
}

TEST_F(DatasetTest, MalformedRowNamesFileAndLine) {
  const fs::path p = Mav0() / "imu1" / "data.csv";
  EditLine(p, 5, "12345,0.1,0.2");
  std::string msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ":5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("expected 7 columns (as the first row), got 3"), std::string::npos) << msg;

  EditLine(p, 5, "abc,0.1,0.2,0.3,1,2,3");
  msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ":5:"), std::string::npos) << msg;
  EXPECT_NE(msg.find("timestamp 'abc'"), std::string::npos) << msg;

  EditLine(p, 2, "12345,0.1,0.2");
  msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ":2: expected 4 or 7 columns, got 3"), std::string::npos) << msg;
}

TEST_F(DatasetTest, BadNumberAndTimestampMismatch) {
  const fs::path p = Mav0() / "imu0" / "truth.csv";
  const std::string l3 = Line(p, 3);
  std::string bad = l3;
  bad.replace(bad.find(',') + 1, 0, "x");  // column 2 becomes "x<number>"
  EditLine(p, 3, bad);
  std::string msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ":3: column 2"), std::string::npos) << msg;

  EditLine(p, 3, l3);
  const fs::path q = Mav0() / "cam0" / "truth.csv";
  EditLine(q, 4, "1,1,0,0,0,1,0,0,0");
  msg = ReadError();
  EXPECT_NE(msg.find(q.string() + ":4: timestamp 1 differs"), std::string::npos) << msg;
}

TEST_F(DatasetTest, ReferenceRowsMustBeCameraStamps) {
  const fs::path p = Mav0() / "attitude0" / "data.csv";
  std::string l = Line(p, 3);
  l.replace(0, l.find(','), std::to_string(kDefaultEpochNs + 1));
  EditLine(p, 3, l);
  const std::string msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ":3: row dropped by the sample rule"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1 non-monotonic stamps dropped"), std::string::npos) << msg;
  // A later stamp that is no camera stamp.
  l.replace(0, l.find(','), std::to_string(std::stoll(Line(p, 4).substr(0, Line(p, 4).find(','))) - 1));
  EditLine(p, 3, l);
  const std::string msg2 = ReadError();
  EXPECT_NE(msg2.find(p.string() + ":3: timestamp"), std::string::npos) << msg2;
  EXPECT_NE(msg2.find("is not a later stamp of"), std::string::npos) << msg2;
}

// The plausibility checks of the recording reader apply to simulated datasets too.
TEST_F(DatasetTest, RecordingChecksApplyToSimulatedDatasets) {
  const fs::path p = Mav0() / "imu0" / "data.csv";
  const std::string original = [&] {
    std::ifstream in(p);
    std::stringstream ss;
    ss << in.rdbuf();
    return ss.str();
  }();
  // Rates in deg/s.
  EditRows(p, [](const std::string& row) {
    std::stringstream cells(row);
    std::string c, out;
    for (int k = 0; std::getline(cells, c, ','); ++k) {
      out += k ? "," : "";
      if (k >= 1 && k <= 3) {
        char b[64];
        std::snprintf(b, sizeof b, "%.17g", std::stod(c) * 180.0 / M_PI);
        out += b;
      } else {
        out += c;
      }
    }
    return out;
  });
  std::string msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ": the rates look like deg/s"), std::string::npos) << msg;
  // A non-finite value: named by file and line.
  std::ofstream(p) << original;
  std::string l4 = Line(p, 4);
  l4.replace(l4.find(',') + 1, l4.find(',', l4.find(',') + 1) - l4.find(',') - 1, "nan");
  EditLine(p, 4, l4);
  msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ":4: row dropped by the sample rule"), std::string::npos) << msg;
  EXPECT_NE(msg.find("1 non-finite dropped"), std::string::npos) << msg;
  // Stamps in microseconds.
  std::ofstream(p) << original;
  EditRows(p, [](const std::string& row) {
    const size_t comma = row.find(',');
    return std::to_string(std::stoll(row.substr(0, comma)) / 1000) + row.substr(comma);
  });
  msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ": median stamp spacing"), std::string::npos) << msg;
  EXPECT_NE(msg.find("look like microseconds"), std::string::npos) << msg;
}

TEST_F(DatasetTest, NonOrthonormalTbsIsRefused) {
  const fs::path p = Mav0() / "imu2" / "sensor.yaml";
  std::ifstream in(p);
  std::stringstream ss;
  ss << in.rdbuf();
  in.close();
  std::string text = ss.str();
  const size_t at = text.find("data: [") + 7;
  text.replace(at, text.find(',', at) - at, "1.5");
  std::ofstream(p) << text;
  const std::string msg = ReadError();
  EXPECT_NE(msg.find(p.string() + ": key T_BS: not a rigid transform"), std::string::npos) << msg;
}

TEST_F(DatasetTest, MissingFileIsNamed) {
  fs::remove(Mav0() / "cam0" / "truth.csv");
  std::string msg = ReadError();
  EXPECT_NE(msg.find((Mav0() / "cam0" / "truth.csv").string()), std::string::npos) << msg;
  EXPECT_NE(msg.find("missing"), std::string::npos) << msg;
  fs::remove(Mav0() / "bacsim_truth.yaml");
  msg = ReadError();
  EXPECT_NE(msg.find("bacsim_truth.yaml' is missing"), std::string::npos) << msg;
  try {
    ReadDataset("/nonexistent/bacsim");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/bacsim/mav0' is missing"), std::string::npos) << e.what();
  }
}

TEST_F(DatasetTest, YamlErrorsNameTheKey) {
  std::ofstream(Mav0() / "bacsim_truth.yaml")
      << "epoch_ns: 1700000000000000000\nseed: 1\ntrack: 0\nimu_rate_hz: 342\nframes: false\n";
  const std::string msg = ReadError();
  EXPECT_NE(msg.find("bacsim_truth.yaml: missing key 'imus'"), std::string::npos) << msg;
}

// Issue 23: a sensor.yaml or bacsim_truth.yaml that is a bare value or a list gave yaml-cpp's
// "operator[] call on a scalar" without the file's name; a FIFO in place of a file blocked the
// read forever, a folder gave "basic_filebuf::underflow ... Is a directory".
TEST_F(DatasetTest, ScalarYamlFifoAndFolderAreNamed) {
  const fs::path sensor = Mav0() / "imu1" / "sensor.yaml";
  std::ofstream(sensor) << "42\n";
  std::string msg = ReadError();
  EXPECT_NE(msg.find(sensor.string() + ":1: not a map of keys (a bare value at the top level)"), std::string::npos)
      << msg;
  std::ofstream(sensor) << "- 1\n- 2\n";
  msg = ReadError();
  EXPECT_NE(msg.find(sensor.string() + ":1: not a map of keys (a list at the top level)"), std::string::npos) << msg;
  const fs::path cam = Mav0() / "cam0" / "sensor.yaml";
  std::ofstream(cam) << "just text\n";
  msg = ReadError();
  EXPECT_NE(msg.find(cam.string() + ":1: not a map of keys"), std::string::npos) << msg;
  const fs::path truth = Mav0() / "bacsim_truth.yaml";
  const std::string good = [&] {
    std::ifstream in(truth);
    return std::string(std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>());
  }();
  std::ofstream(truth)
      << "imus: [1, 2]\nepoch_ns: 1700000000000000000\nseed: 1\ntrack: 0\nimu_rate_hz: 342\nframes: false\n";
  msg = ReadError();
  EXPECT_NE(msg.find("bacsim_truth.yaml: imus[0]: must be a map of keys, holding 'name'"), std::string::npos) << msg;
  fs::remove(truth);
  ASSERT_EQ(::mkfifo(truth.c_str(), 0644), 0);
  msg = ReadError();  // returns at once: the reader stats before it opens
  EXPECT_NE(msg.find(truth.string() + ": not a regular file (a FIFO)"), std::string::npos) << msg;
  fs::remove(truth);
  fs::create_directories(truth);
  msg = ReadError();
  EXPECT_NE(msg.find(truth.string() + ": not a regular file (a folder)"), std::string::npos) << msg;
  EXPECT_EQ(msg.find("basic_filebuf"), std::string::npos) << msg;
  fs::remove(truth);
  std::ofstream(truth) << good;
}

// Issue 23: rate_hz: 1e7 in a sensor.yaml whose stamps run at 342 Hz was copied into the Kalibr
// file. The dataset's update rate is the stamps' when rate_hz disagrees by more than 25 %, and
// rate_hz itself when it agrees (so the Kalibr file of a good dataset says 342, not 342.00004).
TEST_F(DatasetTest, KalibrUpdateRateIsTheStampsWhenRateHzDisagrees) {
  const Dataset good = ReadDataset(dir_.string());
  ASSERT_FALSE(good.imu_sensors.empty());
  EXPECT_EQ(good.imu_sensors[0].update_rate_hz, good.imu_sensors[0].rate_hz);
  const Recording rec = ReadRecording(dir_.string());
  RecordedImu imu = rec.imus[0];
  const double stamps_hz = 1.0 / imu.counts.median_interval_s;
  EXPECT_NEAR(stamps_hz, good.imu_rate_hz, 1e-3 * good.imu_rate_hz);
  imu.rate_hz = 1e7;
  EXPECT_DOUBLE_EQ(UpdateRateHz(imu), stamps_hz);
  imu.rate_hz = 1.2 * stamps_hz;  // within the reader's 25 %: sensor.yaml's value
  EXPECT_DOUBLE_EQ(UpdateRateHz(imu), 1.2 * stamps_hz);
}

TEST_F(DatasetTest, BadOptionsAreRefusedBeforeWriting) {
  const fs::path out = dir_ / "other";
  DatasetWriteOptions w = options_;
  w.epoch_ns = 0;
  try {
    WriteDataset(out.string(), track_, rig_, w);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("puts IMU stamps under 1 s"), std::string::npos) << e.what();
  }
  w = options_;
  w.a_meas.conservativeResize(3 * track_.NumImus() - 1, Eigen::NoChange);
  try {
    WriteDataset(out.string(), track_, rig_, w);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("a_meas and a_bias must be 9 x"), std::string::npos) << e.what();
  }
  w = options_;
  DatasetRig other = rig_;
  other.imus[1].name = "imuX";
  try {
    WriteDataset(out.string(), track_, other, w);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("rig IMU 1 is 'imuX', track IMU 'imu1'"), std::string::npos) << e.what();
  }
  EXPECT_FALSE(fs::exists(out));
}

TEST_F(DatasetTest, UnwritableOutputFolder) {
  if (::geteuid() == 0) {
    // root ignores permissions: a path through a regular file cannot be created by anyone.
    const fs::path file = dir_ / "plain_file";
    std::ofstream(file) << "x";
    try {
      WriteDataset((file / "out").string(), track_, rig_, options_);
      FAIL() << "no exception";
    } catch (const std::runtime_error& e) {
      EXPECT_NE(std::string(e.what()).find("cannot create output folder"), std::string::npos) << e.what();
    }
    return;
  }
  const fs::path ro = dir_ / "readonly";
  fs::create_directories(ro);
  fs::permissions(ro, fs::perms::owner_read | fs::perms::owner_exec);
  EXPECT_THROW(WriteDataset((ro / "out").string(), track_, rig_, options_), std::runtime_error);
  EXPECT_THROW(PrepareDatasetDir(ro.string(), false), std::runtime_error);
  fs::permissions(ro, fs::perms::owner_all);
}

}  // namespace
}  // namespace bacsim::data
