// The recording reader and bacsim evaluate on small analytic recordings (no simulator): the sample
// rule's counts, single-IMU recordings, scoring against the reference, and every bad input of the
// layout as a clear error that writes nothing.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <random>
#include <string>

#include "bacsim/pipeline/evaluate.h"
#include "bacsim/data/recording.h"
#include "bacsim/fusion/calibration.h"
#include "common/temp_path.h"

namespace brs = bacsim::results;
namespace bpl = bacsim::pipeline;
namespace bs = bacsim::data;
namespace fs = std::filesystem;

namespace {

Eigen::Vector3d BodyRate(double t) {
  return {1.1 * std::sin(2.1 * t) + 0.6 * std::sin(5.3 * t + 0.4) + 0.3 * std::sin(11.7 * t),
          0.9 * std::sin(1.7 * t + 1.0) + 0.5 * std::sin(7.1 * t + 2.0),
          0.8 * std::sin(3.1 * t + 0.3) + 0.4 * std::sin(9.3 * t + 1.2) + 0.2 * std::sin(0.7 * t)};
}

struct Spec {
  int imus = 2;
  double duration_s = 24.5;
  double imu1_offset_s = 0.012;
  double ref_offset_s = 0.3;
  bool reference = true;
  bool deg = false;
  bool micro = false;
  bool xyzw = false;
  bool inverted = false;
  bool bad_T_BS = false;
  bool bad_rows = false;  // a NaN row, a duplicate, a stamp going back
};

constexpr int64_t kEpochNs = 1700000000000000000;

fs::path Write(const std::string& name, const Spec& s) {
  const fs::path dir = bacsim::testutil::TempPath("bacsim_test_evaluate_" + name);
  fs::remove_all(dir);
  const Eigen::Matrix3d R_1 = Eigen::AngleAxisd(0.8, Eigen::Vector3d(0.2, 1, -0.4).normalized()).toRotationMatrix();
  for (int i = 0; i < s.imus; ++i) {
    const fs::path d = dir / "mav0" / ("imu" + std::to_string(i));
    fs::create_directories(d);
    std::ofstream f(d / "data.csv");
    f << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]\n";
    f.precision(17);
    const Eigen::Matrix3d R = i == 0 ? Eigen::Matrix3d::Identity() : R_1;
    const double off = i == 0 ? 0.0 : s.imu1_offset_s;
    for (int k = 0; k * 0.005 < s.duration_s; ++k) {
      const double t = k * 0.005;
      Eigen::Vector3d w = R.transpose() * BodyRate(t) + Eigen::Vector3d(0.01, -0.02, 0.005);
      if (s.deg) w *= 180.0 / M_PI;
      const int64_t ns = static_cast<int64_t>(std::llround((t + off) * 1e9));
      f << (s.micro ? (kEpochNs + ns) / 1000 : kEpochNs + ns) << "," << w.x() << "," << w.y() << "," << w.z() << "\n";
      if (s.bad_rows && i == 0 && k == 100) f << kEpochNs + ns << "," << w.x() << "," << w.y() << "," << w.z() << "\n";
      if (s.bad_rows && i == 0 && k == 200) f << kEpochNs + ns + 1000 << ",nan,0,0\n";
      if (s.bad_rows && i == 0 && k == 300) f << kEpochNs + ns - 3000000 << ",0,0,0\n";
    }
    std::ofstream y(d / "sensor.yaml");
    y << "%YAML:1.0\nsensor_type: imu\nT_BS:\n  cols: 4\n  rows: 4\n  data: [1, 0, 0, 0, 0, "
      << (s.bad_T_BS && i == 0 ? 1.2 : 1.0)
      << ", 0, 0, 0, 0, 1, 0, 0, 0, 0, 1]\nrate_hz: 200\ngyroscope_noise_density: 1.0e-3\n"
         "gyroscope_random_walk: 1.0e-5\n";
  }
  if (s.reference) {
    const fs::path a = dir / "mav0" / "attitude0";
    fs::create_directories(a);
    std::ofstream f(a / "data.csv");
    f << "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
    f.precision(17);
    Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
    const double dt = 1e-4;
    int k = 0;
    for (double t = 0.0; t < s.duration_s; t = (++k) * dt) {
      if (k % 1000 == 0) {
        const int64_t ns = kEpochNs + static_cast<int64_t>(std::llround((t + s.ref_offset_s) * 1e9));
        f << ns << ",";
        const Eigen::Quaterniond qo = s.inverted ? q.conjugate() : q;
        if (s.xyzw)
          f << q.x() << "," << q.y() << "," << q.z() << "," << q.w() << "\n";
        else
          f << qo.w() << "," << qo.x() << "," << qo.y() << "," << qo.z() << "\n";
      }
      const Eigen::Vector3d w = BodyRate(t + 0.5 * dt) * dt;
      q = (q * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()))).normalized();
    }
  }
  return dir;
}

bpl::EvaluateOptions Options() {
  bpl::EvaluateOptions o;
  o.aided_s = 6.0;
  o.open_loop_s = 2.0;
  o.ref_sigma_deg = 0.01;
  return o;
}

// The error message of EvaluateRecording, and that the output folder was not created.
std::string EvaluateError(const fs::path& dir, const bpl::EvaluateOptions& o = Options()) {
  const fs::path out = dir / "out";
  try {
    bpl::EvaluateRecording(dir.string(), out.string(), o);
  } catch (const std::exception& e) {
    EXPECT_FALSE(fs::exists(out)) << "output written despite the error";
    return e.what();
  }
  ADD_FAILURE() << "no error for " << dir;
  return "";
}

}  // namespace

TEST(Recording, ReadsTheLayoutAndCountsTheSampleRule) {
  Spec s;
  s.bad_rows = true;
  const fs::path dir = Write("read", s);
  const bs::Recording r = bs::ReadRecording(dir.string());
  ASSERT_EQ(r.imus.size(), 2u);
  EXPECT_EQ(r.epoch_ns, kEpochNs);
  EXPECT_EQ(r.imus[0].counts.duplicates, 1);
  EXPECT_EQ(r.imus[0].counts.nan_rows, 1);
  EXPECT_EQ(r.imus[0].counts.non_monotonic, 1);
  EXPECT_EQ(r.imus[0].counts.kept, r.imus[0].counts.rows - 3);
  EXPECT_DOUBLE_EQ(r.imus[0].gyroscope_noise_density, 1e-3);
  EXPECT_DOUBLE_EQ(r.imus[1].rate_hz, 200.0);
  EXPECT_TRUE(r.imus[0].accel.empty());
  EXPECT_EQ(r.reference.source, "attitude0");
  EXPECT_TRUE(r.ground_truth.empty());
  EXPECT_NEAR(r.reference.t_s.front(), 0.3, 1e-9);
  EXPECT_NE(bs::Describe(r.imus[0].counts).find("1 duplicate stamps dropped"), std::string::npos);
}

TEST(Evaluate, TwoImusAgainstTheReferenceAndOneImuWithoutBac) {
  const fs::path dir = Write("two", Spec{});
  const bpl::EvaluateResult r = bpl::EvaluateRecording(dir.string(), (dir / "out").string(), Options());
  EXPECT_NEAR(r.synced.imu_offsets[1].offset_s, 0.012, 2e-4);
  EXPECT_NEAR(r.synced.reference_offset.offset_s, 0.3, 5e-4);
  EXPECT_FALSE(r.synced.has_truth);
  EXPECT_EQ(r.windows.size(), 3u);  // 24 s of 8 s windows
  EXPECT_TRUE(r.windows[0].angle_rad.count("bac"));
  EXPECT_FALSE(r.windows[0].angle_rad.count("oracle"));  // needs truth
  EXPECT_NE(r.metadata.at("score_against").find("reference"), std::string::npos);
  EXPECT_TRUE(fs::exists(dir / "out" / "summary.json"));
  // Stride: overlapping windows.
  bpl::EvaluateOptions o = Options();
  o.stride_s = 4.0;
  EXPECT_EQ(bpl::EvaluateRecording(dir.string(), (dir / "out2").string(), o).windows.size(), 5u);
  // A calibration segment: windows before it where one fits, and from its end on (none overlaps
  // it); the calibration used is written for reuse.
  o = Options();
  o.calibration_begin_s = 8.5;
  o.calibration_end_s = 12.0;
  const bpl::EvaluateResult rs = bpl::EvaluateRecording(dir.string(), (dir / "out3").string(), o);
  EXPECT_EQ(rs.windows.size(), 2u);  // [0.3, 8.3] before it, [12, 20] after it
  EXPECT_TRUE(rs.suspect.empty()) << (rs.suspect.empty() ? "" : rs.suspect[0]);
  EXPECT_TRUE(fs::exists(dir / "out3" / "calib.yaml"));
  EXPECT_TRUE(fs::exists(dir / "out3" / "calib-imu.yaml"));
  o = Options();
  o.calib_file = (dir / "out3" / "calib.yaml").string();
  EXPECT_EQ(bpl::EvaluateRecording(dir.string(), (dir / "out4").string(), o).windows.size(), 3u);
  EXPECT_TRUE(r.suspect.empty()) << (r.suspect.empty() ? "" : r.suspect[0]);

  Spec one;
  one.imus = 1;
  const fs::path d1 = Write("one", one);
  const bpl::EvaluateResult r1 = bpl::EvaluateRecording(d1.string(), (d1 / "out").string(), Options());
  EXPECT_FALSE(r1.windows[0].angle_rad.count("bac"));
  EXPECT_TRUE(r1.windows[0].angle_rad.count("ave"));
  EXPECT_EQ(r1.metadata.at("bac"), "not applicable (single IMU)");
}

TEST(Evaluate, BadInputIsAClearErrorAndWritesNothing) {
  Spec s;
  s.deg = true;
  std::string m = EvaluateError(Write("deg", s));
  EXPECT_NE(m.find("deg/s"), std::string::npos) << m;
  EXPECT_NE(m.find("imu0/data.csv"), std::string::npos) << m;

  s = Spec{};
  s.reference = false;
  m = EvaluateError(Write("noref", s));
  EXPECT_NE(m.find("no reference orientation"), std::string::npos) << m;

  s = Spec{};
  s.ref_offset_s = 100.0;
  m = EvaluateError(Write("farref", s));
  EXPECT_NE(m.find("never overlaps the IMUs"), std::string::npos) << m;

  s = Spec{};
  s.ref_offset_s = 1.04;
  m = EvaluateError(Write("edge", s));
  EXPECT_NE(m.find("edge of the search"), std::string::npos) << m;
  EXPECT_NE(m.find("attitude0/data.csv"), std::string::npos) << m;

  s = Spec{};
  s.bad_T_BS = true;
  m = EvaluateError(Write("tbs", s));
  EXPECT_NE(m.find("imu0/sensor.yaml: key T_BS"), std::string::npos) << m;

  s = Spec{};
  s.micro = true;
  m = EvaluateError(Write("micro", s));
  EXPECT_NE(m.find("microseconds"), std::string::npos) << m;

  s = Spec{};
  s.xyzw = true;
  m = EvaluateError(Write("xyzw", s));
  EXPECT_NE(m.find("x, y, z, w order"), std::string::npos) << m;

  s = Spec{};
  s.inverted = true;
  m = EvaluateError(Write("inverted", s));
  EXPECT_NE(m.find("inverted"), std::string::npos) << m;

  bpl::EvaluateOptions o = Options();
  o.open_loop_s = 30.0;
  m = EvaluateError(Write("short", Spec{}), o);
  EXPECT_NE(m.find("shorter than one window"), std::string::npos) << m;
}

// Stage A's noise on real data: the still segment is found and the white-noise density of each IMU
// and axis comes back from its own samples (own clock and rate) within 10 % (fixed seed).
TEST(StageANoise, AllanDensitiesFromTheStillSegmentPerImuAndAxis) {
  const std::vector<Eigen::Vector3d> N = {{1e-4, 2e-4, 4e-4}, {3e-4, 1.5e-4, 6e-4}};  // [rad/s/sqrt(Hz)]
  const std::vector<double> rate_hz = {200.0, 250.0}, offset_s = {0.0, 0.021};
  const Eigen::Vector3d bias(0.004, -0.002, 0.007);  // [rad/s]
  constexpr double kStillS = 20.0, kMovingS = 10.0;
  bs::Recording rec;
  std::mt19937 rng(5);
  std::normal_distribution<double> g(0.0, 1.0);
  for (size_t i = 0; i < N.size(); ++i) {
    bs::RecordedImu imu;
    imu.name = "imu" + std::to_string(i);
    const double h = 1.0 / rate_hz[i];
    for (double t = 0.0; t < kStillS + kMovingS; t += h) {
      const double t0 = t - offset_s[i];  // imu0's clock
      Eigen::Vector3d w = bias + (t0 > kStillS ? BodyRate(t0) : Eigen::Vector3d::Zero());
      for (int a = 0; a < 3; ++a) w(a) += N[i](a) / std::sqrt(h) * g(rng);  // white: sigma = N sqrt(rate)
      imu.gyro.t_s.push_back(t);
      imu.gyro.w.push_back(w);
    }
    rec.imus.push_back(imu);
  }
  const bpl::StaticNoiseEstimate e = bpl::EstimateStaticNoise(rec, offset_s, 5.0);
  ASSERT_TRUE(e.found);
  EXPECT_NEAR(e.t0_s, 0.0, 1e-9);
  EXPECT_NEAR(e.t1_s, kStillS, 1.0);
  ASSERT_EQ(e.density.size(), N.size());
  for (size_t i = 0; i < N.size(); ++i)
    for (int a = 0; a < 3; ++a) {
      EXPECT_NEAR(e.density[i](a) / N[i](a), 1.0, 0.10) << "imu" << i << " axis " << a;
      std::printf("imu%zu axis %d: Allan density / true %.3f\n", i, a, e.density[i](a) / N[i](a));
    }
  // No still segment of 5 s: nothing estimated.
  bs::Recording moving = rec;
  for (auto& imu : moving.imus)
    for (size_t k = 0; k < imu.gyro.t_s.size(); ++k) imu.gyro.w[k] += BodyRate(imu.gyro.t_s[k]);
  EXPECT_FALSE(bpl::EstimateStaticNoise(moving, offset_s, 5.0).found);
}

// A poor stage-A fit rescales its covariance by chi2/dof and says why; a good one is left alone.
TEST(StageANoise, CovarianceScaledByChi2OutsideTheBand) {
  bacsim::fusion::StageAResult r;
  for (double chi2 : {1.0, 4.0, 0.25}) {
    bacsim::fusion::StageAImu m;
    m.chi2_per_dof = chi2;
    m.cov = bacsim::fusion::Mat9::Identity() * 1e-6;
    m.sigma_C = Eigen::Matrix3d::Constant(1e-3);
    m.sigma_R_m_i_rad = Eigen::Vector3d::Constant(1e-3);
    r.imus.push_back(m);
  }
  const std::vector<std::string> w = bacsim::fusion::ScaleStageACovariance(&r, 0.5, 2.0);
  ASSERT_EQ(w.size(), 2u);
  EXPECT_DOUBLE_EQ(r.imus[0].cov(0, 0), 1e-6);
  EXPECT_DOUBLE_EQ(r.imus[0].sigma_R_m_i_rad(0), 1e-3);
  EXPECT_DOUBLE_EQ(r.imus[1].cov(8, 8), 4e-6);
  EXPECT_DOUBLE_EQ(r.imus[1].sigma_R_m_i_rad(2), 2e-3);
  EXPECT_DOUBLE_EQ(r.imus[1].sigma_C(1, 0), 2e-3);
  EXPECT_DOUBLE_EQ(r.imus[2].cov(3, 3), 0.25e-6);
  EXPECT_DOUBLE_EQ(r.imus[2].sigma_R_m_i_rad(1), 0.5e-3);
  EXPECT_NE(w[0].find("imu1: stage A chi2/dof 4 is outside [0.5, 2]"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("time offset"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("units"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("noise densities"), std::string::npos) << w[0];
  EXPECT_NE(w[1].find("imu2"), std::string::npos) << w[1];
  EXPECT_NE(w[1].find("set too large"), std::string::npos) << w[1];
  EXPECT_EQ(r.warnings, w);
}

// A sandwich covariance (stage A's default) is measured from the residuals: outside the band it
// is named, not scaled a second time.
TEST(StageANoise, SandwichCovarianceIsNotScaledByChi2) {
  bacsim::fusion::StageAResult r;
  bacsim::fusion::StageAImu m;
  m.chi2_per_dof = 4.0;
  m.model = bacsim::fusion::CovarianceModel::kSandwich;
  m.cov = bacsim::fusion::Mat9::Identity() * 1e-6;
  m.sigma_R_m_i_rad = Eigen::Vector3d::Constant(1e-3);
  r.imus.push_back(m);
  const std::vector<std::string> w = bacsim::fusion::ScaleStageACovariance(&r, 0.5, 2.0);
  ASSERT_EQ(w.size(), 1u);
  EXPECT_DOUBLE_EQ(r.imus[0].cov(8, 8), 1e-6);
  EXPECT_DOUBLE_EQ(r.imus[0].sigma_R_m_i_rad(2), 1e-3);
  EXPECT_NE(w[0].find("imu0: stage A chi2/dof 4 is outside [0.5, 2]"), std::string::npos) << w[0];
  EXPECT_NE(w[0].find("the sandwich's"), std::string::npos) << w[0];
}
