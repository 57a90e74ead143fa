// Statistical and analytic tests of the gyro error models (noise/). Every random test uses a fixed
// seed; tolerances are stated from the sample size.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <set>

#include "bacsim/fusion/gyro_model.h"
#include "bacsim/noise/allan.h"
#include "bacsim/noise/gyro_simulator.h"

namespace bn = bacsim::noise;
using bn::Mat3;
using bn::Vec3;

namespace {

constexpr double kRateHz = 342.0;

// Readings of one IMU held still (or at a constant true rate) for n samples at rate_hz.
struct Recording {
  std::vector<Vec3> y, b, scale;
  std::vector<double> Axis(const std::vector<Vec3>& v, int a) const {
    std::vector<double> out(v.size());
    for (size_t k = 0; k < v.size(); ++k) out[k] = v[k][a];
    return out;
  }
};

Recording Record(const bn::ImuErrorParams& p, double rate_hz, long long n, bn::SeedStream seeds,
                 const Vec3& w = Vec3::Zero()) {
  bn::GyroSimulator sim(p, rate_hz, seeds);
  Recording r;
  r.y.reserve(n);
  r.b.reserve(n);
  r.scale.reserve(n);
  for (long long k = 0; k < n; ++k) {
    r.y.push_back(sim.Measure(k / rate_hz, w));
    r.b.push_back(sim.Truth().b);
    r.scale.push_back(sim.Truth().scale);
  }
  return r;
}

double Mean(const std::vector<double>& x) {
  double s = 0.0;
  for (double v : x) s += v;
  return s / x.size();
}

double Std(const std::vector<double>& x) {
  const double m = Mean(x);
  double s = 0.0;
  for (double v : x) s += (v - m) * (v - m);
  return std::sqrt(s / (x.size() - 1));
}

double Correlation(const std::vector<double>& x, const std::vector<double>& y) {
  const double mx = Mean(x), my = Mean(y);
  double sxy = 0, sxx = 0, syy = 0;
  for (size_t k = 0; k < x.size(); ++k) {
    sxy += (x[k] - mx) * (y[k] - my);
    sxx += (x[k] - mx) * (x[k] - mx);
    syy += (y[k] - my) * (y[k] - my);
  }
  return sxy / std::sqrt(sxx * syy);
}

double AdevAt(const std::vector<double>& y, double rate_hz, double tau_s) {
  const long long m = std::llround(tau_s * rate_hz);
  return bn::OverlappingAllanDeviation(y, rate_hz, {m}).at(0).adev;
}

::testing::AssertionResult RelNear(double value, double expected, double rel_tol) {
  const double rel = std::abs(value - expected) / std::abs(expected);
  if (std::getenv("BACSIM_TEST_VERBOSE"))
    std::printf("  recovered %.6g, configured %.6g, relative error %.2f %%\n", value, expected, 100.0 * rel);
  if (rel <= rel_tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << value << " vs expected " << expected << ": relative error " << rel << " > "
                                       << rel_tol;
}

}  // namespace

// Allan deviation of white noise only: sigma(tau = 1 s) = N. 600 s of data give ~600 independent
// 1 s clusters, so the ADEV's relative standard error is about 1/sqrt(2 * 600) = 3 %; 10 % is
// more than 3 standard errors.
TEST(Allan, WhiteNoiseDensityAtOneSecond) {
  bn::ImuErrorParams p;
  p.gyroscope_noise_density = Vec3(8.73e-5, 1.5e-4, 4.0e-5);
  const Recording r = Record(p, kRateHz, static_cast<long long>(600 * kRateHz), {7, 0, 0});
  for (int a = 0; a < 3; ++a)
    EXPECT_TRUE(RelNear(AdevAt(r.Axis(r.y, a), kRateHz, 1.0), p.gyroscope_noise_density[a], 0.10)) << "axis " << a;
}

// Random walk only: sigma(tau = 3 s) = K. 3600 s give 1200 independent 3 s clusters (~3 %).
TEST(Allan, RandomWalkAtThreeSeconds) {
  bn::ImuErrorParams p;
  p.gyroscope_random_walk = Vec3(3.0e-5, 1.0e-4, 1.0e-5);
  const Recording r = Record(p, kRateHz, static_cast<long long>(3600 * kRateHz), {8, 0, 0});
  for (int a = 0; a < 3; ++a)
    EXPECT_TRUE(RelNear(AdevAt(r.Axis(r.y, a), kRateHz, 3.0), p.gyroscope_random_walk[a], 0.10)) << "axis " << a;
}

// Both together, MPU-9150 white noise plus a visible random walk (crossover near 1.5 s): a
// weighted least-squares fit of AVAR(tau) = N^2 / tau + K^2 tau / 3 over 0.1 s..360 s recovers both.
TEST(Allan, WhiteNoiseAndRandomWalkTogether) {
  bn::ImuErrorParams p;
  p.gyroscope_noise_density = Vec3::Constant(8.73e-5);
  p.gyroscope_random_walk = Vec3::Constant(1.0e-4);
  const double T_s = 3600.0;
  const Recording r = Record(p, kRateHz, static_cast<long long>(T_s * kRateHz), {9, 0, 0});
  std::vector<long long> m;
  for (const long long v : bn::LogSpacedClusterSizes(static_cast<long long>(T_s * kRateHz), 8))
    if (v >= 34 && v <= 0.1 * T_s * kRateHz) m.push_back(v);
  for (int a = 0; a < 3; ++a) {
    const auto adev = bn::OverlappingAllanDeviation(r.Axis(r.y, a), kRateHz, m);
    // Each point's relative variance ~ tau / T: rows scaled by sqrt(T / tau) / AVAR.
    Eigen::MatrixXd A(adev.size(), 2);
    Eigen::VectorXd rhs(adev.size());
    for (size_t j = 0; j < adev.size(); ++j) {
      const double tau = adev[j].tau_s, avar = adev[j].adev * adev[j].adev;
      const double w = std::sqrt(T_s / tau) / avar;
      A(j, 0) = w / tau;
      A(j, 1) = w * tau / 3.0;
      rhs(j) = w * avar;
    }
    const Eigen::Vector2d x = A.colPivHouseholderQr().solve(rhs);
    EXPECT_TRUE(RelNear(std::sqrt(x(0)), p.gyroscope_noise_density[a], 0.10)) << "N, axis " << a;
    EXPECT_TRUE(RelNear(std::sqrt(x(1)), p.gyroscope_random_walk[a], 0.10)) << "K, axis " << a;
  }
}

// Gauss-Markov bias: stationary sigma and autocorrelation exp(-1) at lag tau. Sampled at 10 Hz
// (the discretisation is exact at any step) over T = 1e5 s = 5e4 tau: the sample variance's
// relative standard error is sqrt(2 tau / T) = 0.6 % (tolerance 3 %); the lag-tau correlation's
// standard error is about sqrt(tau / T) = 0.5 % (tolerance 0.03).
TEST(GaussMarkov, StationaryVarianceAndCorrelationTime) {
  bn::ImuErrorParams p;
  p.bias_gm.sigma = Vec3(1e-3, 2e-3, 5e-4);
  p.bias_gm.tau_s = Vec3(2.0, 2.0, 2.0);
  const double rate_hz = 10.0;
  const Recording r = Record(p, rate_hz, 1000000, {11, 0, 0});
  const int lag = 20;  // tau * rate
  for (int a = 0; a < 3; ++a) {
    const auto x = r.Axis(r.y, a);
    EXPECT_TRUE(RelNear(Std(x) * Std(x), p.bias_gm.sigma[a] * p.bias_gm.sigma[a], 0.03)) << a;
    const std::vector<double> x0(x.begin(), x.end() - lag), x1(x.begin() + lag, x.end());
    EXPECT_NEAR(Correlation(x0, x1), std::exp(-1.0), 0.03) << "axis " << a;
  }
}

TEST(GaussMarkov, GammaMatchesPaperForm) {
  const double dt_s = 1.0 / kRateHz;
  for (const double tau : {0.1, 2.0, 100.0, 1e6}) {
    EXPECT_NEAR(1.0 - bn::GaussMarkovPhi(tau, dt_s), bacsim::fusion::GammaFromTau(tau, dt_s), 1e-15);
    const double phi = bn::GaussMarkovPhi(tau, dt_s);
    EXPECT_NEAR(bn::GaussMarkovStepSigma(1.0, tau, dt_s), std::sqrt(1.0 - phi * phi), 1e-12);
  }
}

// Uneven steps keep the process stationary (exact discretisation per step).
TEST(GaussMarkov, UnevenStepsStayStationary) {
  bn::ImuErrorParams p;
  p.bias_gm.sigma = Vec3::Constant(1e-3);
  p.bias_gm.tau_s = Vec3::Constant(1.0);
  bn::GyroSimulator sim(p, 10.0, {12, 0, 0});
  std::vector<double> x;
  double t = 0.0;
  for (int k = 0; k < 200000; ++k) {
    t += (k % 2 == 0) ? 0.05 : 0.35;
    x.push_back(sim.Measure(t, Vec3::Zero()).x());
  }
  // 200000 samples over 4e4 tau: relative error of the variance ~ 1 %; tolerance 5 %.
  EXPECT_TRUE(RelNear(Std(x), 1e-3, 0.05));
}

TEST(OutputStage, QuantisationGivesWholeLsbs) {
  const bn::ImuErrorParams p = bn::Preset("mpu9150");
  const Recording r = Record(p, kRateHz, 20000, {13, 0, 0}, Vec3(0.3, -0.7, 1.1));
  std::set<long long> distinct;
  for (const Vec3& y : r.y)
    for (int a = 0; a < 3; ++a) {
      const double q = y[a] / p.quantisation_lsb;
      ASSERT_NEAR(q, std::round(q), 1e-6);
      distinct.insert(std::llround(q));
    }
  EXPECT_GT(distinct.size(), 30u);  // noise spans many LSBs: not stuck on one level
}

TEST(OutputStage, SaturationClamps) {
  bn::ImuErrorParams p = bn::Preset("mpu9150");
  const Recording r = Record(p, kRateHz, 1000, {14, 0, 0}, Vec3(10.0, -10.0, 1.0));
  const double top = std::floor(p.saturation_range / p.quantisation_lsb) * p.quantisation_lsb;
  for (const Vec3& y : r.y) {
    EXPECT_DOUBLE_EQ(y.x(), top);
    EXPECT_DOUBLE_EQ(y.y(), -top);
    EXPECT_LT(std::abs(y.z() - 1.0), 0.05);
  }
  p.quantisation_lsb = 0.0;  // saturation alone clamps exactly at the range
  const Recording r2 = Record(p, kRateHz, 100, {14, 0, 0}, Vec3(10.0, -10.0, 1.0));
  for (const Vec3& y : r2.y) {
    EXPECT_EQ(y.x(), p.saturation_range);
    EXPECT_EQ(y.y(), -p.saturation_range);
  }
}

TEST(Seeds, SameSeedSameStreamOtherSeedOther) {
  bn::ImuErrorParams p = bn::Preset("mpu9150");
  p.bias_regime.sigma = Vec3::Constant(1e-3);
  p.scale_drift.sigma = Vec3::Constant(1e-3);
  const Recording a = Record(p, kRateHz, 5000, {21, 3, 1}, Vec3(0.5, 0.2, -0.1));
  const Recording b = Record(p, kRateHz, 5000, {21, 3, 1}, Vec3(0.5, 0.2, -0.1));
  const Recording c = Record(p, kRateHz, 5000, {22, 3, 1}, Vec3(0.5, 0.2, -0.1));
  int differ = 0;
  for (size_t k = 0; k < a.y.size(); ++k) {
    ASSERT_EQ(a.y[k], b.y[k]) << k;
    ASSERT_EQ(a.b[k], b.b[k]) << k;
    differ += (a.y[k] != c.y[k]);
  }
  EXPECT_GT(differ, 4900);
}

// White noise of different tracks, IMUs and base seeds: |r| < 4.5 / sqrt(n) (4.5 sigma of the
// null distribution) for n = 1e5.
TEST(Seeds, TracksAndImusAreIndependent) {
  bn::ImuErrorParams p;
  p.gyroscope_noise_density = Vec3::Constant(1e-4);
  const long long n = 100000;
  const double tol = 4.5 / std::sqrt(double(n));
  const Recording t0 = Record(p, kRateHz, n, {5, 0, 0});
  for (const bn::SeedStream s :
       {bn::SeedStream{5, 1, 0}, bn::SeedStream{5, 2, 0}, bn::SeedStream{5, 0, 1}, bn::SeedStream{6, 0, 0}}) {
    const Recording o = Record(p, kRateHz, n, s);
    for (int a = 0; a < 3; ++a)
      EXPECT_LT(std::abs(Correlation(t0.Axis(t0.y, a), o.Axis(o.y, a))), tol)
          << "track " << s.track << " imu " << s.imu << " axis " << a;
  }
  // Axes of one IMU are independent of each other too.
  EXPECT_LT(std::abs(Correlation(t0.Axis(t0.y, 0), t0.Axis(t0.y, 1))), tol);
  EXPECT_NE(bn::SeedFor(1, 0, 0, bn::NoiseTerm::kWhite), bn::SeedFor(1, 0, 0, bn::NoiseTerm::kBiasGm));
}

// Switching a term on changes nothing in the others' draws: with C = I and no output stage, the
// output with extra bias terms minus their true bias is the white-only output, bit for bit up to
// round-off.
TEST(Seeds, TermsHaveSeparateStreams) {
  bn::ImuErrorParams white;
  white.gyroscope_noise_density = Vec3::Constant(1e-4);
  bn::ImuErrorParams more = white;
  more.turn_on_bias = Vec3::Constant(1e-3);
  more.bias_gm.sigma = Vec3::Constant(1e-3);
  more.bias_regime.sigma = Vec3::Constant(1e-3);
  more.gyroscope_random_walk = Vec3::Constant(1e-4);
  const Recording a = Record(white, kRateHz, 3000, {31, 0, 0});
  const Recording b = Record(more, kRateHz, 3000, {31, 0, 0});
  for (size_t k = 0; k < a.y.size(); ++k) EXPECT_LT((b.y[k] - b.b[k] - a.y[k]).norm(), 1e-15) << k;
}

// The paper's convention, eq. (3): the sensor output satisfies w_I = C w_meas - b exactly (no
// white noise), with C and b the reported truth, including time-varying scale errors.
TEST(Convention, CorrectedOutputIsTrueRate) {
  bn::ImuErrorParams p;
  p.C = bn::CFromScaleAndCrossAxis(Vec3(0.02, -0.01, 0.015), Vec3(0.01, -0.02, 0.005));
  p.gyroscope_bias = Vec3(1e-3, -2e-3, 5e-4);
  p.bias_gm.sigma = Vec3::Constant(1e-3);
  p.scale_drift.sigma = Vec3(0.01, 0.0, 0.02);
  p.scale_drift.tau_s = Vec3::Constant(1.0);
  p.scale_regime.sigma = Vec3(0.0, 0.01, 0.0);
  p.scale_regime.mean_dwell_s = Vec3::Constant(0.5);
  bn::GyroSimulator sim(p, kRateHz, {41, 0, 0});
  std::mt19937_64 rng(3);
  std::normal_distribution<double> g(0.0, 1.0);
  for (int k = 0; k < 2000; ++k) {
    const Vec3 w(g(rng), g(rng), g(rng));
    const Vec3 y = sim.Measure(k / kRateHz, w);
    EXPECT_LT((sim.Truth().C * y - sim.Truth().b - w).norm(), 1e-12) << k;
    EXPECT_EQ(sim.Truth().C(0, 1), 0.0);
  }
  // A positive bias makes a still sensor read high (C = I).
  bn::ImuErrorParams q;
  q.gyroscope_bias = Vec3(1e-3, 0.0, 0.0);
  bn::GyroSimulator s2(q, kRateHz, {41, 0, 0});
  EXPECT_DOUBLE_EQ(s2.Measure(0.0, Vec3::Zero()).x(), 1e-3);
  // A positive scale error makes it read high: C^-1 = diag(1 + s).
  EXPECT_NEAR(bn::CFromScaleAndCrossAxis(Vec3(0.02, 0, 0), Vec3::Zero())(0, 0), 1.0 / 1.02, 1e-15);
}

TEST(Convention, NonlinearityGSensitivityTemperature) {
  bn::ImuErrorParams p;
  p.scale_nonlinearity = Vec3(1e-3, 0.0, 0.0);
  p.g_sensitivity = Mat3::Zero();
  p.g_sensitivity(2, 2) = 2e-4;
  p.bias_temp_coeff = Vec3(0.0, 1e-4, 0.0);
  p.scale_temp_coeff = Vec3(0.0, 0.0, 1e-3);
  p.temperature.ramp_degc_per_s = 0.5;
  bn::GyroSimulator sim(p, kRateHz, {42, 0, 0});
  const Vec3 w(2.0, 1.0, 1.0), f(0.0, 0.0, 9.81);
  for (int k = 0; k < 100; ++k) {
    const double t = k / kRateHz, dT = 0.5 * t;
    const Vec3 y = sim.Measure(t, w, f);
    EXPECT_NEAR(y.x(), 2.0 + 1e-3 * 4.0, 1e-14);
    EXPECT_NEAR(y.y(), 1.0 + 1e-4 * dT, 1e-14);
    EXPECT_NEAR(y.z(), (1.0 + 1e-3 * dT) * (1.0 + 2e-4 * 9.81), 1e-14);
    EXPECT_NEAR(sim.Truth().temperature_degc, 25.0 + dT, 1e-12);
  }
  // The explicit-temperature overload overrides the profile.
  bn::GyroSimulator s2(p, kRateHz, {42, 0, 0});
  EXPECT_NEAR(s2.Measure(0.0, w, f, 35.0).y(), 1.0 + 1e-3, 1e-14);
}

// Per-axis, per-IMU systematic errors: each kind configured on one axis of one IMU only shows
// there (exactly zero elsewhere), with about the configured size.
struct KindCase {
  const char* name;
  bool on_scale;  // the error shows in truth.scale (else in truth.b)
  void (*set)(bn::ImuErrorParams*, const Vec3&);
};

class SystematicPerAxis : public ::testing::TestWithParam<KindCase> {};

TEST_P(SystematicPerAxis, OnlyConfiguredAxisAndImu) {
  const KindCase kc = GetParam();
  // IMU 0 has the error on y, IMU 1 on z, IMU 2 none.
  const std::vector<Vec3> mags = {Vec3(0, 2e-3, 0), Vec3(0, 0, 5e-3), Vec3::Zero()};
  const double rate_hz = 50.0;
  const long long n = 100000;  // 2000 s: 400 regimes of 5 s, 400 correlation times of 5 s
  for (int imu = 0; imu < 3; ++imu) {
    bn::ImuErrorParams p;
    kc.set(&p, mags[imu]);
    const Recording r = Record(p, rate_hz, n, {51, 0, static_cast<std::uint64_t>(imu)}, Vec3(0.5, 0.5, 0.5));
    for (int a = 0; a < 3; ++a) {
      const auto x = r.Axis(kc.on_scale ? r.scale : r.b, a);
      const auto other = r.Axis(kc.on_scale ? r.b : r.scale, a);
      EXPECT_EQ(Std(other), 0.0);
      if (mags[imu][a] == 0.0) {
        EXPECT_EQ(Std(x), 0.0) << kc.name << " imu " << imu << " axis " << a;
        EXPECT_EQ(Std(r.Axis(r.y, a)), 0.0) << kc.name << " imu " << imu << " axis " << a;
      } else {
        // 400 independent pieces: relative error of the std ~ 1/sqrt(800) = 3.5 %; allow 20 %.
        EXPECT_TRUE(RelNear(Std(x), mags[imu][a], 0.20)) << kc.name << " imu " << imu;
        // Measured output moves with the error on that axis only.
        const auto y = r.Axis(r.y, a);
        EXPECT_GT(Std(y), 0.0);
      }
    }
  }
}

INSTANTIATE_TEST_SUITE_P(Kinds, SystematicPerAxis,
                         ::testing::Values(KindCase{"bias_drift", false,
                                                    [](bn::ImuErrorParams* p, const Vec3& m) {
                                                      p->bias_drift.sigma = m;
                                                      p->bias_drift.tau_s = Vec3::Constant(5.0);
                                                    }},
                                           KindCase{"scale_drift", true,
                                                    [](bn::ImuErrorParams* p, const Vec3& m) {
                                                      p->scale_drift.sigma = m;
                                                      p->scale_drift.tau_s = Vec3::Constant(5.0);
                                                    }},
                                           KindCase{"bias_regime", false,
                                                    [](bn::ImuErrorParams* p, const Vec3& m) {
                                                      p->bias_regime.sigma = m;
                                                      p->bias_regime.mean_dwell_s = Vec3::Constant(5.0);
                                                    }},
                                           KindCase{"scale_regime", true,
                                                    [](bn::ImuErrorParams* p, const Vec3& m) {
                                                      p->scale_regime.sigma = m;
                                                      p->scale_regime.mean_dwell_s = Vec3::Constant(5.0);
                                                    }}),
                         [](const ::testing::TestParamInfo<KindCase>& info) { return std::string(info.param.name); });

// Regime switching: piecewise constant, with about T / dwell switches (Poisson: mean 400, sd 20;
// tolerance 5 sd) on the configured axis.
TEST(Regime, SwitchCountMatchesDwell) {
  bn::ImuErrorParams p;
  p.bias_regime.sigma = Vec3(1e-3, 1e-3, 0.0);
  p.bias_regime.mean_dwell_s = Vec3(5.0, 50.0, 5.0);
  const Recording r = Record(p, 50.0, 100000, {61, 0, 0});
  int switches_x = 0, switches_y = 0, switches_z = 0;
  for (size_t k = 1; k < r.b.size(); ++k) {
    switches_x += r.b[k].x() != r.b[k - 1].x();
    switches_y += r.b[k].y() != r.b[k - 1].y();
    switches_z += r.b[k].z() != r.b[k - 1].z();
  }
  EXPECT_NEAR(switches_x, 400, 100);
  EXPECT_NEAR(switches_y, 40, 32);  // mean 40, sd 6.3
  EXPECT_EQ(switches_z, 0);
}

TEST(Schedule, PiecewiseConstantSteps) {
  bn::ImuErrorParams p;
  p.schedule = {{2.0, Vec3(0, 1e-2, 0), Vec3::Zero()}, {5.0, Vec3::Zero(), Vec3(0, 0, 0.05)}};
  bn::GyroSimulator sim(p, 10.0, {71, 0, 0});
  for (int k = 0; k < 80; ++k) {
    const double t = k / 10.0;
    const Vec3 y = sim.Measure(t, Vec3::Ones());
    const bool first = t >= 2.0 && t < 5.0, second = t >= 5.0;
    EXPECT_NEAR(y.y(), 1.0 + (first ? 1e-2 : 0.0), 1e-15) << t;
    EXPECT_NEAR(y.z(), second ? 1.05 : 1.0, 1e-15) << t;
    EXPECT_EQ(y.x(), 1.0);
  }
}

// Turn-on bias: constant within a track, N(0, sigma^2) across tracks (400 tracks: relative error
// of the std 3.5 %; tolerance 15 %).
TEST(TurnOn, ConstantPerTrackRandomAcross) {
  bn::ImuErrorParams p;
  p.turn_on_bias = Vec3(1e-3, 0.0, 2e-3);
  std::vector<double> bx, bz;
  for (std::uint64_t track = 0; track < 400; ++track) {
    const Recording r = Record(p, kRateHz, 50, {81, track, 0});
    EXPECT_EQ(r.y.front(), r.y.back());
    EXPECT_EQ(r.y.front().y(), 0.0);
    bx.push_back(r.y.front().x());
    bz.push_back(r.y.front().z());
  }
  EXPECT_TRUE(RelNear(Std(bx), 1e-3, 0.15));
  EXPECT_TRUE(RelNear(Std(bz), 2e-3, 0.15));
}

TEST(Params, ValidationNamesTheTerm) {
  auto expect_error = [](const bn::ImuErrorParams& p, const std::string& fragment) {
    try {
      bn::Validate(p, "imu2");
      ADD_FAILURE() << "no error for " << fragment;
    } catch (const std::invalid_argument& e) {
      EXPECT_NE(std::string(e.what()).find(fragment), std::string::npos) << e.what();
      EXPECT_NE(std::string(e.what()).find("imu2"), std::string::npos) << e.what();
    }
  };
  bn::ImuErrorParams p;
  p.gyroscope_noise_density.y() = -1e-4;
  expect_error(p, "gyroscope_noise_density");
  p = bn::ImuErrorParams();
  p.bias_gm.tau_s.z() = 0.0;
  expect_error(p, "bias_gm.tau_s");
  p = bn::ImuErrorParams();
  p.scale_regime.mean_dwell_s.x() = -1.0;
  expect_error(p, "scale_regime.mean_dwell_s");
  p = bn::ImuErrorParams();
  p.C(2, 2) = 0.0;
  expect_error(p, "singular");
  p = bn::ImuErrorParams();
  p.C(0, 2) = 0.01;
  expect_error(p, "lower triangular");
  p.allow_full_c = true;
  EXPECT_NO_THROW(bn::Validate(p, "imu2"));
  EXPECT_THROW(bn::Preset("mpu6050"), std::invalid_argument);
  EXPECT_THROW(bn::GyroSimulator(bn::ImuErrorParams(), 0.0, {}), std::invalid_argument);
  bn::GyroSimulator sim(bn::ImuErrorParams(), kRateHz, {});
  sim.Measure(1.0, Vec3::Zero());
  EXPECT_THROW(sim.Measure(1.0, Vec3::Zero()), std::invalid_argument);
}

// The preset carries the datasheet figures it cites.
TEST(Params, Mpu9150PresetFigures) {
  const double deg = M_PI / 180.0;
  const bn::ImuErrorParams p = bn::Preset("mpu9150");
  EXPECT_NEAR(p.gyroscope_noise_density.x(), 0.005 * deg, 1e-15);
  EXPECT_NEAR(p.quantisation_lsb, deg / 131.0, 1e-15);
  EXPECT_NEAR(p.saturation_range, 250.0 * deg, 1e-12);
  EXPECT_NEAR(p.g_sensitivity(0, 0), 0.1 * deg / 9.80665, 1e-15);
  // Discrete white sigma at 342 Hz: 0.005 * sqrt(342) = 0.092 deg/s.
  EXPECT_NEAR(p.WhiteSigma(342.0).x() / deg, 0.005 * std::sqrt(342.0), 1e-12);
  EXPECT_NO_THROW(bn::Validate(p, "mpu9150"));
}

// A full C is the paper's model with another mounting: C = Q L.
TEST(Params, FullCAsLowerTriangularAndRotation) {
  Mat3 C;
  C << 1.01, 0.02, -0.015, -0.01, 0.98, 0.03, 0.025, -0.02, 1.02;
  const bn::LowerTriangularForm f = bn::FullToLowerTriangular(C);
  EXPECT_LT((f.Q * f.L - C).norm(), 1e-14);
  EXPECT_LT((f.Q.transpose() * f.Q - Mat3::Identity()).norm(), 1e-14);
  EXPECT_NEAR(f.Q.determinant(), 1.0, 1e-14);
  for (int a = 0; a < 3; ++a) EXPECT_GT(f.L(a, a), 0.0);
  EXPECT_EQ(f.L(0, 1), 0.0);
  EXPECT_EQ(f.L(0, 2), 0.0);
  EXPECT_EQ(f.L(1, 2), 0.0);
}

TEST(Batch, SimulateGyrosMatchesPerImuSimulators) {
  std::vector<bn::ImuErrorParams> ps(2, bn::Preset("mpu9150"));
  ps[1].bias_drift.sigma = Vec3(0, 1e-3, 0);
  bacsim::fusion::MultiImuSeries truth;
  const int K = 500;
  truth.w = Eigen::MatrixXd::Random(6, K);
  for (int k = 0; k < K; ++k) truth.t_s.push_back(k / kRateHz);
  std::vector<bn::GyroTruthSeries> gt;
  const auto out = bn::SimulateGyros(ps, kRateHz, 91, 4, truth, nullptr, &gt);
  ASSERT_EQ(gt.size(), 2u);
  for (int i = 0; i < 2; ++i) {
    bn::GyroSimulator sim(ps[i], kRateHz, {91, 4, static_cast<std::uint64_t>(i)});
    for (int k = 0; k < K; ++k) {
      ASSERT_EQ(out.Rate(i, k), sim.Measure(truth.t_s[k], truth.Rate(i, k))) << i << " " << k;
      ASSERT_EQ(gt[i].b[k], sim.Truth().b);
    }
  }
  EXPECT_THROW(bn::SimulateGyros({ps[0]}, kRateHz, 1, 0, truth), std::invalid_argument);
}
