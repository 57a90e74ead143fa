// Stage A / stage B calibration (fusion/calibration.h) on synthetic data with known truth, made
// here without MuJoCo: an analytic smooth multi-axis rotation with exact rates, a known C_i,
// R_m_i and bias, white rate noise and a bias random walk from fixed seeds, references at 30 fps.
#include <ceres/ceres.h>
#include <ceres/gradient_checker.h>
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <fstream>
#include <functional>
#include <limits>
#include <random>
#include <sstream>

#include "bacsim/fusion/calibration.h"
#include "bacsim/fusion/estimators.h"
#include "calibration_costs.h"
#include "calibration_synthetic.h"
#include "common/message_of.h"

namespace bacsim::fusion {
using core::AngleBetween;
using core::Exp;
using core::Log;
using core::Mat3;
using core::Rx;
using core::Vec3;
namespace {

using bacsim::testutil::MessageOf;

using namespace synthetic;  // NOLINT: test-local shorthand

double MaxAbs(const Mat3& M) { return M.cwiseAbs().maxCoeff(); }

// ---------------------------------------------------------------------------------------------
// Cost functions against numerical derivatives (ceres::GradientChecker).

TEST(CalibrationCosts, ManifoldPlusMinusAreConsistent) {
  internal::RightQuaternionManifold m;
  double q[4], q2[4], d[3];
  internal::RotToQuat(Exp(Vec3(0.3, -1.0, 2.0)), q);
  const Vec3 delta(0.01, -0.02, 0.03);
  m.Plus(q, delta.data(), q2);
  EXPECT_LT((internal::QuatToRot(q2) - internal::QuatToRot(q) * Exp(delta)).norm(), 1e-12);
  m.Minus(q2, q, d);
  EXPECT_LT((Vec3(d) - delta).norm(), 1e-12);
  double P[12], Mj[12];
  m.PlusJacobian(q, P);
  m.MinusJacobian(q, Mj);
  const Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>> Pm(P);
  const Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>> Mm(Mj);
  EXPECT_LT((Mm * Pm - Mat3::Identity()).norm(), 1e-12);
}

TEST(CalibrationCosts, PreintegrationMatchesIntegration) {
  // Constant rate about x for 0.1 s must give Rx(w T); C = I, b = 0.
  std::vector<internal::RateSegment> segs(10, {Vec3(1.3, 0.0, 0.0), 0.01});
  EXPECT_LT((internal::Preintegrate(segs, Mat3::Identity(), Vec3::Zero()) - Rx(0.13)).norm(), 1e-12);
  // Varying rates: same as Integrate with C w - b.
  std::vector<Vec3> w;
  std::vector<double> t;
  segs.clear();
  const Mat3 C = TruthC(1);
  const Vec3 b(0.01, -0.03, 0.02);
  for (int k = 0; k < 12; ++k) {
    const Vec3 u(std::sin(k), std::cos(2 * k), 0.5 * k - 2);
    segs.push_back({u, 0.003});
    w.push_back(C * u - b);
    t.push_back(0.003 * k);
  }
  w.push_back(Vec3::Zero());
  t.push_back(0.036);
  const Mat3 R = Integrate(Mat3::Identity(), t, w).back();
  EXPECT_LT((internal::Preintegrate(segs, C, b) - R).norm(), 1e-12);
}

TEST(CalibrationCosts, GyroIntervalCostGradients) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nd(0.0, 1.0);
  internal::RightQuaternionManifold m;
  const std::vector<const ceres::Manifold*> manifolds = {nullptr, nullptr, &m, &m, &m};
  for (int trial = 0; trial < 5; ++trial) {
    std::vector<internal::RateSegment> segs;
    for (int k = 0; k < 13; ++k) segs.push_back({Vec3(nd(rng), nd(rng), nd(rng)) * 1.5, 0.0029 * (k == 0 ? 0.4 : 1.0)});
    internal::GyroIntervalCost cost(segs, 1.0 / (8.7e-5 * std::sqrt(0.033)));
    double c6[6], b[3], qm[4], qa[4], qb[4];
    Mat3 C = TruthC(trial % 3);
    C(1, 0) += 0.01 * nd(rng);
    internal::ParamsFromLower(C, c6);
    for (double& x : b) x = 0.02 * nd(rng);
    const Mat3 R_m = Exp(Vec3(nd(rng), nd(rng), nd(rng)));
    const Mat3 R_a = Exp(Vec3(nd(rng), nd(rng), nd(rng)));
    // R_b near the value the gyro predicts, so the residual is small but non-zero.
    const Mat3 R_b = R_a * R_m * internal::Preintegrate(segs, C, Vec3(b)) * R_m.transpose() *
                     Exp(Vec3(nd(rng), nd(rng), nd(rng)) * 1e-3);
    internal::RotToQuat(R_m, qm);
    internal::RotToQuat(R_a, qa);
    internal::RotToQuat(R_b, qb);
    const double* params[5] = {c6, b, qm, qa, qb};
    ceres::NumericDiffOptions nopts;
    ceres::GradientChecker checker(&cost, &manifolds, nopts);
    ceres::GradientChecker::ProbeResults results;
    EXPECT_TRUE(checker.Probe(params, 1e-6, &results)) << results.error_log;
  }
}

TEST(CalibrationCosts, ReferenceAndBiasCostGradients) {
  internal::RightQuaternionManifold m;
  const std::vector<const ceres::Manifold*> manifolds = {&m};
  Mat3 cov;
  cov << 4e-6, 1e-6, 0, 1e-6, 3e-6, -5e-7, 0, -5e-7, 2e-6;
  const Mat3 sqrt_info = Mat3(cov.llt().matrixL()).inverse();
  const Mat3 R_ref = Exp(Vec3(0.5, -2.0, 1.0));
  internal::ReferenceCost ref_cost(R_ref, sqrt_info);
  double q[4];
  internal::RotToQuat(R_ref * Exp(Vec3(0.002, -0.001, 0.003)), q);
  const double* p1[1] = {q};
  ceres::GradientChecker ref_checker(&ref_cost, &manifolds, ceres::NumericDiffOptions());
  ceres::GradientChecker::ProbeResults results;
  EXPECT_TRUE(ref_checker.Probe(p1, 1e-7, &results)) << results.error_log;

  internal::BiasProcessCost bias_cost(GammaFromTau(100.0, 1.0 / 30.0), 3e-6);
  double b0[3] = {0.01, -0.02, 0.03}, b1[3] = {0.0101, -0.0199, 0.0302};
  const double* p2[2] = {b0, b1};
  const std::vector<const ceres::Manifold*> euclidean = {nullptr, nullptr};
  ceres::GradientChecker bias_checker(&bias_cost, &euclidean, ceres::NumericDiffOptions());
  EXPECT_TRUE(bias_checker.Probe(p2, 1e-7, &results)) << results.error_log;
}

// ---------------------------------------------------------------------------------------------
// Stage A accuracy.

void ExpectCalibration(const StageAResult& res, const std::vector<ImuTruth>& truth, double tol_R_deg, double tol_C) {
  ASSERT_EQ(res.imus.size(), truth.size());
  for (size_t i = 0; i < truth.size(); ++i) {
    const auto& m = res.imus[i];
    const double err_R_deg = AngleBetween(m.calib.R_m_i, truth[i].calib.R_m_i) / kDeg;
    const double err_C = MaxAbs(m.calib.C - truth[i].calib.C);
    std::printf(
        "imu%zu: |dR| = %.5f deg, max|dC| = %.2e, sigma_R = %.2e rad, iters %d, cost %.1f, "
        "chi2/dof %.3f, %.3f s\n",
        i, err_R_deg, err_C, m.sigma_R_m_i_rad.maxCoeff(), m.iterations, m.final_cost, m.chi2_per_dof, m.time_s);
    EXPECT_LT(err_R_deg, tol_R_deg) << "imu " << i;
    EXPECT_LT(err_C, tol_C) << "imu " << i;
    EXPECT_TRUE(m.converged) << "imu " << i;
    EXPECT_TRUE(m.unobservable.empty()) << "imu " << i;
  }
}

TEST(StageA, ExactReferencesRecoverCalibration) {
  Scenario sc;
  sc.imus = ThreeImus();
  const Data d = Generate(sc);
  const StageAResult res = CalibrateStageA(d.series, d.refs, {sc.noise});
  ExpectCalibration(res, sc.imus, 0.01, 2e-4);
  EXPECT_TRUE(res.warnings.empty()) << res.warnings.front();
  // The bias track follows the simulated random walk.
  for (size_t i = 0; i < sc.imus.size(); ++i) {
    const int k = d.series.NumSamples() / 2;
    EXPECT_LT((res.imus[i].bias.At(d.series.t_s[k]) - d.bias[i][k]).norm(), 2e-4);
  }
}

TEST(StageA, CameraLikeReferenceNoise) {
  Scenario sc;
  sc.imus = ThreeImus();
  sc.ref_sigma_rad = 0.05 * kDeg;
  sc.seed = 3;
  const Data d = Generate(sc);
  const StageAResult res = CalibrateStageA(d.series, d.refs, {sc.noise});
  ExpectCalibration(res, sc.imus, 0.05, 1e-3);
}

TEST(StageA, ZeroOrderHoldSamples) {
  Scenario sc;
  sc.duration_s = 20.0;
  sc.imus = {ThreeImus()[1]};
  sc.zero_order_samples = true;
  const Data d = Generate(sc);
  StageAOptions opts;
  opts.solve.rate_hold = RateHold::kZeroOrder;
  ExpectCalibration(CalibrateStageA(d.series, d.refs, {sc.noise}, opts), sc.imus, 0.01, 2e-4);
}

// Instantaneous samples (as MuJoCo's gyro sensor gives) integrated with the paper's zero-order
// hold lag by half a sample; over a 60 s track this biases C far beyond the 2e-4 target, which is
// why RateHold::kLinear is the default.
TEST(StageA, ZeroOrderHoldOnInstantaneousSamplesIsBiased) {
  Scenario sc;
  sc.imus = ThreeImus();
  sc.imus.resize(1);
  const Data d = Generate(sc);
  StageAOptions zoh;
  zoh.solve.rate_hold = RateHold::kZeroOrder;
  const auto lin = CalibrateStageA(d.series, d.refs, {sc.noise});
  const auto bad = CalibrateStageA(d.series, d.refs, {sc.noise}, zoh);
  const double err_lin = MaxAbs(lin.calibs[0].C - sc.imus[0].calib.C);
  const double err_zoh = MaxAbs(bad.calibs[0].C - sc.imus[0].calib.C);
  std::printf(
      "max|dC|: linear %.2e, zero-order hold %.2e; |dR| %.4f vs %.4f deg; chi2/dof %.2f vs "
      "%.2f\n",
      err_lin, err_zoh, AngleBetween(lin.calibs[0].R_m_i, sc.imus[0].calib.R_m_i) / kDeg,
      AngleBetween(bad.calibs[0].R_m_i, sc.imus[0].calib.R_m_i) / kDeg, lin.imus[0].chi2_per_dof,
      bad.imus[0].chi2_per_dof);
  EXPECT_LT(err_lin, 2e-4);
  EXPECT_GT(err_zoh, 5.0 * err_lin);
  // The mismatch is not silent: the fit is flagged.
  ASSERT_FALSE(bad.warnings.empty());
  EXPECT_NE(bad.warnings[0].find("poor fit"), std::string::npos);
  EXPECT_TRUE(lin.warnings.empty());
}

// Linear interpolation of instantaneous samples integrates each step by the trapezoid rule, which
// shrinks the increments of a rate oscillating at Omega by (Omega h)^2 / 12: with exact references
// and almost no rate noise stage A takes that into C. The cubic through the four nearest samples
// (StageAOptions::cubic_rates, the default) leaves an O(h^4) error; what remains (measured 3.7e-6
// against the line's 1.24e-5) is the product of per-piece rotations against the exact one.
TEST(StageA, CubicRatesRemoveTheTrapezoidRulesScaleBias) {
  Scenario sc;
  sc.imus = {ThreeImus()[0]};
  sc.noise.noise_density = 1e-7;
  sc.noise.bias_random_walk = 1e-9;
  const Data d = Generate(sc);
  StageAOptions linear;
  linear.cubic_rates = false;
  const auto cub = CalibrateStageA(d.series, d.refs, {sc.noise});
  const auto lin = CalibrateStageA(d.series, d.refs, {sc.noise}, linear);
  const double err_cub = MaxAbs(cub.calibs[0].C - sc.imus[0].calib.C);
  const double err_lin = MaxAbs(lin.calibs[0].C - sc.imus[0].calib.C);
  std::printf("max|dC| with exact references: cubic %.2e, linear %.2e\n", err_cub, err_lin);
  EXPECT_LT(err_cub, 6e-6);
  EXPECT_GT(err_lin, 2.5 * err_cub);
}

TEST(StageA, PerSampleStatesReachTheSameOptimum) {
  Scenario sc;
  sc.duration_s = 8.0;
  sc.imus = {ThreeImus()[0]};
  sc.ref_sigma_rad = 0.05 * kDeg;
  const Data d = Generate(sc);
  StageAOptions per_sample;
  per_sample.solve.state_rate = StateRate::kPerImuSample;
  const auto a = CalibrateStageA(d.series, d.refs, {sc.noise});
  const auto b = CalibrateStageA(d.series, d.refs, {sc.noise}, per_sample);
  EXPECT_LT(AngleBetween(a.calibs[0].R_m_i, b.calibs[0].R_m_i), 1e-6);
  EXPECT_LT(MaxAbs(a.calibs[0].C - b.calibs[0].C), 1e-6);
  // The information is the same; the sandwich (the default covariance) is estimated from residuals
  // that the per-sample layout splits into more, shorter gyro blocks, so it agrees less closely
  // (measured 8 % on this case).
  const Vec3 info_a = a.imus[0].cov_information.diagonal().tail<3>().cwiseSqrt();
  const Vec3 info_b = b.imus[0].cov_information.diagonal().tail<3>().cwiseSqrt();
  EXPECT_LT((info_a - info_b).norm(), 0.01 * info_a.norm());
  EXPECT_LT((a.imus[0].sigma_R_m_i_rad - b.imus[0].sigma_R_m_i_rad).norm(), 0.15 * a.imus[0].sigma_R_m_i_rad.norm());
}

// The Schur-complement covariance equals ceres::Covariance in the tangent space.
TEST(StageA, SchurCovarianceMatchesCeresCovariance) {
  Scenario sc;
  sc.duration_s = 4.0;
  sc.imus = {ThreeImus()[2]};
  sc.ref_sigma_rad = 0.05 * kDeg;
  const Data d = Generate(sc);
  StageAOptions with_ceres;
  with_ceres.covariance = CovarianceMethod::kCeres;
  const auto a = CalibrateStageA(d.series, d.refs, {sc.noise});
  const auto b = CalibrateStageA(d.series, d.refs, {sc.noise}, with_ceres);
  EXPECT_TRUE(b.warnings.empty()) << b.warnings.front();
  const Mat9 diff = a.imus[0].cov - b.imus[0].cov;
  EXPECT_LT(diff.cwiseAbs().maxCoeff(), 1e-6 * b.imus[0].cov.cwiseAbs().maxCoeff());
  EXPECT_GT(b.imus[0].cov.diagonal().minCoeff(), 0.0);
}

TEST(StageA, ResultsDoNotDependOnThreadCount) {
  Scenario sc;
  sc.duration_s = 6.0;
  sc.imus = ThreeImus();
  sc.ref_sigma_rad = 0.05 * kDeg;
  const Data d = Generate(sc);
  StageAOptions one, three;
  one.solve.num_threads = 1;
  three.solve.num_threads = 3;
  const auto a = CalibrateStageA(d.series, d.refs, {sc.noise}, one);
  const auto b = CalibrateStageA(d.series, d.refs, {sc.noise}, three);
  for (int i = 0; i < 3; ++i) {
    EXPECT_EQ(a.calibs[i].C, b.calibs[i].C);
    EXPECT_EQ(a.calibs[i].R_m_i, b.calibs[i].R_m_i);
    EXPECT_EQ(a.imus[i].cov, b.imus[i].cov);
    EXPECT_EQ(a.imus[i].final_cost, b.imus[i].final_cost);
  }
}

// Over 24 seeds of a stochastic-only case the true R_m_i error must lie inside the reported
// 3-sigma bound (all three axes) in >= 95% of the seeds, and the normalised errors of R_m_i and C
// must have an RMS near 1 (neither over- nor under-confident).
TEST(StageA, ReportedUncertaintyIsConsistent) {
  constexpr int kSeeds = 24;
  int inside = 0;
  double z2_sum = 0.0;
  int z_count = 0;
  for (int s = 0; s < kSeeds; ++s) {
    Scenario sc;
    sc.duration_s = 6.0;
    sc.seed = 100 + s;
    sc.imus = {ThreeImus()[s % 3]};
    sc.ref_sigma_rad = 0.05 * kDeg;
    const Data d = Generate(sc);
    const auto res = CalibrateStageA(d.series, d.refs, {sc.noise});
    const auto& m = res.imus[0];
    const Vec3 e_R = Log(sc.imus[0].calib.R_m_i.transpose() * m.calib.R_m_i);
    const Vec3 z_R = e_R.cwiseQuotient(m.sigma_R_m_i_rad);
    if (z_R.cwiseAbs().maxCoeff() <= 3.0) ++inside;
    z2_sum += z_R.squaredNorm();
    z_count += 3;
    const Mat3 dC = m.calib.C - sc.imus[0].calib.C;
    for (int r = 0; r < 3; ++r)
      for (int c = 0; c <= r; ++c) {
        z2_sum += std::pow(dC(r, c) / m.sigma_C(r, c), 2);
        ++z_count;
      }
  }
  const double z_rms = std::sqrt(z2_sum / z_count);
  std::printf("R_m_i inside 3 sigma: %d / %d seeds; RMS normalised error of C, R_m_i: %.3f\n", inside, kSeeds, z_rms);
  EXPECT_GE(inside, static_cast<int>(std::ceil(0.95 * kSeeds)));
  EXPECT_GT(z_rms, 0.7);
  EXPECT_LT(z_rms, 1.3);
}

// ---------------------------------------------------------------------------------------------
// Degenerate and bad input.

TEST(StageA, SingleAxisMotionReportsUnobservableParameters) {
  Scenario sc;
  sc.duration_s = 10.0;
  sc.motion.single_axis = true;
  sc.imus = {ThreeImus()[0]};
  sc.imus[0].calib.R_m_i = Mat3::Identity();
  const Data d = Generate(sc);
  const auto res = CalibrateStageA(d.series, d.refs, {sc.noise});
  const auto& un = res.imus[0].unobservable;
  for (const char* name : {"C(1,1)", "C(2,1)", "C(2,2)"})
    EXPECT_NE(std::find(un.begin(), un.end(), name), un.end()) << name << " not reported";
  // Rotation about x alone fixes only R_m_i C e_x: the first column of C trades off against
  // R_m_i, so R_m_i is reported too.
  EXPECT_NE(std::find(un.begin(), un.end(), "R_m_i(y)"), un.end());
  ASSERT_FALSE(res.warnings.empty());
  for (const auto& w : res.warnings) std::printf("warning: %s\n", w.c_str());
  EXPECT_NE(res.warnings.back().find("not observable"), std::string::npos);
}

TEST(StageA, BadInputIsRejectedClearly) {
  Scenario sc;
  sc.duration_s = 2.0;
  sc.imus = {ThreeImus()[0]};
  Data d = Generate(sc);
  // No overlap in time.
  auto late = d.refs;
  for (auto& r : late) r.t_s += 100.0;
  EXPECT_THROW(CalibrateStageA(d.series, late, {sc.noise}), std::invalid_argument);
  // Too few references.
  const std::vector<OrientationReference> few(d.refs.begin(), d.refs.begin() + 5);
  EXPECT_THROW(CalibrateStageA(d.series, few, {sc.noise}), std::invalid_argument);
  // Wrong number of noise entries; non-positive density.
  EXPECT_THROW(CalibrateStageA(d.series, d.refs, {sc.noise, sc.noise}), std::invalid_argument);
  ImuNoiseDensities bad = sc.noise;
  bad.noise_density = 0.0;
  EXPECT_THROW(CalibrateStageA(d.series, d.refs, {bad}), std::invalid_argument);
  // Unsorted references.
  auto unsorted = d.refs;
  std::swap(unsorted[3], unsorted[4]);
  EXPECT_THROW(CalibrateStageA(d.series, unsorted, {sc.noise}), std::invalid_argument);
  // Partial overlap: a warning, not an error.
  auto partial = d.refs;
  for (int k = 1; k <= 10; ++k) {
    partial.push_back(d.refs.back());
    partial.back().t_s += k / 30.0;
  }
  const auto res_partial = CalibrateStageA(d.series, partial, {sc.noise});
  ASSERT_FALSE(res_partial.warnings.empty());
  EXPECT_NE(res_partial.warnings[0].find("outside the IMU data"), std::string::npos);
  // A solver stopped early says so.
  StageAOptions one_iter;
  one_iter.solve.max_iterations = 1;
  const auto res = CalibrateStageA(d.series, d.refs, {sc.noise}, one_iter);
  EXPECT_FALSE(res.imus[0].converged);
  ASSERT_FALSE(res.warnings.empty());
  EXPECT_NE(res.warnings[0].find("did not converge"), std::string::npos);
}

// ---------------------------------------------------------------------------------------------
// Hardening: what the solver is given and what it gives back.

// One corrupt gyro sample of 1e154 used to give C(0,0) = 110 and NaN sigmas without an error, and
// one of 1e200 a heap-buffer-overflow (the failed problem.Evaluate was not checked).
TEST(StageAHardening, ImplausibleRateIsRefusedNamingTheSample) {
  Scenario sc;
  sc.duration_s = 3.0;
  sc.imus = {ThreeImus()[0]};
  for (double bad : {1e154, 1e200, 200.0}) {
    Data d = Generate(sc);
    d.series.w(1, 100) = bad;
    const std::string msg = MessageOf([&] { CalibrateStageA(d.series, d.refs, {sc.noise}); });
    EXPECT_NE(msg.find("rate of IMU 0 axis y at sample 100"), std::string::npos) << msg;
    EXPECT_NE(msg.find("beyond 100 rad/s"), std::string::npos) << msg;
    EXPECT_THROW(TrackStageB(d.series, d.refs, {sc.imus[0].calib}, {sc.noise}), std::invalid_argument);
  }
}

TEST(StageAHardening, FailedSolveThrowsInsteadOfReturningNonsense) {
  Scenario sc;
  sc.duration_s = 3.0;
  sc.imus = {ThreeImus()[0]};
  StageAOptions no_rate_check;
  no_rate_check.solve.max_abs_rate_rad_s = std::numeric_limits<double>::infinity();
  for (double bad : {1e154, 1e200}) {
    Data d = Generate(sc);
    d.series.w(1, 100) = bad;
    try {
      const StageAResult r = CalibrateStageA(d.series, d.refs, {sc.noise}, no_rate_check);
      ADD_FAILURE() << bad << ": no error; C(0,0) = " << r.imus[0].calib.C(0, 0) << ", sigma "
                    << r.imus[0].sigma_C(0, 0);
    } catch (const std::runtime_error& e) {
      EXPECT_EQ(std::string(e.what()).rfind("stage A failed: imu0: ", 0), 0u) << e.what();
    }
  }
}

TEST(StageAHardening, ImplausibleCIsRefused) {
  EXPECT_NO_THROW(CheckPlausibleC(TruthC(2), "x"));
  Mat3 big = Mat3::Identity();
  big(0, 0) = 110.0;
  EXPECT_NE(MessageOf([&] { CheckPlausibleC(big, "imu0:"); }).find("imu0: C(0,0) = 110 is not within 0.5"),
            std::string::npos);
  // det 1e-5, condition number 1e6: passed ValidateCalibration (det >= 1e-6) before.
  Mat3 near_singular = Mat3::Identity();
  near_singular(2, 2) = 1e-5;
  EXPECT_NE(MessageOf([&] { CheckPlausibleC(near_singular, "x"); }).find("C(2,2) = 1e-05 is not within"),
            std::string::npos);
  Mat3 ill = Mat3::Identity();
  ill << 1.5, 0, 0, -0.5, 0.5, 0, 0.5, -0.5, 0.5;  // condition number 5.5
  EXPECT_NE(MessageOf([&] { CheckPlausibleC(ill, "x"); }).find("near singular: condition number"), std::string::npos);
}

TEST(StageAHardening, ProblemsNameNonConvergenceUnobservabilityAndTruthMismatch) {
  Scenario sc;
  sc.duration_s = 5.0;
  sc.imus = ThreeImus();
  const Data d = Generate(sc);
  const StageAResult r = CalibrateStageA(d.series, d.refs, {sc.noise});
  std::vector<GyroCalibration> truth;
  for (const auto& m : sc.imus) truth.push_back(m.calib);
  EXPECT_TRUE(StageAProblems(r).empty());
  EXPECT_TRUE(StageAProblems(r, truth).empty()) << StageAProblems(r, truth).front();
  // A mounting 173 deg off, a C element 0.05 off.
  auto wrong = truth;
  wrong[1].R_m_i = wrong[1].R_m_i * Rx(173.0 * kDeg);
  wrong[2].C(1, 0) += 0.05;
  const auto p = StageAProblems(r, wrong);
  ASSERT_EQ(p.size(), 2u);
  EXPECT_EQ(p[0].rfind("imu1: R_m_i is 173 deg from the truth", 0), 0u) << p[0];
  EXPECT_EQ(p[1].rfind("imu2: C(1,0) = ", 0), 0u) << p[1];
  // Not converged.
  StageAOptions one_iter;
  one_iter.solve.max_iterations = 1;
  const auto p1 = StageAProblems(CalibrateStageA(d.series, d.refs, {sc.noise}, one_iter));
  ASSERT_FALSE(p1.empty());
  EXPECT_NE(p1[0].find("did not converge"), std::string::npos) << p1[0];
  // Unobservable.
  Scenario axis = sc;
  axis.motion.single_axis = true;
  axis.imus = {ThreeImus()[0]};
  const Data da = Generate(axis);
  const auto pu = StageAProblems(CalibrateStageA(da.series, da.refs, {sc.noise}));
  ASSERT_FALSE(pu.empty());
  EXPECT_NE(pu.back().find("not observable from the calibration motion"), std::string::npos) << pu.back();
}

// ---------------------------------------------------------------------------------------------
// Stage B.

TEST(StageB, TracksSlowlyVaryingBias) {
  Scenario sc;
  sc.duration_s = 10.0;
  sc.imus = ThreeImus();
  sc.noise.bias_random_walk = 5e-4;  // a bias that moves by ~1.6e-3 rad/s over the window
  sc.ref_sigma_rad = 0.05 * kDeg;
  sc.seed = 11;
  const Data d = Generate(sc);
  std::vector<GyroCalibration> calibs;
  for (const auto& m : sc.imus) calibs.push_back(m.calib);
  const StageBResult res = TrackStageB(d.series, d.refs, calibs, {sc.noise});
  ASSERT_EQ(res.imus.size(), 3u);
  EXPECT_TRUE(res.warnings.empty()) << res.warnings.front();
  for (int i = 0; i < 3; ++i) {
    const auto& m = res.imus[i];
    // Bias: over the track and at the end of the window.
    double se = 0.0, se_const = 0.0;
    const Vec3 b_mean = [&] {
      Vec3 s = Vec3::Zero();
      for (const auto& b : d.bias[i]) s += b;
      return Vec3(s / d.bias[i].size());
    }();
    int n = 0;
    for (int k = 0; k < d.series.NumSamples(); k += 10, ++n) {
      se += (m.bias.At(d.series.t_s[k]) - d.bias[i][k]).squaredNorm();
      se_const += (b_mean - d.bias[i][k]).squaredNorm();
    }
    const double rms = std::sqrt(se / n), rms_const = std::sqrt(se_const / n);
    const double end_err = (m.bias_end - d.bias[i].back()).norm();
    std::printf(
        "imu%d: bias rms error %.2e rad/s (best constant %.2e), at end %.2e, %d iters, "
        "%.3f s\n",
        i, rms, rms_const, end_err, m.iterations, m.time_s);
    // With reference noise s_r at f = 30 Hz and bias random walk q the best smoothing window is
    // T = (12 s_r^2 / (f q^2))^(1/4) = 1 s, giving a bias error of about q sqrt(T) = 5e-4 rad/s.
    EXPECT_LT(rms, 6.5e-4);
    EXPECT_LT(rms, 0.5 * rms_const);
    EXPECT_LT(end_err, 1.2e-3);
    // e_i of eq. (16): the camera noise seen in the IMU frame (RMS near the reference sigma),
    // and the estimated orientation is closer to the truth than the references are.
    ASSERT_EQ(m.e_i.size(), d.refs.size());
    Vec3 e2 = Vec3::Zero();
    double true_err2 = 0.0;
    for (size_t k = 0; k < m.e_i.size(); ++k) {
      EXPECT_LT((m.e_i[k] - AxisError(d.refs[k].R_w_m, m.R_w_m[k], calibs[i].R_m_i)).norm(), 1e-12);
      e2 += m.e_i[k].cwiseAbs2();
      true_err2 += std::pow(AngleBetween(d.R_true_ref[k], m.R_w_m[k]), 2);
    }
    const Vec3 e_rms = (e2 / m.e_i.size()).cwiseSqrt();
    EXPECT_GT(e_rms.minCoeff(), 0.7 * sc.ref_sigma_rad);
    EXPECT_LT(e_rms.maxCoeff(), 1.1 * sc.ref_sigma_rad);
    EXPECT_LT(std::sqrt(true_err2 / m.e_i.size()), 0.5 * sc.ref_sigma_rad);
  }
  // BAC's criterion runs on the output.
  const Eigen::MatrixXd mse = WindowAxisMse(res.R_w_m_ref, res.EstimatedOrientations(), calibs, 30);
  EXPECT_EQ(mse.rows(), 3);
  EXPECT_TRUE(mse.allFinite());
}

TEST(StageB, RejectsMismatchedCalibrations) {
  Scenario sc;
  sc.duration_s = 2.0;
  sc.imus = ThreeImus();
  const Data d = Generate(sc);
  std::vector<GyroCalibration> two(2);
  EXPECT_THROW(TrackStageB(d.series, d.refs, two, {sc.noise}), std::invalid_argument);
}

// Issue 23, point 4: one reference frame replaced by a random rotation. Before, stage B's plain
// least squares let it move the biases by far more than their own noise (0.1-3 rad of open-loop
// error downstream); with the robust loss (SolveOptions::reference_loss_k) the final biases stay
// within their noise of the clean track's, and without it (k = 0) the same test fails, so it can.
TEST(StageBRobustLoss, OneWildReferenceFrameMovesTheBiasesLessThanTheirNoise) {
  Scenario sc;
  sc.duration_s = 10.0;
  sc.imus = ThreeImus();
  sc.noise.bias_random_walk = 5e-4;
  sc.ref_sigma_rad = 0.05 * kDeg;
  std::vector<GyroCalibration> calibs;
  for (const auto& m : sc.imus) calibs.push_back(m.calib);
  // The noise of the final biases: their RMS error against the truth over clean tracks of other
  // noise draws, per IMU (3 axes pooled).
  std::vector<double> se(3, 0.0);
  constexpr int kDraws = 6;
  for (int s = 0; s < kDraws; ++s) {
    sc.seed = 100 + s;
    const Data d = Generate(sc);
    const StageBResult r = TrackStageB(d.series, d.refs, calibs, {sc.noise});
    for (int i = 0; i < 3; ++i) se[i] += (r.imus[i].bias_end - d.bias[i].back()).squaredNorm() / 3.0;
  }
  sc.seed = 11;
  const Data clean = Generate(sc);
  const StageBResult r_clean = TrackStageB(clean.series, clean.refs, calibs, {sc.noise});
  std::mt19937_64 rng(7);
  std::normal_distribution<double> nd(0.0, 1.0);
  // The wild frame in the middle of the track, and near its end where it weighs most on the final
  // bias (the last ~1 s of references smooth it).
  for (int from_end : {150, 10, 3}) {
    Data wild = clean;
    const size_t j = wild.refs.size() - 1 - from_end;
    wild.refs[j].R_w_m = Exp(Vec3(nd(rng), nd(rng), nd(rng)).normalized() * (0.5 + 2.5 * (rng() % 1000) / 1000.0));
    SCOPED_TRACE("wild frame " + std::to_string(j) + " at t = " + std::to_string(wild.refs[j].t_s) + " s, " +
                 std::to_string(AngleBetween(wild.refs[j].R_w_m, clean.R_true_ref[j])) + " rad off");
    const StageBResult robust = TrackStageB(wild.series, wild.refs, calibs, {sc.noise});
    StageBOptions plain_opt;
    plain_opt.solve.reference_loss_k = 0.0;
    const StageBResult plain = TrackStageB(wild.series, wild.refs, calibs, {sc.noise}, plain_opt);
    ASSERT_FALSE(robust.warnings.empty());
    EXPECT_NE(robust.warnings.front().find("solved with the robust loss"), std::string::npos)
        << robust.warnings.front();
    bool plain_within = true;
    for (int i = 0; i < 3; ++i) {
      const double noise = std::sqrt(se[i] / kDraws);  // [rad/s] 1-sigma per axis
      const Vec3 moved = robust.imus[i].bias_end - r_clean.imus[i].bias_end;
      const Vec3 moved_plain = plain.imus[i].bias_end - r_clean.imus[i].bias_end;
      std::printf("wild frame %zu: imu%d final-bias noise %.2e rad/s; moved %.2e robust, %.2e plain\n", j, i, noise,
                  moved.cwiseAbs().maxCoeff(), moved_plain.cwiseAbs().maxCoeff());
      EXPECT_LT(moved.cwiseAbs().maxCoeff(), noise) << "imu" << i;
      plain_within = plain_within && moved_plain.cwiseAbs().maxCoeff() < noise;
    }
    // A frame mid-track weighs little on the final bias even unweighted (about half its noise
    // here); near the end, least squares moves it by 50-300 times its noise.
    if (from_end < 150) {
      EXPECT_FALSE(plain_within) << "without the robust loss the wild frame should move some bias beyond its noise";
    }
  }
  // The clean track: no reference beyond the threshold, so the numbers are least squares' own.
  EXPECT_TRUE(r_clean.warnings.empty()) << r_clean.warnings.front();
  StageBOptions plain_opt;
  plain_opt.solve.reference_loss_k = 0.0;
  const StageBResult r_plain = TrackStageB(clean.series, clean.refs, calibs, {sc.noise}, plain_opt);
  for (int i = 0; i < 3; ++i) EXPECT_EQ(r_plain.imus[i].bias_end, r_clean.imus[i].bias_end);
}

// Stage A takes the same loss (the same reference term): a wild frame in the calibration
// recording moves C and R_m_i of every track. Least squares moves them here by ~50 times their
// 1-sigma (still within StageAProblems' model-error floor, so nothing warns), the robust loss by
// a few hundredths of it.
TEST(StageARobustLoss, OneWildReferenceFrameBarelyMovesTheCalibration) {
  Scenario sc;
  sc.imus = ThreeImus();
  sc.ref_sigma_rad = 0.05 * kDeg;
  sc.seed = 3;
  const Data d = Generate(sc);
  Data wild = d;
  wild.refs[d.refs.size() / 2].R_w_m = d.refs[d.refs.size() / 2].R_w_m * Exp(Vec3(1.1, -0.7, 1.6));
  const StageAResult clean = CalibrateStageA(d.series, d.refs, {sc.noise});
  const StageAResult robust = CalibrateStageA(wild.series, wild.refs, {sc.noise});
  StageAOptions plain_opt;
  plain_opt.solve.reference_loss_k = 0.0;
  const StageAResult plain = CalibrateStageA(wild.series, wild.refs, {sc.noise}, plain_opt);
  // The largest move of any parameter in units of its 1-sigma.
  const auto moved = [&](const StageAResult& r) {
    double m = 0.0;
    for (int i = 0; i < 3; ++i) {
      const Vec3 e = Log(clean.imus[i].calib.R_m_i.transpose() * r.imus[i].calib.R_m_i);
      for (int a = 0; a < 3; ++a) m = std::max(m, std::abs(e(a)) / clean.imus[i].sigma_R_m_i_rad(a));
      for (int row = 0; row < 3; ++row)
        for (int c = 0; c <= row; ++c)
          m = std::max(
              m, std::abs(r.imus[i].calib.C(row, c) - clean.imus[i].calib.C(row, c)) / clean.imus[i].sigma_C(row, c));
    }
    return m;
  };
  std::printf("stage A moved by %.3g sigma (robust), %.3g sigma (least squares)\n", moved(robust), moved(plain));
  EXPECT_LT(moved(robust), 0.1);
  EXPECT_GT(moved(plain), 1.0);
  ASSERT_FALSE(robust.warnings.empty());
  EXPECT_NE(robust.warnings.front().find("solved with the robust loss"), std::string::npos) << robust.warnings.front();
}

// ---------------------------------------------------------------------------------------------
}  // namespace
}  // namespace bacsim::fusion
