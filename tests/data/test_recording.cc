// The recording reader's streams on small analytic files: gaps counted in the nominal period
// (sensor.yaml's rate_hz, else the median spacing), a wrapped 32-bit microsecond clock unwrapped,
// declared clock offsets, and every orientation layout through the one reader (ReadAttitudeCsv).
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <algorithm>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <filesystem>
#include <fstream>
#include <string>
#include <vector>

#include "bacsim/data/recording.h"
#include "common/temp_path.h"

namespace bacsim::data {
namespace {

namespace fs = std::filesystem;

constexpr int64_t kEpochNs = 1700000000000000000;

Eigen::Vector3d BodyRate(double t) {
  return {1.1 * std::sin(2.1 * t) + 0.6 * std::sin(5.3 * t + 0.4), 0.9 * std::sin(1.7 * t + 1.0),
          0.8 * std::sin(3.1 * t + 0.3) + 0.2 * std::sin(0.7 * t)};
}

fs::path Fresh(const std::string& name) {
  const fs::path dir = testutil::TempPath("bacsim_test_recording_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  return dir;
}

void WriteText(const fs::path& p, const std::string& text) {
  fs::create_directories(p.parent_path());
  std::ofstream f(p);
  f << text;
}

// An IMU's data.csv: one row per stamp [ns], rates from BodyRate at (stamp - kEpochNs).
void WriteImu(const fs::path& file, const std::vector<int64_t>& t_ns) {
  fs::create_directories(file.parent_path());
  std::ofstream f(file);
  f << "#timestamp [ns],w_RS_S_x [rad s^-1],w_RS_S_y [rad s^-1],w_RS_S_z [rad s^-1]\n";
  f.precision(17);
  for (int64_t ns : t_ns) {
    const Eigen::Vector3d w = BodyRate(static_cast<double>(ns - kEpochNs) * 1e-9);
    f << ns << "," << w.x() << "," << w.y() << "," << w.z() << "\n";
  }
}

// Stamps [ns] of a grid at rate_hz from kEpochNs, rows `skip` left out.
std::vector<int64_t> Grid(int n, double rate_hz, const std::vector<int>& skip = {}) {
  std::vector<int64_t> t;
  for (int k = 0; k < n; ++k)
    if (std::find(skip.begin(), skip.end(), k) == skip.end())
      t.push_back(kEpochNs + static_cast<int64_t>(std::llround(k / rate_hz * 1e9)));
  return t;
}

bool Contains(const std::vector<std::string>& v, const std::string& part) {
  for (const std::string& s : v)
    if (s.find(part) != std::string::npos) return true;
  return false;
}

std::string ReadError(const fs::path& dir) {
  try {
    ReadRecording(dir.string());
  } catch (const std::exception& e) {
    return e.what();
  }
  ADD_FAILURE() << "no error reading " << dir;
  return "";
}

// --- Gaps -------------------------------------------------------------------------------------

TEST(RecordingGaps, OneDroppedSampleIsOneGapWithOneMissingSample) {
  const fs::path dir = Fresh("one_gap");
  WriteImu(dir / "mav0" / "imu0" / "data.csv", Grid(400, 200.0, {150}));
  const Recording r = ReadRecording(dir.string());
  const SampleCounts& c = r.imus[0].counts;
  EXPECT_EQ(c.rows, 399);
  EXPECT_EQ(c.kept, 399);
  EXPECT_EQ(c.gaps, 1);
  EXPECT_EQ(c.missing, 1);
  EXPECT_FALSE(c.period_from_rate_hz);
  EXPECT_NEAR(c.period_s, 0.005, 1e-12);
  EXPECT_NEAR(c.max_interval_s, 0.010, 1e-12);
  EXPECT_EQ(Describe(c), "399 rows, 1 gap (1 sample missing, longest 0.01 s)");
  EXPECT_TRUE(r.warnings.empty());

  // Three samples in a row and two single ones: 3 gaps, 5 missing.
  WriteImu(dir / "mav0" / "imu0" / "data.csv", Grid(400, 200.0, {50, 51, 52, 100, 300}));
  const SampleCounts c3 = ReadRecording(dir.string()).imus[0].counts;
  EXPECT_EQ(c3.gaps, 3);
  EXPECT_EQ(c3.missing, 5);
  EXPECT_EQ(Describe(c3), "395 rows, 3 gaps (5 samples missing, longest 0.02 s)");

  // None dropped: no gap, and the longest interval is still stated.
  WriteImu(dir / "mav0" / "imu0" / "data.csv", Grid(400, 200.0));
  const SampleCounts c0 = ReadRecording(dir.string()).imus[0].counts;
  EXPECT_EQ(c0.gaps, 0);
  EXPECT_EQ(c0.missing, 0);
  EXPECT_EQ(Describe(c0), "400 rows, no gap (longest interval 0.005 s)");
}

// The simulator's stamps: integer ns rounded from a 342 Hz grid, spacing jittering by 1 ns.
TEST(RecordingGaps, NanosecondJitterOfARoundedGridIsNoGap) {
  const fs::path dir = Fresh("jitter");
  WriteImu(dir / "mav0" / "imu0" / "data.csv", Grid(2000, 342.0));
  WriteText(dir / "mav0" / "imu0" / "sensor.yaml", "rate_hz: 342\n");
  const SampleCounts c = ReadRecording(dir.string()).imus[0].counts;
  EXPECT_EQ(c.kept, 2000);
  EXPECT_EQ(c.gaps, 0);
  EXPECT_TRUE(c.period_from_rate_hz);
  EXPECT_NEAR(c.max_interval_s, 1.0 / 342.0, 2e-9);
}

// A log whose second half came at 100 Hz from a 200 Hz sensor: the median spacing (10 ms) sees no
// gap, the nominal period of rate_hz: 200 sees every 10 ms interval as one missing sample.
TEST(RecordingGaps, NominalPeriodFromRateHzWhenGiven) {
  const fs::path dir = Fresh("rate_hz");
  std::vector<int> skip;
  for (int k = 201; k < 1000; k += 2) skip.push_back(k);
  const std::vector<int64_t> t = Grid(1000, 200.0, skip);  // 201 rows at 5 ms, then 399 at 10 ms
  WriteImu(dir / "mav0" / "imu0" / "data.csv", t);
  const SampleCounts median = ReadRecording(dir.string()).imus[0].counts;
  EXPECT_FALSE(median.period_from_rate_hz);
  EXPECT_NEAR(median.period_s, 0.010, 1e-12);
  EXPECT_EQ(median.gaps, 0);

  WriteText(dir / "mav0" / "imu0" / "sensor.yaml", "%YAML:1.0\nrate_hz: 200\n");
  const Recording r = ReadRecording(dir.string());
  const SampleCounts& c = r.imus[0].counts;
  EXPECT_TRUE(c.period_from_rate_hz);
  EXPECT_NEAR(c.period_s, 0.005, 1e-15);
  EXPECT_EQ(c.gaps, 399);
  EXPECT_EQ(c.missing, 399);
  EXPECT_EQ(c.kept, c.rows);
  // The median spacing far from the nominal period is said.
  EXPECT_TRUE(Contains(r.warnings, "imu0/data.csv: median stamp spacing 0.01 s is not the nominal period 0.005 s"))
      << (r.warnings.empty() ? "" : r.warnings[0]);
}

// --- Wrapped clocks ---------------------------------------------------------------------------

// Stamps [ns] of a 32-bit microsecond counter: 200 Hz from `start_us`, wrapping at 2^32 us.
std::vector<int64_t> CounterNs(int n, int64_t start_us, const std::vector<int>& skip = {}) {
  std::vector<int64_t> t;
  for (int k = 0; k < n; ++k)
    if (std::find(skip.begin(), skip.end(), k) == skip.end())
      t.push_back(((start_us + 5000 * k) % (kClockWrapNs / 1000)) * 1000);
  return t;
}

TEST(RecordingClockWrap, A32BitMicrosecondClockInAnNsFileIsUnwrapped) {
  const fs::path dir = Fresh("wrap_ns");
  const int64_t start_us = kClockWrapNs / 1000 - 2000000;  // 2 s before the wrap: row 400 wraps
  // imu0 wraps cleanly; imu1 loses the two samples at the wrap.
  WriteImu(dir / "mav0" / "imu0" / "data.csv", CounterNs(1000, start_us));
  WriteImu(dir / "mav0" / "imu1" / "data.csv", CounterNs(1000, start_us, {400, 401}));
  const Recording r = ReadRecording(dir.string());
  for (const RecordedImu& imu : r.imus) {
    const SampleCounts& c = imu.counts;
    EXPECT_EQ(c.wraps, 1) << imu.name;
    EXPECT_EQ(c.non_monotonic, 0) << imu.name;
    EXPECT_EQ(c.kept, c.rows) << imu.name;
    ASSERT_EQ(imu.gyro.t_s.size(), static_cast<size_t>(c.rows));
    for (size_t k = 0; k + 1 < imu.t_ns.size(); ++k) ASSERT_GT(imu.t_ns[k + 1], imu.t_ns[k]) << imu.name << " " << k;
    EXPECT_NEAR(imu.gyro.t_s.back(), 999 * 0.005, 1e-9) << imu.name;  // continuous across the wrap
  }
  // The header is line 1: row k is on line k + 2.
  EXPECT_EQ(r.imus[0].counts.first_wrap_line, 402);
  EXPECT_EQ(r.imus[0].counts.gaps, 0);
  EXPECT_EQ(r.imus[1].counts.first_wrap_line, 402);  // row 402, now on line 402
  EXPECT_EQ(r.imus[1].counts.gaps, 1);
  EXPECT_EQ(r.imus[1].counts.missing, 2);
  EXPECT_EQ(r.imus[0].t_ns[400], kClockWrapNs);  // 2^32 us added
  EXPECT_NEAR(r.imus[1].gyro.t_s[400] - r.imus[1].gyro.t_s[399], 0.015, 1e-12);
  ASSERT_EQ(r.warnings.size(), 2u);
  const std::string want =
      "imu0/data.csv:402: the clock wrapped (a 32-bit microsecond counter, 4294.967296 s); unwrapped";
  EXPECT_NE(r.warnings[0].find(want), std::string::npos) << r.warnings[0];
  EXPECT_NE(r.imus[0].counts.warnings[0].find(want), std::string::npos);
  EXPECT_NE(r.warnings[1].find("imu1/data.csv:402: the clock wrapped"), std::string::npos) << r.warnings[1];
  EXPECT_NE(Describe(r.imus[0].counts).find("the clock wrapped once (unwrapped)"), std::string::npos)
      << Describe(r.imus[0].counts);
}

// A seconds log of a 32-bit microsecond counter over 9000 s wraps twice.
TEST(RecordingClockWrap, ASecondsGyroLogIsUnwrappedEveryWrap) {
  const fs::path dir = Fresh("wrap_s");
  const fs::path file = dir / "gyro.csv";
  {
    std::ofstream f(file);
    f << "time [s],w_x,w_y,w_z\n";
    f.precision(17);
    const int64_t start_us = 123456789;
    for (int k = 0; k < 90000; ++k) {  // 10 Hz
      const int64_t us = (start_us + 100000LL * k) % (kClockWrapNs / 1000);
      const Eigen::Vector3d w = BodyRate(0.1 * k);
      char stamp[32];
      std::snprintf(stamp, sizeof stamp, "%lld.%06lld", static_cast<long long>(us / 1000000),
                    static_cast<long long>(us % 1000000));
      f << stamp << "," << w.x() << "," << w.y() << "," << w.z() << "\n";
    }
  }
  SampleCounts c;
  const RateLog log = ReadGyroCsv(file.string(), &c);
  EXPECT_EQ(c.wraps, 2);
  EXPECT_EQ(c.kept, 90000);
  EXPECT_EQ(c.non_monotonic, 0);
  EXPECT_EQ(c.gaps, 0);
  // First wrap: 123.456789 s + 0.1 k passes 4294.967296 s at k = 41716 (line k + 2).
  EXPECT_EQ(c.first_wrap_line, 41718);
  ASSERT_EQ(log.t_s.size(), 90000u);
  for (size_t k = 0; k + 1 < log.t_s.size(); ++k) ASSERT_NEAR(log.t_s[k + 1] - log.t_s[k], 0.1, 1e-6) << k;
  EXPECT_NEAR(log.t_s.back() - log.t_s.front(), 8999.9, 1e-6);
  ASSERT_EQ(c.warnings.size(), 1u);
  EXPECT_NE(c.warnings[0].find("gyro.csv:41718: the clock wrapped (a 32-bit microsecond counter, 4294.967296 s), 2 "
                               "times from here; unwrapped"),
            std::string::npos)
      << c.warnings[0];
}

// A step back that is not the wrap's size stays the non-monotonic rule.
TEST(RecordingClockWrap, AGenuineBackwardStepIsStillDropped) {
  const fs::path dir = Fresh("backward");
  std::vector<int64_t> t = Grid(1000, 200.0);
  t.insert(t.begin() + 300, t[299] - 3000000);           // 3 ms back
  t.insert(t.begin() + 600, t[599] - 1000000000000LL);   // 1000 s back
  t.insert(t.begin() + 800, t[799] - kClockWrapNs / 2);  // half the wrap back
  WriteImu(dir / "mav0" / "imu0" / "data.csv", t);
  const Recording r = ReadRecording(dir.string());
  const SampleCounts& c = r.imus[0].counts;
  EXPECT_EQ(c.wraps, 0);
  EXPECT_EQ(c.non_monotonic, 3);
  EXPECT_EQ(c.kept, 1000);
  EXPECT_EQ(c.first_dropped_line, 302);
  EXPECT_TRUE(r.warnings.empty());
}

// --- Declared clock offsets -------------------------------------------------------------------

void WriteAttitude(const fs::path& file, const std::vector<int64_t>& t_ns) {
  fs::create_directories(file.parent_path());
  std::ofstream f(file);
  f << "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
  for (int64_t ns : t_ns) f << ns << ",1,0,0,0\n";
}

void WriteGroundTruth17(const fs::path& file, const std::vector<int64_t>& t_ns) {
  fs::create_directories(file.parent_path());
  std::ofstream f(file);
  f << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
       "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
       "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
  for (int64_t ns : t_ns) f << ns << ",1,2,3,1,0,0,0,0,0,0,0,0,0,0,0,0\n";
}

TEST(RecordingTimeOffset, DeclaredOffsetsAreReadPerStream) {
  const fs::path dir = Fresh("offsets");
  const fs::path mav0 = dir / "mav0";
  for (int i = 0; i < 3; ++i) WriteImu(mav0 / ("imu" + std::to_string(i)) / "data.csv", Grid(400, 200.0));
  WriteText(mav0 / "imu0" / "sensor.yaml", "rate_hz: 200\ntime_offset_s: 0\n");
  WriteText(mav0 / "imu1" / "sensor.yaml", "rate_hz: 200\ntime_offset_s: 0.0125\n");
  WriteText(mav0 / "imu2" / "sensor.yaml", "rate_hz: 200\n");
  WriteAttitude(mav0 / "attitude0" / "data.csv", Grid(80, 40.0));
  WriteText(mav0 / "attitude0" / "sensor.yaml", "rate_hz: 40\nsigma_rad: 0.002\ntime_offset_s: 0.3\n");
  WriteGroundTruth17(mav0 / "state_groundtruth_estimate0" / "data.csv", Grid(400, 200.0));
  WriteText(mav0 / "state_groundtruth_estimate0" / "sensor.yaml",
            "%YAML:1.0\nsigma_rad: 0.0001\ntime_offset_s: -0.02\n");
  const Recording r = ReadRecording(dir.string());
  ASSERT_EQ(r.imus.size(), 3u);
  EXPECT_TRUE(r.imus[0].has_time_offset());
  EXPECT_EQ(r.imus[0].time_offset_s, 0.0);
  EXPECT_DOUBLE_EQ(r.imus[1].time_offset_s, 0.0125);
  EXPECT_FALSE(r.imus[2].has_time_offset());
  EXPECT_TRUE(std::isnan(r.imus[2].time_offset_s));
  EXPECT_EQ(r.reference.source, "attitude0");
  EXPECT_DOUBLE_EQ(r.reference.time_offset_s, 0.3);
  EXPECT_DOUBLE_EQ(r.reference.sigma_rad, 0.002);
  EXPECT_DOUBLE_EQ(r.reference.rate_hz, 40.0);
  EXPECT_TRUE(r.reference.counts.period_from_rate_hz);
  EXPECT_EQ(r.ground_truth.source, "state_groundtruth_estimate0");
  EXPECT_DOUBLE_EQ(r.ground_truth.time_offset_s, -0.02);
  EXPECT_DOUBLE_EQ(r.ground_truth.sigma_rad, 0.0001);
  EXPECT_EQ(r.ground_truth.layout, "euroc_groundtruth");
  EXPECT_EQ(r.ground_truth.p_w_m.size(), 400u);
  // The offsets are declared, not applied: every stream stays on its own clock.
  EXPECT_NEAR(r.imus[1].gyro.t_s.front(), 0.0, 1e-12);
  EXPECT_NEAR(r.reference.t_s.front(), 0.0, 1e-12);

  // The ground truth alone is the reference too, with its own offset.
  fs::remove_all(mav0 / "attitude0");
  const Recording g = ReadRecording(dir.string());
  EXPECT_EQ(g.reference.source, "state_groundtruth_estimate0");
  EXPECT_DOUBLE_EQ(g.reference.time_offset_s, -0.02);
  EXPECT_DOUBLE_EQ(g.ground_truth.time_offset_s, -0.02);
}

TEST(RecordingTimeOffset, BadDeclaredOffsetsAreRefusedNamingFileAndKey) {
  const fs::path dir = Fresh("bad_offsets");
  const fs::path mav0 = dir / "mav0";
  WriteImu(mav0 / "imu0" / "data.csv", Grid(400, 200.0));
  WriteImu(mav0 / "imu1" / "data.csv", Grid(400, 200.0));
  WriteText(mav0 / "imu0" / "sensor.yaml", "rate_hz: 200\ntime_offset_s: 0.01\n");
  std::string m = ReadError(dir);
  EXPECT_NE(m.find("imu0/sensor.yaml: key time_offset_s:"), std::string::npos) << m;
  EXPECT_NE(m.find("time base"), std::string::npos) << m;

  WriteText(mav0 / "imu0" / "sensor.yaml", "rate_hz: 200\n");
  WriteText(mav0 / "imu1" / "sensor.yaml", "time_offset_s: .nan\n");
  m = ReadError(dir);
  EXPECT_NE(m.find("imu1/sensor.yaml: key time_offset_s:"), std::string::npos) << m;

  WriteText(mav0 / "imu1" / "sensor.yaml", "time_offset_s: 2.0e6\n");
  m = ReadError(dir);
  EXPECT_NE(m.find("imu1/sensor.yaml: key time_offset_s:"), std::string::npos) << m;

  WriteText(mav0 / "imu1" / "sensor.yaml", "time_offset_s: soon\n");
  m = ReadError(dir);
  EXPECT_NE(m.find("imu1/sensor.yaml: key time_offset_s: not a number"), std::string::npos) << m;

  fs::remove(mav0 / "imu1" / "sensor.yaml");
  WriteGroundTruth17(mav0 / "state_groundtruth_estimate0" / "data.csv", Grid(400, 200.0));
  WriteText(mav0 / "state_groundtruth_estimate0" / "sensor.yaml", "time_offset_s: -.inf\n");
  m = ReadError(dir);
  EXPECT_NE(m.find("state_groundtruth_estimate0/sensor.yaml: key time_offset_s:"), std::string::npos) << m;
}

// --- One reader for every orientation layout --------------------------------------------------

struct Trajectory {
  std::vector<int64_t> t_ns;
  std::vector<Eigen::Quaterniond> q;  // unit, w >= 0 or not: as written
  std::vector<Eigen::Vector3d> p;
};

Trajectory MakeTrajectory() {
  Trajectory tr;
  Eigen::Quaterniond q = Eigen::Quaterniond::Identity();
  for (int k = 0; k < 120; ++k) {
    const double t = 0.02 * k;
    tr.t_ns.push_back(kEpochNs + 123456789 + static_cast<int64_t>(std::llround(t * 1e9)) + (k % 3));
    tr.q.push_back(q);
    tr.p.emplace_back(std::sin(t), 0.5 * t, -0.1 * t * t);
    const Eigen::Vector3d w = BodyRate(t) * 0.02;
    q = (q * Eigen::Quaterniond(Eigen::AngleAxisd(w.norm(), w.normalized()))).normalized();
  }
  return tr;
}

std::string Ns(int64_t ns) { return std::to_string(ns); }
std::string Seconds(int64_t ns) {
  char s[40];
  std::snprintf(s, sizeof s, "%lld.%09lld", static_cast<long long>(ns / 1000000000),
                static_cast<long long>(ns % 1000000000));
  return s;
}

// Writes `tr` in one layout: "attitude", "attitude_cov", "vicon", "gt17", "gt8", "tum",
// "csv_xyzw" (8 CSV columns, header naming x, y, z, w).
void WriteLayout(const fs::path& file, const Trajectory& tr, const std::string& layout) {
  fs::create_directories(file.parent_path());
  std::ofstream f(file);
  f.precision(17);
  if (layout == "attitude") f << "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z []\n";
  if (layout == "attitude_cov")
    f << "#timestamp [ns],q_RS_w [],q_RS_x [],q_RS_y [],q_RS_z [],cov_xx [rad^2],cov_xy [rad^2],cov_xz [rad^2],"
         "cov_yy [rad^2],cov_yz [rad^2],cov_zz [rad^2]\n";
  if (layout == "vicon")
    f << "#timestamp [ns], p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z []\n";
  if (layout == "gt17")
    f << "#timestamp, p_RS_R_x [m], p_RS_R_y [m], p_RS_R_z [m], q_RS_w [], q_RS_x [], q_RS_y [], q_RS_z [], "
         "v_RS_R_x [m s^-1], v_RS_R_y [m s^-1], v_RS_R_z [m s^-1], b_w_RS_S_x [rad s^-1], b_w_RS_S_y [rad s^-1], "
         "b_w_RS_S_z [rad s^-1], b_a_RS_S_x [m s^-2], b_a_RS_S_y [m s^-2], b_a_RS_S_z [m s^-2]\n";
  if (layout == "tum") f << "# t x y z qx qy qz qw\n";
  if (layout == "csv_xyzw") f << "t [ns],x,y,z,qx,qy,qz,qw\n";
  for (size_t k = 0; k < tr.t_ns.size(); ++k) {
    const Eigen::Quaterniond& q = tr.q[k];
    const Eigen::Vector3d& p = tr.p[k];
    if (layout == "tum") {
      f << Seconds(tr.t_ns[k]) << " " << p.x() << " " << p.y() << "\t" << p.z() << " " << q.x() << " " << q.y() << " "
        << q.z() << " " << q.w() << "\n";
      if (k == 50) f << "# a comment inside\n\n";
      continue;
    }
    f << Ns(tr.t_ns[k]);
    if (layout == "csv_xyzw") {
      f << "," << p.x() << "," << p.y() << "," << p.z() << "," << q.x() << "," << q.y() << "," << q.z() << "," << q.w()
        << "\n";
      continue;
    }
    if (layout == "vicon" || layout == "gt17" || layout == "gt8") f << "," << p.x() << "," << p.y() << "," << p.z();
    f << "," << q.w() << "," << q.x() << "," << q.y() << "," << q.z();
    if (layout == "attitude_cov") f << ",4e-6,1e-7,0,5e-6,-2e-7,6e-6";
    if (layout == "gt17") f << ",0.1,0.2,0.3,0.001,-0.002,0.003,0.01,0.02,-0.03";
    f << "\n";
  }
}

void ExpectTrajectory(const RecordedAttitude& a, const Trajectory& tr, bool positions, const std::string& what) {
  ASSERT_EQ(a.t_s.size(), tr.t_ns.size()) << what;
  ASSERT_EQ(a.R_w_m.size(), tr.t_ns.size()) << what;
  EXPECT_EQ(a.counts.kept, a.counts.rows) << what;
  EXPECT_EQ(a.counts.gaps, 0) << what;
  for (size_t k = 0; k < tr.t_ns.size(); ++k) {
    const Eigen::Matrix3d R = tr.q[k].normalized().toRotationMatrix();
    ASSERT_LE((a.R_w_m[k] - R).cwiseAbs().maxCoeff(), 1e-12) << what << " row " << k;
    // Absolute seconds: a double at 1.7e9 s resolves 2.4e-7 s.
    const double t = static_cast<double>(tr.t_ns[k] / 1000000000) + static_cast<double>(tr.t_ns[k] % 1000000000) * 1e-9;
    ASSERT_NEAR(a.t_s[k], t, 5e-7) << what << " row " << k;
    if (!a.t_ns.empty()) {
      ASSERT_EQ(a.t_ns[k], tr.t_ns[k]) << what << " row " << k;
    }
    if (positions) {
      ASSERT_LE((a.p_w_m[k] - tr.p[k]).norm(), 1e-12) << what << " row " << k;
    }
  }
  if (!positions) {
    EXPECT_TRUE(a.p_w_m.empty()) << what;
  }
}

TEST(AttitudeLayouts, EveryLayoutOfOneTrajectoryReadsTheSame) {
  const fs::path dir = Fresh("layouts");
  const Trajectory tr = MakeTrajectory();
  struct Case {
    std::string layout, file, read_as;
    bool positions, ns;
  };
  const std::vector<Case> cases = {
      {"attitude", "attitude0/data.csv", "attitude", false, true},
      {"attitude_cov", "cov/attitude0/data.csv", "attitude_cov", false, true},
      {"vicon", "vicon0/data.csv", "pose", true, true},
      {"gt17", "state_groundtruth_estimate0/data.csv", "euroc_groundtruth", true, true},
      {"gt8", "gt8/state_groundtruth_estimate0/data.csv", "pose", true, true},
      {"tum", "groundtruth.tum", "tum", true, false},
      {"csv_xyzw", "xyzw.csv", "pose", true, true},
  };
  RecordedAttitude first;
  for (const Case& c : cases) {
    const fs::path file = dir / c.file;
    WriteLayout(file, tr, c.layout);
    const RecordedAttitude a = ReadAttitudeCsv(file.string());
    EXPECT_EQ(a.layout, c.read_as) << c.layout;
    EXPECT_EQ(a.t_ns.empty(), !c.ns) << c.layout;
    EXPECT_EQ(a.file, file.string()) << c.layout;
    ExpectTrajectory(a, tr, c.positions, c.layout);
    if (c.layout == "attitude") first = a;
    if (c.layout == "attitude_cov") {
      ASSERT_EQ(a.cov.size(), tr.t_ns.size());
      EXPECT_DOUBLE_EQ(a.cov[7](1, 2), -2e-7);
      EXPECT_DOUBLE_EQ(a.cov[7](2, 1), -2e-7);
    } else {
      EXPECT_TRUE(a.cov.empty()) << c.layout;
    }
    // The integer-ns CSV stamps give the very same seconds in every layout.
    if (c.ns) {
      for (size_t k = 0; k < a.t_s.size(); ++k) ASSERT_EQ(a.t_s[k], first.t_s[k]) << c.layout << " row " << k;
    }
  }
  EXPECT_EQ(first.source, "attitude0");
  // TUM: the comment lines are skipped, the file lines still counted.
  const RecordedAttitude tum = ReadAttitudeCsv((dir / "groundtruth.tum").string());
  EXPECT_EQ(tum.source, "groundtruth.tum");
  EXPECT_EQ(tum.line[0], 2);
  EXPECT_EQ(tum.line[51], 55);  // after a comment and a blank line

  // A source folder, or its data.csv: the sensor.yaml beside it is read.
  WriteText(dir / "vicon0" / "sensor.yaml", "%YAML:1.0\nsensor_type: vicon\nrate_hz: 50\ntime_offset_s: 0.25\n");
  for (const std::string& p :
       {(dir / "vicon0").string(), (dir / "vicon0").string() + "/", (dir / "vicon0" / "data.csv").string()}) {
    const RecordedAttitude v = ReadAttitudeCsv(p);
    EXPECT_EQ(v.source, "vicon0") << p;
    EXPECT_EQ(v.file, (dir / "vicon0" / "data.csv").string()) << p;
    EXPECT_TRUE(v.has_sensor_yaml) << p;
    EXPECT_DOUBLE_EQ(v.time_offset_s, 0.25) << p;
    EXPECT_DOUBLE_EQ(v.counts.period_s, 0.02) << p;
    EXPECT_TRUE(v.counts.period_from_rate_hz) << p;
    ExpectTrajectory(v, tr, true, p);
  }
  // With the recording's epoch: stamps relative to it, integer ns required.
  AttitudeReadOptions o;
  o.epoch_ns = kEpochNs;
  const RecordedAttitude rel = ReadAttitudeCsv((dir / "state_groundtruth_estimate0").string(), o);
  for (size_t k = 0; k < rel.t_s.size(); ++k)
    ASSERT_EQ(rel.t_s[k], static_cast<double>(tr.t_ns[k] - kEpochNs) * 1e-9) << k;
  try {
    ReadAttitudeCsv((dir / "groundtruth.tum").string(), o);
    ADD_FAILURE() << "TUM seconds accepted as integer ns";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("integer nanoseconds"), std::string::npos) << e.what();
  }
  // A source folder's columns: vicon0 holds 8.
  o.columns = {8};
  try {
    ReadAttitudeCsv((dir / "attitude0").string(), o);
    ADD_FAILURE() << "5 columns accepted where 8 are expected";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("attitude0/data.csv:2: expected 8 columns, got 5"), std::string::npos)
        << e.what();
  }
}

TEST(AttitudeLayouts, AHeaderNamingTheQuaternionElsewhereIsRefused) {
  const fs::path dir = Fresh("bad_header");
  const fs::path file = dir / "q.csv";
  WriteText(file, "t [ns],qw,qx,qy,qz,x,y,z\n1700000000000000000,1,0,0,0,0,0,0\n1700000000010000000,1,0,0,0,0,0,0\n");
  try {
    ReadAttitudeCsv(file.string());
    ADD_FAILURE() << "quaternion in the position columns accepted";
  } catch (const std::runtime_error& e) {
    const std::string m = e.what();
    EXPECT_NE(m.find("q.csv:1: the header names the quaternion q_w, q_x, q_y, q_z at columns 2, 3, 4, 5; the "
                     "8-column layout (pose) has it at columns 5 to 8"),
              std::string::npos)
        << m;
  }
  // A folder without data.csv.
  fs::create_directories(dir / "attitude0");
  try {
    ReadAttitudeCsv((dir / "attitude0").string());
    ADD_FAILURE() << "empty folder accepted";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("attitude0/data.csv: missing"), std::string::npos) << e.what();
  }
}

}  // namespace
}  // namespace bacsim::data
