// Analytic and property tests of the gyro model, integration, AVE, BAC and the open loop.
#include <gtest/gtest.h>

#include <random>

#include "bacsim/fusion/estimators.h"
#include "bacsim/fusion/gyro_model.h"
#include "bacsim/fusion/integration.h"
#include "bacsim/fusion/open_loop.h"

namespace bf = bacsim::fusion;
namespace bc = bacsim::core;

namespace {

// The synthetic truth below is integrated under the paper's Assumption 1 (each sample held over
// its interval), so the estimators are integrated the same way, not with the library's default.
constexpr bf::RateHold kAssumption1 = bf::RateHold::kZeroOrder;

constexpr double kRateHz = 342.0;

// A smooth multi-axis Master-frame rate [rad/s].
bc::Vec3 TrueRateM(double t_s) {
  return bc::Vec3(0.8 * std::sin(2.1 * t_s) + 0.3 * std::sin(5.3 * t_s + 0.4),
                  0.6 * std::cos(1.7 * t_s + 0.2) - 0.2 * std::sin(4.1 * t_s),
                  0.7 * std::sin(1.3 * t_s + 1.0) + 0.25 * std::cos(6.2 * t_s));
}

struct Synthetic {
  std::vector<bf::GyroCalibration> calibs;  // what the fusion core is told (exact here)
  bf::MultiImuSeries series;                // measured rates
  std::vector<bc::Mat3> R_w_m_true;         // true orientation at each sample
};

// N IMUs at R_m_i; IMU `bad_imu` gets a scale error on axis `bad_axis` that the calibration does
// not know (a systematic error), all get white noise of sigma [rad/s].
Synthetic MakeSynthetic(const std::vector<bc::Mat3>& R_m_i, double seconds, int bad_imu, int bad_axis, double bad_scale,
                        double sigma, uint64_t seed) {
  Synthetic s;
  const int n = static_cast<int>(R_m_i.size());
  const int K = static_cast<int>(seconds * kRateHz) + 1;
  s.calibs.resize(n);
  for (int i = 0; i < n; ++i) s.calibs[i].R_m_i = R_m_i[i];
  s.series.w.resize(3 * n, K);
  std::mt19937_64 rng(seed);
  std::normal_distribution<double> g(0.0, sigma);
  bc::Mat3 R = bc::Mat3::Identity();
  for (int k = 0; k < K; ++k) {
    const double t = k / kRateHz;
    s.series.t_s.push_back(t);
    s.R_w_m_true.push_back(R);
    const bc::Vec3 w_m = TrueRateM(t);
    for (int i = 0; i < n; ++i) {
      bc::Vec3 w_i = R_m_i[i].transpose() * w_m;
      if (i == bad_imu) w_i(bad_axis) *= bad_scale;
      s.series.w.block<3, 1>(3 * i, k) = w_i + bc::Vec3(g(rng), g(rng), g(rng));
    }
    R = bf::IntegrateStep(R, w_m, 1.0 / kRateHz);  // truth is exact under Assumption 1
  }
  return s;
}

std::vector<bc::Mat3> ThreeMountings() {
  return {bc::Mat3::Identity(), bc::Exp(bc::Vec3(0.05, -0.03, 0.04)), bc::Exp(bc::Vec3(-0.04, 0.06, -0.02))};
}

std::vector<bc::Vec3> ZeroBiases(int n) { return std::vector<bc::Vec3>(n, bc::Vec3::Zero()); }

// The per-IMU estimates over [0, K) each IMU alone would give (the "replay" criterion).
std::vector<std::vector<bc::Mat3>> ReplayEach(const Synthetic& s) {
  std::vector<std::vector<bc::Mat3>> est;
  for (int i = 0; i < static_cast<int>(s.calibs.size()); ++i)
    est.push_back(bf::IntegrateFusion(bf::MakeSingle(s.calibs, ZeroBiases(s.calibs.size()), i), s.R_w_m_true[0],
                                      s.series, kAssumption1));
  return est;
}

bf::MultiImuSeries Slice(const bf::MultiImuSeries& s, int from, int to) {
  bf::MultiImuSeries out;
  out.t_s.assign(s.t_s.begin() + from, s.t_s.begin() + to);
  out.w = s.w.middleCols(from, to - from);
  return out;
}

}  // namespace

TEST(GyroModel, CorrectRateAndBiasProcess) {
  bc::Mat3 C = bc::Mat3::Identity();
  C(1, 0) = 0.01;
  C(2, 2) = 1.02;
  const bc::Vec3 w(1.0, 2.0, 3.0), b(0.1, 0.2, 0.3);
  EXPECT_TRUE(bf::CorrectRate(C, w, b).isApprox(bc::Vec3(0.9, 1.81, 2.76), 1e-15));
  const double gamma = bf::GammaFromTau(100.0, 0.01);
  EXPECT_NEAR(gamma, 1.0 - std::exp(-1e-4), 1e-16);
  EXPECT_TRUE(bf::PropagateBias(b, gamma, bc::Vec3::Zero()).isApprox(b * std::exp(-1e-4), 1e-15));
  EXPECT_EQ(bf::GammaFromTau(std::numeric_limits<double>::infinity(), 0.01), 0.0);
  EXPECT_THROW(bf::GammaFromTau(0.0, 0.01), std::invalid_argument);
}

TEST(GyroModel, CalibrationValidation) {
  bf::GyroCalibration c;
  EXPECT_NO_THROW(bf::ValidateCalibration(c, "imu0"));
  c.C(0, 1) = 0.01;
  try {
    bf::ValidateCalibration(c, "imu0");
    FAIL() << "upper-triangular element accepted";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("lower triangular"), std::string::npos) << e.what();
    EXPECT_NE(std::string(e.what()).find("imu0"), std::string::npos) << e.what();
  }
  c.C = bc::Mat3::Identity();
  c.C(2, 2) = 0.0;
  EXPECT_THROW(bf::ValidateCalibration(c, "imu0"), std::invalid_argument);
  c.C = bc::Mat3::Identity();
  c.R_m_i = 2.0 * bc::Mat3::Identity();
  EXPECT_THROW(bf::ValidateCalibration(c, "imu0"), std::invalid_argument);
}

// Constant rate w about x for T seconds must give Rx(w T), for even and uneven steps.
TEST(Integration, ConstantRateGivesAxisRotation) {
  const double w = 0.9, T = 3.0;
  std::vector<double> t = {0.0};
  std::mt19937_64 rng(3);
  std::uniform_real_distribution<double> u(0.001, 0.005);
  while (t.back() < T) t.push_back(std::min(T, t.back() + u(rng)));
  const std::vector<bc::Vec3> rates(t.size(), bc::Vec3(w, 0, 0));
  const auto R = bf::Integrate(bc::Mat3::Identity(), t, rates);
  EXPECT_LT(bc::AngleBetween(R.back(), bc::Rx(w * T)), 1e-12);
}

TEST(Integration, BadInputNamesTheSample) {
  std::vector<double> t = {0.0, 0.1, 0.1};
  std::vector<bc::Vec3> w(3, bc::Vec3::Zero());
  try {
    bf::Integrate(bc::Mat3::Identity(), t, w);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("t[2]"), std::string::npos) << e.what();
  }
  t = {0.0, 0.1, 0.2};
  w[1].x() = std::nan("");
  EXPECT_THROW(bf::Integrate(bc::Mat3::Identity(), t, w), std::invalid_argument);
  EXPECT_THROW(bf::Integrate(bc::Mat3::Identity(), t, std::vector<bc::Vec3>(2)), std::invalid_argument);

  bf::MultiImuSeries s;
  s.t_s = {0.0, 0.1};
  s.w = Eigen::MatrixXd::Zero(9, 3);
  EXPECT_THROW(bf::ValidateSeries(s, "test"), std::invalid_argument);  // 3 samples, 2 times
  s.w = Eigen::MatrixXd::Zero(8, 2);
  EXPECT_THROW(bf::ValidateSeries(s, "test"), std::invalid_argument);  // not 3 rows per IMU
  s.w = Eigen::MatrixXd::Zero(9, 2);
  s.w(4, 1) = std::numeric_limits<double>::infinity();
  try {
    bf::ValidateSeries(s, "test");
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("IMU 1 axis y at sample 1"), std::string::npos) << e.what();
  }
}

// IMUs mounted at different R_m_i see different rates but every estimator gives the true Master rate.
TEST(Estimators, DifferentMountingsGiveTheSameMasterRate) {
  const auto s = MakeSynthetic(ThreeMountings(), 0.5, -1, 0, 1.0, 0.0, 1);
  const auto b = ZeroBiases(3);
  std::vector<bf::LinearFusion> fusions = {bf::MakeSingle(s.calibs, b, 0), bf::MakeSingle(s.calibs, b, 1),
                                           bf::MakeSingle(s.calibs, b, 2), bf::MakeAve(s.calibs, b)};
  Eigen::MatrixXd mse(3, 3);
  mse << 1, 2, 3, 3, 1, 2, 2, 3, 1;
  const auto choice = bf::ChooseBestAxes(mse, s.calibs);
  EXPECT_EQ(choice.imu_of_axis, (std::array<int, 3>{0, 1, 2}));
  EXPECT_FALSE(choice.fallback);
  fusions.push_back(bf::MakeBac(choice, s.calibs, b));
  for (int k = 0; k < s.series.NumSamples(); k += 17)
    for (const auto& f : fusions)
      EXPECT_LT((f.Apply(s.series.w.col(k)) - TrueRateM(s.series.t_s[k])).norm(), 1e-12) << f.name;
}

TEST(Estimators, AveOfIdenticalNoiselessImusEqualsEachOne) {
  const auto s =
      MakeSynthetic({bc::Mat3::Identity(), bc::Mat3::Identity(), bc::Mat3::Identity()}, 0.2, -1, 0, 1.0, 0.0, 1);
  const std::vector<bc::Vec3> b(3, bc::Vec3(1e-3, -2e-3, 5e-4));
  const auto ave = bf::MakeAve(s.calibs, b);
  const auto one = bf::MakeSingle(s.calibs, b, 1);
  for (int k = 0; k < s.series.NumSamples(); ++k)
    EXPECT_LT((ave.Apply(s.series.w.col(k)) - one.Apply(s.series.w.col(k))).norm(), 1e-15);
}

TEST(Estimators, BiasAndScaleAreCorrected) {
  // One IMU with a known C and bias: the measured rate is C^-1 (w + b); the estimator undoes it.
  bf::GyroCalibration c;
  c.C << 1.01, 0, 0, 0.002, 0.99, 0, -0.003, 0.001, 1.02;
  c.R_m_i = bc::Exp(bc::Vec3(0.1, 0.2, -0.1));
  const bc::Vec3 b(0.01, -0.02, 0.005), w_m(0.3, -0.4, 0.5);
  const bc::Vec3 w_meas = c.C.inverse() * (c.R_m_i.transpose() * w_m + b);
  const auto f = bf::MakeSingle({c}, {b}, 0);
  EXPECT_LT((f.Apply(w_meas) - w_m).norm(), 1e-15);
}

// One axis of one IMU carries an unmodelled 2% scale error: BAC must never pick it and must beat AVE.
TEST(Estimators, BacAvoidsCorruptedAxisAndBeatsAve) {
  constexpr double kAided = 10.0, kOpen = 5.0;
  const int K_aided = static_cast<int>(kAided * kRateHz);
  constexpr int kWindow = 1000;
  for (uint64_t seed = 1; seed <= 10; ++seed) {
    for (int bad_axis = 0; bad_axis < 3; ++bad_axis) {
      const auto s = MakeSynthetic(ThreeMountings(), kAided + kOpen, 1, bad_axis, 1.02, 2e-3, seed);
      // Per-axis MSE of each IMU replayed alone over the aided part against the truth.
      auto est = ReplayEach(s);
      std::vector<bc::Mat3> ref(s.R_w_m_true.begin(), s.R_w_m_true.begin() + K_aided);
      for (auto& e : est) e.resize(K_aided);
      const auto mse = bf::WindowAxisMse(ref, est, s.calibs, kWindow);
      const auto choice = bf::ChooseBestAxes(mse, s.calibs);
      EXPECT_NE(choice.imu_of_axis[bad_axis], 1) << "seed " << seed << " axis " << bad_axis;
      // Open loop from the true orientation at the end of the aided part.
      const auto open = Slice(s.series, K_aided - 1, s.series.NumSamples());
      std::vector<bc::Mat3> truth(s.R_w_m_true.begin() + K_aided - 1, s.R_w_m_true.end());
      const auto b = ZeroBiases(3);
      const auto e_bac = bf::EvaluateOpenLoop(bf::MakeBac(choice, s.calibs, b), truth[0], open, truth, kAssumption1);
      const auto e_ave = bf::EvaluateOpenLoop(bf::MakeAve(s.calibs, b), truth[0], open, truth, kAssumption1);
      const int k2 = static_cast<int>(2.0 * kRateHz);
      EXPECT_LT(e_bac.angle_rad[k2], e_ave.angle_rad[k2]) << "seed " << seed << " axis " << bad_axis;
    }
  }
}

// With N = 2 BAC still composes a valid rate.
TEST(Estimators, BacWithTwoImus) {
  const std::vector<bc::Mat3> mount = {bc::Exp(bc::Vec3(0.02, 0.01, -0.03)), bc::Exp(bc::Vec3(-0.05, 0.04, 0.02))};
  const auto s = MakeSynthetic(mount, 0.3, -1, 0, 1.0, 0.0, 1);
  Eigen::MatrixXd mse(2, 3);
  mse << 1, 0.5, 2, 0.7, 1, 1;
  const auto choice = bf::ChooseBestAxes(mse, s.calibs);
  EXPECT_EQ(choice.imu_of_axis, (std::array<int, 3>{1, 0, 1}));
  const auto f = bf::MakeBac(choice, s.calibs, ZeroBiases(2));
  for (int k = 0; k < s.series.NumSamples(); k += 11)
    EXPECT_LT((f.Apply(s.series.w.col(k)) - TrueRateM(s.series.t_s[k])).norm(), 1e-12);
}

// IMU 2 mounted at 90 deg about z: its x axis is the Master y axis, so x from IMU 2 and y from
// IMU 1 are parallel. The fallback must choose a well-conditioned composition.
TEST(Estimators, CoplanarChoiceTriggersFallback) {
  const std::vector<bc::Mat3> mount = {bc::Mat3::Identity(), bc::Rz(M_PI / 2)};
  const auto s = MakeSynthetic(mount, 0.3, -1, 0, 1.0, 0.0, 1);
  Eigen::MatrixXd mse(2, 3);
  mse << 2.0, 1.0, 1.0,  // IMU 1: best y and z
      1.0, 3.0, 3.0;     // IMU 2: best x (which is parallel to IMU 1's y)
  const auto choice = bf::ChooseBestAxes(mse, s.calibs);
  EXPECT_TRUE(choice.fallback);
  EXPECT_LE(choice.condition, 5.0);
  // The best well-conditioned set: all three axes of IMU 1 (summed MSE 4.0).
  EXPECT_EQ(choice.imu_of_axis, (std::array<int, 3>{0, 0, 0}));
  const auto f = bf::MakeBac(choice, s.calibs, ZeroBiases(2));
  for (int k = 0; k < s.series.NumSamples(); k += 11)
    EXPECT_LT((f.Apply(s.series.w.col(k)) - TrueRateM(s.series.t_s[k])).norm(), 1e-12);
}

TEST(Estimators, BacBadInput) {
  std::vector<bf::GyroCalibration> one(1), two(2);
  EXPECT_THROW(bf::ChooseBestAxes(Eigen::MatrixXd::Ones(1, 3), one), std::invalid_argument);  // N < 2
  EXPECT_THROW(bf::ChooseBestAxes(Eigen::MatrixXd::Ones(3, 3), two), std::invalid_argument);  // shape
  Eigen::MatrixXd bad = Eigen::MatrixXd::Ones(2, 3);
  bad(1, 2) = std::nan("");
  EXPECT_THROW(bf::ChooseBestAxes(bad, two), std::invalid_argument);
  const std::vector<bc::Mat3> ref(10, bc::Mat3::Identity());
  const std::vector<std::vector<bc::Mat3>> est(2, ref);
  try {
    bf::WindowAxisMse(ref, est, two, 11);
    FAIL();
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("p = 11"), std::string::npos) << e.what();
  }
  EXPECT_THROW(bf::WindowAxisMse(ref, est, two, 0), std::invalid_argument);
  EXPECT_NO_THROW(bf::WindowAxisMse(ref, est, two, 10));
  // An estimator for 3 IMUs on a series of 2.
  const auto s = MakeSynthetic({bc::Mat3::Identity(), bc::Mat3::Identity()}, 0.1, -1, 0, 1.0, 0.0, 1);
  const auto f3 = bf::MakeAve(std::vector<bf::GyroCalibration>(3), ZeroBiases(3));
  EXPECT_THROW(bf::IntegrateFusion(f3, bc::Mat3::Identity(), s.series), std::invalid_argument);
}

// The per-axis error of eq. (16): a rotation error about IMU i's own x axis shows on e_i^x only.
TEST(Estimators, AxisErrorIsInTheImuFrame) {
  const bc::Mat3 R_m_i = bc::Rz(M_PI / 2);
  const bc::Mat3 R_ref = bc::Exp(bc::Vec3(0.2, 0.1, 0.3));
  const bc::Mat3 R_est = R_ref * R_m_i * bc::Rx(1e-3) * R_m_i.transpose();
  const bc::Vec3 e = bf::AxisError(R_ref, R_est, R_m_i);
  EXPECT_NEAR(e.x(), 1e-3, 1e-12);
  EXPECT_NEAR(e.y(), 0.0, 1e-12);
  EXPECT_NEAR(e.z(), 0.0, 1e-12);
}

TEST(OpenLoop, ExactRatesGiveZeroError) {
  const auto s = MakeSynthetic(ThreeMountings(), 2.0, -1, 0, 1.0, 0.0, 1);
  const auto r =
      bf::EvaluateOpenLoop(bf::MakeAve(s.calibs, ZeroBiases(3)), s.R_w_m_true[0], s.series, s.R_w_m_true, kAssumption1);
  ASSERT_EQ(r.angle_rad.size(), s.R_w_m_true.size());
  EXPECT_NEAR(r.horizon_s.back(), s.series.t_s.back(), 1e-12);
  for (double a : r.angle_rad) EXPECT_LT(a, 1e-11);
}

// At rest, a constant bias error db gives an open-loop error of exactly |db| t.
TEST(OpenLoop, BiasErrorGrowsLinearlyAtRest) {
  bf::MultiImuSeries s;
  const int K = 685;
  s.w = Eigen::MatrixXd::Zero(6, K);
  for (int k = 0; k < K; ++k) s.t_s.push_back(k / kRateHz);
  const std::vector<bc::Mat3> truth(K, bc::Mat3::Identity());
  const bc::Vec3 db(1e-4, -2e-4, 5e-5);
  const auto f = bf::MakeSingle(std::vector<bf::GyroCalibration>(2), {db, db}, 0);
  const auto r = bf::EvaluateOpenLoop(f, truth[0], s, truth);
  for (int k = 0; k < K; k += 50) {
    EXPECT_NEAR(r.angle_rad[k], db.norm() * r.horizon_s[k], 1e-15);
    EXPECT_TRUE(r.error_m[k].isApprox(-db * r.horizon_s[k], 1e-9) || k == 0);
  }
}

// Integration to arbitrary times equals integration on a grid refined at those times.
TEST(OpenLoop, IntegrateToTimesMatchesSampleIntegration) {
  const auto s = MakeSynthetic(ThreeMountings(), 1.0, -1, 0, 1.0, 0.0, 1);
  const auto f = bf::MakeAve(s.calibs, ZeroBiases(3));
  // At the sample times themselves it reproduces IntegrateFusion.
  const auto R_all = bf::IntegrateFusion(f, s.R_w_m_true[0], s.series, kAssumption1);
  const std::vector<double> q = {0.0, s.series.t_s[10], s.series.t_s[200], s.series.t_s.back()};
  const auto R_q = bf::IntegrateToTimes(f, s.R_w_m_true[0], 0.0, s.series, q, kAssumption1);
  EXPECT_LT(bc::AngleBetween(R_q[1], R_all[10]), 1e-13);
  EXPECT_LT(bc::AngleBetween(R_q[2], R_all[200]), 1e-13);
  EXPECT_LT(bc::AngleBetween(R_q[3], R_all.back()), 1e-12);
  // Between samples, starting mid-interval: a constant rate gives the exact rotation.
  bf::MultiImuSeries c;
  c.t_s = {0.0, 0.01, 0.02, 0.03};
  c.w = Eigen::MatrixXd::Zero(3, 4);
  c.w.row(2).setConstant(0.5);
  const auto f1 = bf::MakeSingle(std::vector<bf::GyroCalibration>(1), ZeroBiases(1), 0);
  const auto R = bf::IntegrateToTimes(f1, bc::Mat3::Identity(), 0.004, c, {0.013, 0.027});
  EXPECT_LT(bc::AngleBetween(R[0], bc::Rz(0.5 * 0.009)), 1e-15);
  EXPECT_LT(bc::AngleBetween(R[1], bc::Rz(0.5 * 0.023)), 1e-15);
  EXPECT_THROW(bf::IntegrateToTimes(f1, bc::Mat3::Identity(), 0.004, c, {0.002}), std::invalid_argument);
  EXPECT_THROW(bf::IntegrateToTimes(f1, bc::Mat3::Identity(), 0.004, c, {0.04}), std::invalid_argument);
}

// Instantaneous samples of a smooth rate: the linear hold integrates them to second order, the
// zero-order hold (Assumption 1) lags by half a sample.
TEST(OpenLoop, LinearHoldOfInstantaneousSamples) {
  const int K = static_cast<int>(5.0 * kRateHz) + 1, kFine = 64;
  bf::MultiImuSeries s;
  s.w.resize(3, K);
  std::vector<bc::Mat3> truth;
  bc::Mat3 R = bc::Mat3::Identity();
  for (int k = 0; k < K; ++k) {
    const double t = k / kRateHz;
    s.t_s.push_back(t);
    s.w.col(k) = TrueRateM(t);
    truth.push_back(R);
    for (int j = 0; j < kFine; ++j)  // fine midpoint integration of the continuous rate
      R = bf::IntegrateStep(R, TrueRateM(t + (j + 0.5) / (kFine * kRateHz)), 1.0 / (kFine * kRateHz));
  }
  const auto f = bf::MakeSingle(std::vector<bf::GyroCalibration>(1), ZeroBiases(1), 0);
  const auto zoh = bf::EvaluateOpenLoop(f, truth[0], s, truth, bf::RateHold::kZeroOrder);
  const auto lin = bf::EvaluateOpenLoop(f, truth[0], s, truth, bf::RateHold::kLinear);
  const double zoh_max = *std::max_element(zoh.angle_rad.begin(), zoh.angle_rad.end());
  const double lin_max = *std::max_element(lin.angle_rad.begin(), lin.angle_rad.end());
  EXPECT_GT(zoh_max, 5e-4);  // ~ dt/2 * |w(t) - w(0)|
  EXPECT_LT(lin_max, 1e-5);
  // IntegrateToTimes with the linear hold agrees at a point between samples.
  const double t_q = 2.0 + 0.3 / kRateHz;
  const auto R_q = bf::IntegrateToTimes(f, truth[0], 0.0, s, {t_q}, bf::RateHold::kLinear)[0];
  const int k = static_cast<int>(2.0 * kRateHz);
  const bc::Mat3 R_ref = truth[k] * bc::Exp(TrueRateM(k / kRateHz + 0.15 / kRateHz) * (t_q - k / kRateHz));
  EXPECT_LT(bc::AngleBetween(R_q, R_ref), 1e-5);
}
