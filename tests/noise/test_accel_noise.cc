// Accelerometer model a_meas = C_a^-1 (f + b_a + n): white noise of the stated density, a bias
// random walk whose variance grows as N_rw^2 t, the scale-misalignment inverted exactly, streams
// of its own, and errors that name the key.
#include <gtest/gtest.h>

#include <cmath>
#include <string>

#include "bacsim/noise/accel_simulator.h"

namespace bn = bacsim::noise;
using bn::Mat3;
using bn::Vec3;

namespace {

constexpr double kRateHz = 342.0;

TEST(AccelSimulator, WhiteNoiseHasTheDensitysSigma) {
  bn::AccelErrorParams p;
  p.random_walk = Vec3::Zero();
  p.C << 1.01, 0, 0, 0.002, 0.99, 0, -0.003, 0.001, 1.02;
  p.bias = Vec3(0.05, -0.02, 0.1);
  bn::AccelSimulator acc(p, kRateHz, bn::SeedStream{7, 0, 1});
  const Vec3 f(0.3, -1.0, 9.7);
  double ss = 0.0;
  const int K = 20000;
  for (int k = 0; k < K; ++k) {
    const Vec3 a = acc.Measure(k / kRateHz, f);
    ss += (p.C * a - f - acc.Bias()).squaredNorm();
    ASSERT_EQ(acc.Bias(), p.bias);
  }
  // 60,000 values: the sigma estimate has a 0.3 % standard error; 2 % is ~7 of them.
  const double sigma = std::sqrt(ss / (3.0 * K));
  EXPECT_NEAR(sigma / (p.noise_density.x() * std::sqrt(kRateHz)), 1.0, 0.02);
}

TEST(AccelSimulator, BiasRandomWalkGrowsWithTime) {
  bn::AccelErrorParams p;
  p.noise_density = Vec3::Zero();
  const double T_s = 20.0;
  const int runs = 400;
  double var = 0.0;
  for (int r = 0; r < runs; ++r) {
    bn::AccelSimulator acc(p, kRateHz, bn::SeedStream{11, static_cast<uint64_t>(r), 0});
    for (int k = 0; k * 1.0 / kRateHz <= T_s; ++k) acc.Measure(k / kRateHz, Vec3::Zero());
    var += acc.Bias().squaredNorm() / (3.0 * runs);
  }
  // Var b(T) = N_rw^2 T; 1,200 values: 4 % standard error, 15 % bound.
  EXPECT_NEAR(var / (p.random_walk.x() * p.random_walk.x() * T_s), 1.0, 0.15);
}

TEST(AccelSimulator, DefaultsAreMpu9150AndIdealIsIdeal) {
  const bn::AccelErrorParams d;
  EXPECT_NEAR(d.noise_density.x(), 400e-6 * 9.80665, 1e-12);  // 400 ug/sqrt(Hz)
  const bn::ImuErrorParams ideal = bn::Preset("ideal");
  EXPECT_EQ(ideal.accel.noise_density, Vec3::Zero());
  EXPECT_EQ(ideal.accel.random_walk, Vec3::Zero());
  bn::AccelSimulator acc(ideal.accel, kRateHz, bn::SeedStream{1, 0, 0});
  EXPECT_EQ(acc.Measure(0.0, Vec3(1, 2, 3)), Vec3(1, 2, 3));
}

TEST(AccelSimulator, StreamsAreItsOwn) {
  // Different IMUs and tracks draw differently; the same stream repeats exactly.
  const bn::AccelErrorParams p;
  bn::AccelSimulator a(p, kRateHz, bn::SeedStream{5, 2, 0}), b(p, kRateHz, bn::SeedStream{5, 2, 0}),
      c(p, kRateHz, bn::SeedStream{5, 2, 1});
  const Vec3 xa = a.Measure(0.0, Vec3::Zero()), xb = b.Measure(0.0, Vec3::Zero()), xc = c.Measure(0.0, Vec3::Zero());
  EXPECT_EQ(xa, xb);
  EXPECT_NE(xa, xc);
  // The accelerometer's terms are not any gyro term's.
  for (auto t : {bn::NoiseTerm::kAccelWhite, bn::NoiseTerm::kAccelRandomWalk, bn::NoiseTerm::kAccelTurnOn})
    for (auto g : {bn::NoiseTerm::kWhite, bn::NoiseTerm::kRandomWalk, bn::NoiseTerm::kTurnOn})
      EXPECT_NE(bn::SeedFor(5, 2, 0, t), bn::SeedFor(5, 2, 0, g));
}

TEST(AccelSimulator, BadParametersNameTheKey) {
  bn::AccelErrorParams p;
  p.C(0, 1) = 0.01;
  try {
    bn::AccelSimulator acc(p, kRateHz, bn::SeedStream{}, "imu2");
    FAIL() << "no exception";
  } catch (const bn::ParamError& e) {
    EXPECT_EQ(e.term(), "accelerometer_C");
    EXPECT_NE(std::string(e.what()).find("imu2: accelerometer_C must be lower triangular"), std::string::npos)
        << e.what();
  }
  p = bn::AccelErrorParams{};
  p.noise_density.y() = -1.0;
  try {
    bn::Validate(p, "imu0");
    FAIL() << "no exception";
  } catch (const bn::ParamError& e) {
    EXPECT_EQ(e.term(), "accelerometer_noise_density");
  }
}

}  // namespace
