// The calibration files (data/calibration_io.h): calib.yaml with its bias CSV read back exactly,
// malformed and implausible files refused naming file and key, Kalibr's directions and signs.
#include <gtest/gtest.h>
#include <yaml-cpp/yaml.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>

#include "bacsim/data/calibration_io.h"
#include "bacsim/fusion/calibration.h"
#include "bacsim/core/number_text.h"
#include "bacsim/core/so3.h"
#include "calibration_synthetic.h"
#include "common/message_of.h"
#include "common/temp_path.h"

namespace bacsim::data {
using core::Mat3;
using core::Rx;
using core::Ry;
using core::Rz;
using core::Vec3;
namespace {

using bacsim::testutil::MessageOf;

using namespace fusion;             // NOLINT: test-local shorthand
using namespace fusion::synthetic;  // NOLINT: test-local shorthand

TEST(CalibrationYaml, NearSingularCAndBadCountsAreRefused) {
  Scenario sc;
  sc.duration_s = 3.0;
  sc.imus = {ThreeImus()[0]};
  const Data d = Generate(sc);
  StageAResult a = CalibrateStageA(d.series, d.refs, {sc.noise});
  a.imus[0].calib.C(2, 2) = 1e-5;  // det 1e-5
  const std::string msg = MessageOf([&] { CalibrationFromYaml(CalibrationToYaml(a), "c.yaml"); });
  EXPECT_NE(msg.find("c.yaml: imu0: C(2,2) = 1e-05 is not within 0.5 of the identity"), std::string::npos) << msg;
  // imu_count: 1e300 was a float-to-int conversion out of range (undefined behaviour).
  EXPECT_EQ(MessageOf([] { CalibrationFromYaml("imu_count: 1e300\n", "n.yaml"); }),
            "n.yaml: imu_count must be a whole number in 1..64");
  EXPECT_EQ(MessageOf([] { CalibrationFromYaml("imu_count: 1.5\n", "n.yaml"); }),
            "n.yaml: imu_count must be a whole number in 1..64");
  EXPECT_NE(MessageOf([] { ReadCalibrationYaml("/dev/zero"); }).find("/dev/zero: not a regular file"),
            std::string::npos);
  // Issue 23: an IMU section that is a bare value gave yaml-cpp's "operator[] call on a scalar"
  // without the file; a list of warnings holding a map, "bad conversion".
  EXPECT_EQ(MessageOf([] { CalibrationFromYaml("imu_count: 1\nimu0: 7\n", "s.yaml"); }),
            "s.yaml: key 'imu0' must be a map of keys");
  a.imus[0].calib.C.setIdentity();
  std::string text = CalibrationToYaml(a);
  text.replace(text.rfind("warnings:"), std::string::npos, "warnings: [{a: 1}]\n");
  EXPECT_EQ(MessageOf([&] { CalibrationFromYaml(text, "w.yaml"); }), "w.yaml: key 'warnings' must be a list of texts");
}

// Kalibr-style yaml round trip.

std::string ReadFile(const std::string& path) {
  std::ifstream f(path);
  std::stringstream ss;
  ss << f.rdbuf();
  return ss.str();
}

TEST(CalibrationYaml, RoundTrip) {
  Scenario sc;
  sc.duration_s = 3.0;
  sc.imus = ThreeImus();
  sc.noise.bias_tau_s = 500.0;
  const Data d = Generate(sc);
  StageAResult a = CalibrateStageA(d.series, d.refs, {sc.noise});
  a.imus[1].noise.bias_tau_s = std::numeric_limits<double>::infinity();  // written as .inf
  const std::string path = testutil::TempPath("bacsim_calib_roundtrip.yaml").string();
  WriteCalibrationYaml(a, path);
  const StageAResult b = ReadCalibrationYaml(path);
  ASSERT_EQ(b.imus.size(), a.imus.size());
  for (size_t i = 0; i < a.imus.size(); ++i) {
    EXPECT_EQ(b.calibs[i].C, a.calibs[i].C);
    EXPECT_EQ(b.calibs[i].R_m_i, a.calibs[i].R_m_i);
    EXPECT_EQ(b.imus[i].cov, a.imus[i].cov);
    EXPECT_EQ(b.imus[i].sigma_C, a.imus[i].sigma_C);
    EXPECT_EQ(b.imus[i].sigma_R_m_i_rad, a.imus[i].sigma_R_m_i_rad);
    EXPECT_EQ(b.imus[i].bias.b, a.imus[i].bias.b);
    EXPECT_EQ(b.imus[i].bias.t_begin_s, a.imus[i].bias.t_begin_s);
    EXPECT_EQ(b.imus[i].final_cost, a.imus[i].final_cost);
    EXPECT_EQ(b.imus[i].iterations, a.imus[i].iterations);
    EXPECT_EQ(b.imus[i].noise.bias_tau_s, a.imus[i].noise.bias_tau_s);
    EXPECT_EQ(b.imus[i].noise.noise_density, sc.noise.noise_density);
    EXPECT_EQ(b.imus[i].warnings, a.imus[i].warnings);
  }
  EXPECT_EQ(b.FinalBiases(), a.FinalBiases());
  // The biases over time live in the CSV beside the yaml, not inline.
  const std::string bias_name = std::filesystem::path(path).stem().string() + "-bias.csv";
  const std::string bias_path = (std::filesystem::path(path).parent_path() / bias_name).string();
  const std::string text = ReadFile(path);
  EXPECT_NE(text.find("bias_file: " + bias_name), std::string::npos) << text;
  EXPECT_EQ(text.find("t_begin_s"), std::string::npos);
  std::ofstream(bias_path, std::ios::app) << "imu7,0,1,0,0,0\n";
  try {
    ReadCalibrationYaml(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("-bias.csv:"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("IMU 'imu7' is not one of imu0..imu2"), std::string::npos) << e.what();
  }
  std::remove(bias_path.c_str());
  std::remove(path.c_str());
  EXPECT_THROW(CalibrationFromYaml("imu_count: 1\nimu0: {C: [[1, 0, 0]]}\n", "bad.yaml"), std::runtime_error);
  EXPECT_THROW(ReadCalibrationYaml("/nonexistent/calib.yaml"), std::runtime_error);
}

// Kalibr's directions: M = C^-1 and bias C^-1 b (w_meas = M w + bias inverts w = C w_meas - b),
// T_i_b maps imu0 into IMU i, T_cam_imu maps imu0 into the camera, t_imu = t_cam + timeshift.
TEST(KalibrYaml, DirectionsAndSigns) {
  std::vector<KalibrImu> imus(2);
  imus[0].R_m_i = Rz(0.1) * Rx(0.05);
  imus[0].p_m_i = Vec3(0.04, 0.02, -0.01);
  imus[1].R_m_i = Ry(-0.07);
  imus[1].p_m_i = Vec3(-0.04, 0.02, -0.01);
  imus[1].rostopic = "/imu1";
  imus[1].time_offset_s = 0.002;
  imus[1].C << 1.01, 0, 0, 0.003, 0.98, 0, -0.002, 0.004, 1.02;
  imus[1].b = Vec3(1e-3, -2e-3, 5e-4);
  for (auto& m : imus) {
    m.update_rate_hz = 342;
    m.gyroscope_noise_density = 8.7e-5;
    m.gyroscope_random_walk = 3e-6;
    m.accelerometer_noise_density = 3.9e-3;
    m.accelerometer_random_walk = 4e-4;
  }
  const YAML::Node k = YAML::Load(KalibrImuYaml(imus));
  const auto mat = [](const YAML::Node& n, int rows) {
    Eigen::MatrixXd M(rows, n[0].size());
    for (int r = 0; r < rows; ++r)
      for (size_t c = 0; c < n[r].size(); ++c) M(r, c) = n[r][c].as<double>();
    return M;
  };
  const Eigen::MatrixXd M1 = mat(k["imu1"]["gyroscopes"]["M"], 3);
  EXPECT_LT((M1 * imus[1].C - Mat3::Identity()).cwiseAbs().maxCoeff(), 1e-15);
  EXPECT_NEAR(M1(0, 1), 0.0, 0.0);  // lower triangular like C
  // A measurement made by Kalibr's model is corrected back by ours.
  const Vec3 w(0.3, -0.2, 0.5);
  const YAML::Node bn = k["imu1"]["gyroscopes"]["bias"];
  const Vec3 bk(bn[0].as<double>(), bn[1].as<double>(), bn[2].as<double>());
  const Vec3 w_meas = M1 * w + bk;
  EXPECT_LT((imus[1].C * w_meas - imus[1].b - w).norm(), 1e-15);
  // T_i_b: a point in imu0 coordinates, through {M}, into imu1.
  const Eigen::MatrixXd T = mat(k["imu1"]["T_i_b"], 4);
  const Vec3 x0(0.1, 0.2, 0.3);
  const Vec3 x_m = imus[0].R_m_i * x0 + imus[0].p_m_i;
  const Vec3 x1 = imus[1].R_m_i.transpose() * (x_m - imus[1].p_m_i);
  EXPECT_LT((T.topLeftCorner(3, 3) * x0 + T.topRightCorner(3, 1) - x1).norm(), 1e-15);
  EXPECT_DOUBLE_EQ(k["imu1"]["time_offset"].as<double>(), 0.002);
  EXPECT_EQ(k["imu1"]["rostopic"].as<std::string>(), "/imu1");
  EXPECT_EQ(k["imu0"]["update_rate"].as<double>(), 342.0);
  EXPECT_EQ(k["imu0"]["accelerometer_random_walk"].as<double>(), 4e-4);

  KalibrCamera cam;
  cam.width_px = 640;
  cam.height_px = 480;
  cam.intrinsics = {600, 600, 320, 240};
  cam.time_offset_s = 0.0073;  // camera clock ahead of the IMU's
  const YAML::Node c = YAML::Load(KalibrCamchainYaml(cam, imus))["cam0"];
  const Eigen::MatrixXd Tc = mat(c["T_cam_imu"], 4);
  EXPECT_LT((Tc.topLeftCorner(3, 3) * x0 + Tc.topRightCorner(3, 1) - x_m).norm(), 1e-15);
  // An event at IMU time t is stamped t + 0.0073 by the camera: t_imu = t_cam + timeshift.
  EXPECT_DOUBLE_EQ(c["timeshift_cam_imu"].as<double>(), -0.0073);
  EXPECT_EQ(c["distortion_model"].as<std::string>(), "radtan");

  imus[1].C.setZero();
  try {
    KalibrImuYaml(imus);
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("C of imu1 is singular"), std::string::npos) << e.what();
  }
}

// Issue 22: every number of a Kalibr file reads as a YAML 1.1 float (a decimal point, a signed
// exponent; -0 as 0.0), unquoted; the resolution alone is integers; cam_overlaps is a list; each
// IMU has its own --imu input file.
TEST(KalibrYaml, FloatsEverywhereAndInputFiles) {
  EXPECT_EQ(core::FloatNumber(320.0), "320.0");
  EXPECT_EQ(core::FloatNumber(-0.0), "0.0");
  EXPECT_EQ(core::FloatNumber(1e-05), "1.0e-05");
  EXPECT_EQ(core::FloatNumber(1e20), "1.0e+20");
  EXPECT_EQ(core::FloatNumber(0.25), "0.25");
  EXPECT_EQ(std::stod(core::FloatNumber(0.1 + 0.2)), 0.1 + 0.2);
  std::vector<KalibrImu> imus(1);
  imus[0].update_rate_hz = 200;
  imus[0].gyroscope_noise_density = 1e-5;
  KalibrCamera cam;
  cam.width_px = 640;
  cam.height_px = 480;
  cam.intrinsics = {600, 600, 320, 240};
  cam.time_offset_s = 0.0;
  const std::string chain = KalibrCamchainYaml(cam, imus);
  EXPECT_NE(chain.find("intrinsics: [600.0, 600.0, 320.0, 240.0]"), std::string::npos) << chain;
  EXPECT_NE(chain.find("timeshift_cam_imu: 0.0\n"), std::string::npos) << chain;
  EXPECT_NE(chain.find("resolution: [640, 480]"), std::string::npos) << chain;
  const YAML::Node c = YAML::Load(chain)["cam0"];
  EXPECT_TRUE(c["cam_overlaps"].IsSequence());
  EXPECT_EQ(c["cam_overlaps"].size(), 0u);
  EXPECT_EQ(c["intrinsics"][2].Tag(), "?");  // a plain scalar, not a quoted string
  const YAML::Node in = YAML::Load(KalibrImuInputYaml(imus[0]));
  EXPECT_EQ(in["rostopic"].as<std::string>(), "/imu0");
  EXPECT_EQ(in["update_rate"].Scalar(), "200.0");
  EXPECT_EQ(in["gyroscope_noise_density"].Scalar(), "1.0e-05");
  EXPECT_EQ(KalibrImuInputPath("/a/calib-imu.yaml", 2), "/a/calib-imu2.yaml");
  const YAML::Node r = YAML::Load(KalibrImuYaml(imus))["imu0"];
  EXPECT_EQ(r["gyroscopes"]["A"].size(), 3u);
  EXPECT_EQ(r["gyroscopes"]["C_gyro_i"][1][1].Scalar(), "1.0");
  EXPECT_EQ(r["accelerometers"]["M"][0][0].Scalar(), "1.0");
}

}  // namespace
}  // namespace bacsim::data
