// The hybrid estimators' limits (equal weights = AVE, BAC's axes only = BAC), the reference-noise
// standard error against its closed form, the pruning rule, and the estimator registry's checks.
#include <gtest/gtest.h>

#include <functional>
#include <algorithm>
#include <limits>

#include "bacsim/fusion/estimator_registry.h"
#include "bacsim/fusion/hybrid.h"
#include "common/message_of.h"

namespace bf = bacsim::fusion;
namespace bc = bacsim::core;

namespace {

using bacsim::testutil::MessageOf;

std::vector<bf::GyroCalibration> Calibs() {
  std::vector<bf::GyroCalibration> c(3);
  c[1].R_m_i = bc::Exp(bc::Vec3(0.05, -0.03, 0.04));
  c[2].R_m_i = bc::Exp(bc::Vec3(-0.04, 0.06, -0.02));
  c[1].C(1, 0) = 2e-3;
  c[2].C(2, 2) = 1.003;
  return c;
}

const std::vector<bc::Vec3> kBiases = {bc::Vec3(1e-3, 0, 2e-4), bc::Vec3(0, -2e-3, 0), bc::Vec3(3e-4, 0, 5e-4)};

void ExpectSameMap(const bf::LinearFusion& a, const bf::LinearFusion& b, double tol) {
  EXPECT_LT((a.M - b.M).cwiseAbs().maxCoeff(), tol) << a.name << " vs " << b.name;
  EXPECT_LT((a.c - b.c).cwiseAbs().maxCoeff(), tol) << a.name << " vs " << b.name;
}

}  // namespace

TEST(Hybrid, EqualWeightsAreAveAndBacAxesAreBac) {
  const auto calibs = Calibs();
  ExpectSameMap(bf::MakeWeightedAxes(Eigen::MatrixXd::Constant(3, 3, 7.0), calibs, kBiases, "w"),
                bf::MakeAve(calibs, kBiases), 1e-14);
  Eigen::MatrixXd mse(3, 3);
  mse << 1, 5, 3, 4, 2, 6, 2, 3, 1;
  const auto choice = bf::ChooseBestAxes(mse, calibs);
  Eigen::MatrixXd w = Eigen::MatrixXd::Zero(3, 3);
  for (int a = 0; a < 3; ++a) w(choice.imu_of_axis[a], a) = 1.0 + a;
  ExpectSameMap(bf::MakeWeightedAxes(w, calibs, kBiases, "w"), bf::MakeBac(choice, calibs, kBiases), 1e-12);
  // Equal MSEs: mse_weighted is AVE.
  ExpectSameMap(bf::MakeMseWeighted(Eigen::MatrixXd::Constant(3, 3, 1e-6), calibs, kBiases),
                bf::MakeAve(calibs, kBiases), 1e-14);
}

TEST(Hybrid, MseWeightedIsInverseVarianceAveraging) {
  // Identity mountings and C: axis alpha of the result is sum_i w_ia y_ia / sum_i w_ia.
  std::vector<bf::GyroCalibration> calibs(3);
  const std::vector<bc::Vec3> zero(3, bc::Vec3::Zero());
  Eigen::MatrixXd mse(3, 3);
  mse << 1e-6, 4e-6, 1e-6, 2e-6, 4e-6, 1e-6, 4e-6, 1e-6, 1e-6;
  const auto f = bf::MakeMseWeighted(mse, calibs, zero);
  for (int a = 0; a < 3; ++a) {
    const double total = 1 / mse(0, a) + 1 / mse(1, a) + 1 / mse(2, a);
    for (int i = 0; i < 3; ++i) EXPECT_NEAR(f.M(a, 3 * i + a), 1 / mse(i, a) / total, 1e-14);
  }
  EXPECT_EQ(f.name, "mse_weighted");
  EXPECT_NE(MessageOf([&] { bf::MakeMseWeighted(-mse, calibs, zero); }).find("MSE of IMU 0 axis x is -1e-06"),
            std::string::npos);
}

TEST(Hybrid, NoiseSeMatchesClosedForm) {
  // Isotropic covariance s^2 I over p frames: SE = s^2 sqrt(2 / p), whatever the mounting.
  const double s2 = 4e-6;
  const std::vector<bc::Mat3> cov(25, bc::Mat3::Identity() * s2);
  const Eigen::MatrixXd se = bf::WindowMseNoiseSe(cov, Calibs());
  for (int i = 0; i < 3; ++i)
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(se(i, a), s2 * std::sqrt(2.0 / 25.0), 1e-18);
  EXPECT_NE(MessageOf([] { bf::WindowMseNoiseSe({}, Calibs()); }).find("no reference covariance"), std::string::npos);
}

TEST(Hybrid, PrunedAveDropsOnlySignificantlyWorseAxes) {
  const auto calibs = Calibs();
  Eigen::MatrixXd mse(3, 3);
  mse << 1.0e-6, 1.1e-6, 1.0e-6,  //
      9.0e-6, 1.0e-6, 1.05e-6,    //
      1.2e-6, 1.2e-6, 1.01e-6;
  const auto choice = bf::ChooseBestAxes(mse, calibs);
  const Eigen::MatrixXd se = Eigen::MatrixXd::Constant(3, 3, 0.2e-6);  // sqrt(2) * 0.2e-6 * 1.96 = 0.55e-6
  const Eigen::MatrixXd keep = bf::PrunedAxes(mse, se, choice, 1.96);
  Eigen::MatrixXd expected(3, 3);
  expected << 1, 1, 1, 0, 1, 1, 1, 1, 1;  // only IMU 1's x axis (8e-6 above the best) goes
  EXPECT_EQ(keep, expected);
  // Huge noise: nothing is significant, pruned_ave is AVE; no noise: only BAC's axes, i.e. BAC.
  ExpectSameMap(bf::MakePrunedAve(mse, se * 100, choice, calibs, kBiases), bf::MakeAve(calibs, kBiases), 1e-14);
  ExpectSameMap(bf::MakePrunedAve(mse, se * 0, choice, calibs, kBiases), bf::MakeBac(choice, calibs, kBiases), 1e-12);
}

TEST(EstimatorRegistry, BuiltInHybridsAndChecks) {
  std::vector<std::string> names;
  for (const auto& e : bf::RegisteredEstimators()) names.push_back(e.name);
  EXPECT_NE(std::find(names.begin(), names.end(), "mse_weighted"), names.end());
  EXPECT_NE(std::find(names.begin(), names.end(), "pruned_ave"), names.end());
  EXPECT_NE(MessageOf([] {
              bf::RegisterEstimator("bac", "x", [](const bf::WindowEvidence&) { return bf::LinearFusion{}; });
            }).find("'bac' is a built-in method"),
            std::string::npos);
  EXPECT_NE(MessageOf([] {
              bf::RegisterEstimator("imu0", "x", [](const bf::WindowEvidence&) { return bf::LinearFusion{}; });
            }).find("built-in"),
            std::string::npos);
  EXPECT_NE(MessageOf([] {
              bf::RegisterEstimator("Bad Name", "x", [](const bf::WindowEvidence&) { return bf::LinearFusion{}; });
            }).find("[a-z0-9_]"),
            std::string::npos);
  EXPECT_NE(MessageOf([] {
              bf::RegisterEstimator("mse_weighted", "x", [](const bf::WindowEvidence&) { return bf::LinearFusion{}; });
            }).find("registered twice"),
            std::string::npos);

  bf::WindowEvidence ev;
  ev.calibs = Calibs();
  ev.biases = kBiases;
  ev.mse = Eigen::MatrixXd::Constant(3, 3, 1e-6);
  ev.bac = bf::ChooseBestAxes(ev.mse, ev.calibs);
  const bf::RegisteredEstimator throws{
      "thrower", "", [](const bf::WindowEvidence&) -> bf::LinearFusion { throw std::runtime_error("boom"); }};
  EXPECT_EQ(MessageOf([&] { bf::MakeRegistered(throws, ev); }), "estimator 'thrower': boom");
  const bf::RegisteredEstimator nan{"nan_map", "", [](const bf::WindowEvidence& e) {
                                      auto f = bf::MakeAve(e.calibs, e.biases);
                                      f.c(1) = std::numeric_limits<double>::quiet_NaN();
                                      return f;
                                    }};
  EXPECT_EQ(MessageOf([&] { bf::MakeRegistered(nan, ev); }),
            "estimator 'nan_map': its map has NaN or infinite entries");
  // pruned_ave without the reference covariance names what it lacks.
  bool found = false;
  for (const auto& e : bf::RegisteredEstimators()) {
    if (e.name != "pruned_ave") continue;
    found = true;
    const std::string m = MessageOf([&] { bf::MakeRegistered(e, ev); });
    EXPECT_NE(m.find("needs the reference covariance"), std::string::npos) << m;
  }
  EXPECT_TRUE(found) << "pruned_ave is not registered";
}
