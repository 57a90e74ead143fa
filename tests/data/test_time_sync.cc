// Clock offsets from angular-speed cross-correlation: camera-IMU on simulated tracks, gyro-gyro
// and reference-gyro on analytic logs, and the twistnsync real logs.
#include <gtest/gtest.h>

#include <Eigen/Geometry>
#include <cmath>
#include <cstdio>
#include <random>
#include <string>

#include "bacsim/data/recording.h"
#include "bacsim/data/time_sync.h"
#include "synthetic_track.h"

namespace bacsim::data {
namespace {

// 15 s of hand-held-like motion, camera-like reference noise (0.05 deg per axis).
Track NoisyTrack(double offset_s, uint32_t track) {
  testing::SyntheticTrackOptions o;
  o.duration_s = 15.0;
  o.time_offset_s = offset_s;
  o.ref_sigma_deg = 0.05;
  o.seed = 2024 + track;
  return testing::SyntheticTrack(o);
}

TEST(TimeSync, RecoversKnownOffsetsWithinOneMillisecond) {
  int t = 0;
  for (double offset : {0.0073, -0.0121, 0.0, 0.0456}) {
    const Track tr = NoisyTrack(offset, t++);
    const TimeOffsetEstimate est = EstimateTimeOffset(tr.t_cam_s, tr.R_w_m_ref, tr.ref_valid, tr.w_meas);
    EXPECT_NEAR(est.offset_s, offset, 1e-3) << "offset " << offset;
    std::printf("time offset %+.4f s: estimate %+.5f s, error %+.3f ms\n", offset, est.offset_s,
                1e3 * (est.offset_s - offset));
    EXPECT_GT(est.peak_correlation, 0.9);
    EXPECT_GT(est.intervals_used, 300);
  }
}

TEST(TimeSync, SkipsInvalidFramesAndRejectsBadInput) {
  Track tr = NoisyTrack(0.0073, 7);
  for (size_t j = 0; j < tr.ref_valid.size(); j += 4) tr.ref_valid[j] = false;
  const TimeOffsetEstimate est = EstimateTimeOffset(tr.t_cam_s, tr.R_w_m_ref, tr.ref_valid, tr.w_meas);
  EXPECT_NEAR(est.offset_s, 0.0073, 1e-3);
  std::vector<bool> short_valid(3, true);
  EXPECT_THROW(EstimateTimeOffset(tr.t_cam_s, tr.R_w_m_ref, short_valid, tr.w_meas), std::invalid_argument);
  std::vector<bool> none(tr.ref_valid.size(), false);
  EXPECT_THROW(EstimateTimeOffset(tr.t_cam_s, tr.R_w_m_ref, none, tr.w_meas), std::invalid_argument);
  // Offset outside the search range: the peak is at the edge.
  const Track far = NoisyTrack(0.2, 8);
  TimeOffsetOptions o;
  o.max_offset_s = 0.05;
  EXPECT_THROW(EstimateTimeOffset(far.t_cam_s, far.R_w_m_ref, far.ref_valid, far.w_meas, o), std::invalid_argument);
}

// Smooth hand-like body rate (sum of incommensurate sinusoids per axis) at true time t.
Eigen::Vector3d BodyRate(double t) {
  return {1.1 * std::sin(2.1 * t) + 0.6 * std::sin(5.3 * t + 0.4) + 0.3 * std::sin(11.7 * t),
          0.9 * std::sin(1.7 * t + 1.0) + 0.5 * std::sin(7.1 * t + 2.0),
          0.8 * std::sin(3.1 * t + 0.3) + 0.4 * std::sin(9.3 * t + 1.2) + 0.2 * std::sin(0.7 * t)};
}

// A gyro log on its own clock: true time u maps to stamp u + clock_offset_s; samples every
// 1 / rate_hz with stamp jitter, white noise, axes rotated by R_s_b, plus motor vibration.
RateLog MakeLog(double clock_offset_s, double rate_hz, const Eigen::Matrix3d& R_s_b, double vibration, uint32_t seed,
                double (*speed_of)(double) = nullptr) {
  std::mt19937 rng(seed);
  std::normal_distribution<double> n(0.0, 1.0);
  RateLog log;
  for (double u = 0.0; u < 20.0; u += 1.0 / rate_hz) {
    const double t = u + 1e-5 * n(rng);
    Eigen::Vector3d w = speed_of ? Eigen::Vector3d(speed_of(t), 0.0, 0.0) : BodyRate(t);
    w += vibration * Eigen::Vector3d(std::sin(2 * M_PI * 140.0 * t), std::cos(2 * M_PI * 190.0 * t), 0.0);
    log.t_s.push_back(t + clock_offset_s);
    log.w.push_back(R_s_b * w + 0.01 * Eigen::Vector3d(n(rng), n(rng), n(rng)));
  }
  return log;
}

const Eigen::Matrix3d kTilted = Eigen::AngleAxisd(2.0, Eigen::Vector3d(1, 2, 3).normalized()).toRotationMatrix();

TEST(TimeSync, GyroLogsOnSeparateClocksWithinAThirdOfAMillisecond) {
  // Different rates, unaligned axes, 3 rad/s vibration at 140 and 190 Hz on one, white noise of
  // 0.01 rad/s per sample: t_A = t_B + (offA - offB). The error is statistical (noise and the
  // vibration's residual after the low-pass), about 0.02-0.2 ms here.
  struct Case {
    double off_a, off_b;
  };
  for (const Case c : {Case{0.0213, -0.0071}, Case{-0.3127, 0.25}, Case{5000.7311, 3.0}}) {
    const RateLog a = MakeLog(c.off_a, 400.0, Eigen::Matrix3d::Identity(), 0.0, 1);
    const RateLog b = MakeLog(c.off_b, 237.0, kTilted, 3.0, 2);
    const TimeOffsetEstimate e = EstimateGyroOffset(a, b);
    EXPECT_NEAR(e.offset_s, c.off_a - c.off_b, 3e-4) << c.off_a << " " << c.off_b;
    EXPECT_GT(e.peak_correlation, 0.95);
    EXPECT_LT(e.second_peak_ratio, 0.9);
  }
}

TEST(TimeSync, ReferenceAtTenHertzWithinHalfAMillisecond) {
  // A 10 Hz orientation reference integrated from the same body rate, 0.7 s ahead of the gyro.
  const RateLog gyro = MakeLog(0.0, 200.0, Eigen::Matrix3d::Identity(), 0.0, 3);
  std::vector<double> t_ref;
  std::vector<Eigen::Matrix3d> R;
  Eigen::Matrix3d Rk = Eigen::Matrix3d::Identity();
  const double dt = 1e-4;
  for (double u = 0.0; u < 20.0; u += dt) {
    if (std::fmod(u + 0.5 * dt, 0.1) < dt) {
      t_ref.push_back(u + 0.7);
      R.push_back(Rk);
    }
    const Eigen::Vector3d w = BodyRate(u + 0.5 * dt) * dt;
    Rk = Rk * Eigen::AngleAxisd(w.norm(), w.normalized()).toRotationMatrix();
  }
  const TimeOffsetEstimate e = EstimateReferenceOffset(t_ref, R, std::vector<bool>(R.size(), true), gyro);
  EXPECT_NEAR(e.offset_s, 0.7, 5e-4);
}

double PeriodicSpeed(double t) { return 1.0 + 0.8 * std::sin(2 * M_PI * 1.6 * t); }
double OtherSpeed(double t) { return 1.0 + 0.8 * std::sin(2 * M_PI * 0.37 * t * t); }

TEST(TimeSync, RefusesAmbiguousEdgeAndUnrelatedPeaks) {
  const Eigen::Matrix3d I = Eigen::Matrix3d::Identity();
  // Periodic motion: peaks every 0.625 s inside +-1 s.
  try {
    EstimateGyroOffset(MakeLog(0.1, 200.0, I, 0.0, 4, PeriodicSpeed), MakeLog(0.0, 200.0, I, 0.0, 5, PeriodicSpeed));
    ADD_FAILURE() << "periodic signal accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("ambiguous"), std::string::npos) << e.what();
  }
  // Offset outside the search range.
  TimeOffsetOptions narrow;
  narrow.max_offset_s = 0.2;
  try {
    EstimateGyroOffset(MakeLog(0.5, 200.0, I, 0.0, 6), MakeLog(0.0, 200.0, I, 0.0, 7), narrow);
    ADD_FAILURE() << "edge peak accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("edge of the search"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("widen max_offset_s"), std::string::npos) << e.what();
  }
  // Two unrelated motions.
  try {
    EstimateGyroOffset(MakeLog(0.0, 200.0, I, 0.0, 8, OtherSpeed), MakeLog(0.0, 200.0, I, 0.0, 9));
    ADD_FAILURE() << "unrelated logs accepted";
  } catch (const std::invalid_argument& e) {
    const std::string m = e.what();
    EXPECT_TRUE(m.find("do not fit") != std::string::npos || m.find("ambiguous") != std::string::npos ||
                m.find("edge") != std::string::npos)
        << m;
  }
}

// Real logs: a phone and a microcontroller board rigidly attached, clocks ~948,000 s apart (see
// tests/data/twistnsync/README.md). Published: t_phone = t_board + 947848.6384083 s.
TEST(TimeSync, TwistnsyncRealLogsMatchThePublishedOffset) {
  const std::string dir = std::string(BACSIM_SOURCE_DIR) + "/tests/data/twistnsync/";
  SampleCounts cp, cb;
  const RateLog phone = ReadGyroCsv(dir + "smartphone_gyro_data.csv", &cp);
  const RateLog board = ReadGyroCsv(dir + "mcu_gyro_data.csv", &cb);
  EXPECT_EQ(cp.kept, cp.rows);
  EXPECT_EQ(cb.kept, cb.rows);
  const TimeOffsetEstimate e = EstimateGyroOffset(phone, board);
  std::printf("twistnsync: offset %.7f s, error %+.4f ms, peak %.4f, second peak %.3f\n", e.offset_s,
              (e.offset_s - 947848.6384083) * 1e3, e.peak_correlation, e.second_peak_ratio);
  EXPECT_NEAR(e.offset_s, 947848.6384083, 2e-4);
  // The other way round gives the negative.
  EXPECT_NEAR(EstimateGyroOffset(board, phone).offset_s, -947848.6384083, 2e-4);
}

}  // namespace
}  // namespace bacsim::data
