// The noise stage (noise::MeasureTrack): the measured gyro and accelerometer streams of a track
// against the stated errors with fixed seeds (white sigma from the density, the accelerometer's
// C_a and bias recovered by least squares), its parts (GyroSimulator and AccelSimulator on the
// streams of seed.h, bit for bit), determinism, independence of the two sensors' streams, and
// errors naming what is wrong.
#include <gtest/gtest.h>

#include <Eigen/Dense>
#include <cmath>
#include <string>
#include <vector>

#include "bacsim/noise/accel_simulator.h"
#include "bacsim/noise/gyro_simulator.h"
#include "bacsim/noise/measure_track.h"

namespace bn = bacsim::noise;
using bn::Mat3;
using bn::Vec3;

namespace {

constexpr double kRateHz = 342.0;

// A track of n IMUs over K samples: smooth rates of about 1 rad/s and specific forces of gravity
// plus +-5 m/s^2 on every axis, different per IMU and axis.
struct TrueTrack {
  bacsim::fusion::MultiImuSeries w;
  Eigen::MatrixXd f;
};
TrueTrack MakeTruth(int n, int K) {
  TrueTrack t;
  t.w.w.resize(3 * n, K);
  t.f.resize(3 * n, K);
  for (int k = 0; k < K; ++k) {
    const double s = k / kRateHz;
    t.w.t_s.push_back(s);
    for (int r = 0; r < 3 * n; ++r) {
      t.w.w(r, k) = std::sin(0.7 * s * (1 + r % 5) + r);
      t.f(r, k) = (r % 3 == 2 ? 9.81 : 0.0) + 5.0 * std::sin(0.31 * s * (1 + r) + 0.5 * r);
    }
  }
  return t;
}

bn::ImuErrorParams WhiteOnly() {
  bn::ImuErrorParams p;
  p.gyroscope_noise_density = Vec3(5e-3, 7e-3, 9e-3);
  p.accel.random_walk = Vec3::Zero();
  p.accel.noise_density = Vec3(3e-3, 4e-3, 5e-3);
  return p;
}

TEST(MeasureTrack, WhiteSigmasAreTheDensities) {
  const int K = 20000;
  const TrueTrack t = MakeTruth(2, K);
  const std::vector<bn::ImuErrorParams> ps(2, WhiteOnly());
  const bn::ImuMeasurements m = bn::MeasureTrack(ps, kRateHz, 3, 0, t.w, t.f);
  ASSERT_EQ(m.w_meas.w.rows(), 6);
  ASSERT_EQ(m.a_meas.cols(), K);
  for (int r = 0; r < 6; ++r) {
    const double gyro = std::sqrt((m.w_meas.w.row(r) - t.w.w.row(r)).squaredNorm() / K);
    const double accel = std::sqrt((m.a_meas.row(r) - t.f.row(r)).squaredNorm() / K);
    // 20,000 samples: a sigma estimate has a 0.5 % standard error; 3 % is 6 of them.
    EXPECT_NEAR(gyro / (ps[0].gyroscope_noise_density[r % 3] * std::sqrt(kRateHz)), 1.0, 0.03) << r;
    EXPECT_NEAR(accel / (ps[0].accel.noise_density[r % 3] * std::sqrt(kRateHz)), 1.0, 0.03) << r;
  }
  EXPECT_EQ(m.gyro_bias.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(m.a_bias.cwiseAbs().maxCoeff(), 0.0);
  EXPECT_EQ(m.w_meas.t_s, t.w.t_s);
}

TEST(MeasureTrack, AccelerometerScaleAndBiasRecovered) {
  const int K = 20000;
  const TrueTrack t = MakeTruth(1, K);
  bn::ImuErrorParams p = WhiteOnly();
  p.accel.C << 1.02, 0, 0, 0.004, 0.985, 0, -0.006, 0.003, 1.01;
  p.accel.bias = Vec3(0.05, -0.08, 0.12);
  const bn::ImuMeasurements m = bn::MeasureTrack({p}, kRateHz, 17, 2, t.w, t.f);
  // a_meas = C_a^-1 (f + b_a + n): regress a_meas on [f, 1] and invert.
  Eigen::MatrixXd X(K, 4);
  X.leftCols(3) = t.f.transpose();
  X.col(3).setOnes();
  const Eigen::MatrixXd B = X.colPivHouseholderQr().solve(Eigen::MatrixXd(m.a_meas.transpose()));
  const Mat3 M = B.topRows(3).transpose();  // C_a^-1
  const Mat3 C = M.inverse();
  const Vec3 b = C * Vec3(B.row(3).transpose());
  // Noise 0.07 m/s^2 per sample over 20,000 samples with f spread 3.5 m/s^2 rms: the standard
  // error of an element of C_a is ~1.5e-4, of b_a ~5e-4 (x and y) and ~1.5e-3 (z, whose
  // intercept carries gravity's mean); checked at ~7 of them.
  EXPECT_LT((C - p.accel.C).cwiseAbs().maxCoeff(), 1e-3) << C;
  EXPECT_LT((b - p.accel.bias).cwiseAbs().maxCoeff(), 1e-2) << b.transpose();
  for (int k = 0; k < K; ++k) ASSERT_EQ(Vec3(m.a_bias.col(k)), p.accel.bias);
}

TEST(MeasureTrack, ItsPartsAreTheGyroAndAccelSimulators) {
  const int K = 700;
  const TrueTrack t = MakeTruth(2, K);
  std::vector<bn::ImuErrorParams> ps(2, bn::Preset("mpu9150"));
  ps[1].bias_drift.sigma = Vec3(0, 1e-3, 0);
  ps[1].g_sensitivity(0, 2) = 1e-3;
  ps[0].accel.turn_on_bias = Vec3::Constant(0.02);
  const bn::ImuMeasurements m = bn::MeasureTrack(ps, kRateHz, 91, 4, t.w, t.f);
  std::vector<bn::GyroTruthSeries> truth;
  const auto gyros = bn::SimulateGyros(ps, kRateHz, 91, 4, t.w, &t.f, &truth);
  EXPECT_EQ(m.w_meas.w, gyros.w);
  for (int i = 0; i < 2; ++i) {
    bn::AccelSimulator acc(ps[i].accel, kRateHz, {91, 4, static_cast<std::uint64_t>(i)});
    for (int k = 0; k < K; ++k) {
      ASSERT_EQ(Vec3(m.a_meas.block<3, 1>(3 * i, k)), acc.Measure(t.w.t_s[k], t.f.block<3, 1>(3 * i, k))) << i << k;
      ASSERT_EQ(Vec3(m.a_bias.block<3, 1>(3 * i, k)), acc.Bias());
      ASSERT_EQ(Vec3(m.gyro_bias.block<3, 1>(3 * i, k)), truth[i].b[k]);
      ASSERT_EQ(m.gyro_C[i][k], truth[i].C[k]);
    }
  }
}

TEST(MeasureTrack, DeterministicAndTheSensorsStreamsAreTheirOwn) {
  const TrueTrack t = MakeTruth(3, 1000);
  const std::vector<bn::ImuErrorParams> ps(3, bn::Preset("mpu9150"));
  const bn::ImuMeasurements a = bn::MeasureTrack(ps, kRateHz, 5, 1, t.w, t.f);
  const bn::ImuMeasurements b = bn::MeasureTrack(ps, kRateHz, 5, 1, t.w, t.f);
  EXPECT_EQ(a.w_meas.w, b.w_meas.w);
  EXPECT_EQ(a.a_meas, b.a_meas);
  // Another track: other draws of both sensors.
  const bn::ImuMeasurements other = bn::MeasureTrack(ps, kRateHz, 5, 2, t.w, t.f);
  EXPECT_NE(a.w_meas.w, other.w_meas.w);
  EXPECT_NE(a.a_meas, other.a_meas);
  // A noisier accelerometer changes no gyro sample, a noisier gyro no accelerometer sample.
  std::vector<bn::ImuErrorParams> loud = ps;
  loud[1].accel.noise_density *= 10.0;
  loud[2].gyroscope_noise_density *= 10.0;
  const bn::ImuMeasurements c = bn::MeasureTrack(loud, kRateHz, 5, 1, t.w, t.f);
  EXPECT_EQ(c.w_meas.w.topRows(6), a.w_meas.w.topRows(6));
  EXPECT_NE(c.w_meas.w.bottomRows(3), a.w_meas.w.bottomRows(3));
  EXPECT_EQ(c.a_meas.topRows(3), a.a_meas.topRows(3));
  EXPECT_NE(c.a_meas.middleRows(3, 3), a.a_meas.middleRows(3, 3));
  EXPECT_EQ(c.a_meas.bottomRows(3), a.a_meas.bottomRows(3));
}

TEST(MeasureTrack, ErrorsNameWhatIsWrong) {
  const TrueTrack t = MakeTruth(2, 50);
  std::vector<bn::ImuErrorParams> ps(2, bn::Preset("mpu9150"));
  const auto message = [&](const std::vector<bn::ImuErrorParams>& p, const Eigen::MatrixXd& f,
                           const std::vector<std::string>& names) {
    try {
      bn::MeasureTrack(p, kRateHz, 1, 0, t.w, f, names);
    } catch (const std::invalid_argument& e) {
      return std::string(e.what());
    }
    return std::string("no error");
  };
  EXPECT_EQ(message({ps[0]}, t.f, {}), "MeasureTrack: 1 IMU parameter sets for 2 IMUs");
  EXPECT_EQ(message(ps, t.f.topRows(3), {}), "MeasureTrack: specific forces must be 3N x K (6 x 50), got 3 x 50");
  EXPECT_EQ(message(ps, t.f, {"left"}), "MeasureTrack: 1 IMU names for 2 IMUs");
  ps[1].accel.C(0, 1) = 0.01;
  EXPECT_NE(message(ps, t.f, {"left", "right"}).find("right: accelerometer_C must be lower triangular"),
            std::string::npos)
      << message(ps, t.f, {"left", "right"});
  EXPECT_NE(message(ps, t.f, {}).find("imu1: accelerometer_C"), std::string::npos);
}

}  // namespace
