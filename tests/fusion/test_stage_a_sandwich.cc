// Stage A's sandwich covariance (CovarianceModel::kSandwich, fusion/src/stage_a_sandwich.h)
// against the information inverse, on synthetic data whose truth is known: with iid reference
// errors both describe the scatter of the estimates; with reference errors correlated in time
// (an AR(1) across frames, the noise model still saying iid) the information inverse is
// overconfident and the sandwich is not. The statistic is the mean NEES over seeds, whose Monte
// Carlo standard error is stated beside each bound.
#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "bacsim/fusion/calibration.h"
#include "calibration_synthetic.h"

namespace bacsim::fusion {
namespace {
using core::Log;
using core::Mat3;
using core::Vec3;

using synthetic::Data;
using synthetic::Generate;
using synthetic::kDeg;
using synthetic::Scenario;
using synthetic::ThreeImus;

struct Nees {
  double R = 0.0, joint = 0.0, R_se = 0.0;
  int n = 0;
};

// Mean NEES of R_m_i (3 dof) and of the joint 9 over `seeds` seeds, one IMU each.
Nees MeanNees(double rho, CovarianceModel model, int seeds) {
  Nees out;
  double sq = 0.0;
  for (int s = 0; s < seeds; ++s) {
    Scenario sc;
    sc.duration_s = 10.0;
    sc.seed = 300 + s;
    sc.imus = {ThreeImus()[s % 3]};
    sc.ref_sigma_rad = 0.05 * kDeg;
    sc.ref_ar1_rho = rho;
    const Data d = Generate(sc);
    StageAOptions o;
    o.model = model;
    const StageAImu m = CalibrateStageA(d.series, d.refs, {sc.noise}, o).imus[0];
    Eigen::Matrix<double, 9, 1> e;
    const Mat3 dC = m.calib.C - sc.imus[0].calib.C;
    e << dC(0, 0), dC(1, 0), dC(1, 1), dC(2, 0), dC(2, 1), dC(2, 2),
        Log(sc.imus[0].calib.R_m_i.transpose() * m.calib.R_m_i);
    const Vec3 eR = e.tail<3>();
    const double nr = eR.dot(m.CovR().ldlt().solve(eR));
    out.R += nr;
    sq += nr * nr;
    out.joint += e.dot(m.cov.ldlt().solve(e));
    ++out.n;
  }
  out.R /= out.n;
  out.joint /= out.n;
  out.R_se = std::sqrt((sq / out.n - out.R * out.R) / (out.n - 1));
  return out;
}

TEST(StageASandwich, AgreesWithTheInformationWhenTheNoiseModelHolds) {
  const Nees info = MeanNees(0.0, CovarianceModel::kInformation, 16);
  const Nees sw = MeanNees(0.0, CovarianceModel::kSandwich, 16);
  std::printf("iid frames: mean NEES R_m_i information %.2f, sandwich %.2f +- %.2f; joint %.2f, %.2f (3, 9)\n", info.R,
              sw.R, sw.R_se, info.joint, sw.joint);
  // 16 seeds: the mean of chi2(3) has a standard error of 0.61; bounds at about 2 of them
  // (measured: information 2.93, sandwich 3.17; joint 9.64, 11.12).
  EXPECT_GT(sw.R, 1.6);
  EXPECT_LT(sw.R, 4.6);
  EXPECT_GT(sw.joint, 0.6 * 9.0);
  EXPECT_LT(sw.joint, 1.6 * 9.0);
}

TEST(StageASandwich, CarriesReferenceErrorsCorrelatedInTime) {
  const Nees info = MeanNees(0.8, CovarianceModel::kInformation, 16);
  const Nees sw = MeanNees(0.8, CovarianceModel::kSandwich, 16);
  std::printf(
      "AR(1) frames, rho 0.8: mean NEES R_m_i information %.2f +- %.2f, sandwich %.2f +- %.2f; "
      "joint %.2f, %.2f (3, 9)\n",
      info.R, info.R_se, sw.R, sw.R_se, info.joint, sw.joint);
  EXPECT_GT(info.R, 1.5 * 3.0);  // overconfident: the correlation is not in the noise model
  EXPECT_GT(sw.R, 1.6);
  EXPECT_LT(sw.R, 4.6);
  // The joint 9 over 10 s (300 references) carries the estimated covariance's own scatter, which
  // the NEES's inverse turns into an excess (measured 17.2 against the information's 52.5).
  EXPECT_LT(sw.joint, 0.5 * info.joint);
  EXPECT_LT(sw.joint, 2.2 * 9.0);
}

// The plain inverse is kept beside the sandwich, and observability is judged by it.
TEST(StageASandwich, KeepsTheInformationInverse) {
  Scenario sc;
  sc.duration_s = 6.0;
  sc.imus = {ThreeImus()[0]};
  sc.ref_sigma_rad = 0.05 * kDeg;
  const Data d = Generate(sc);
  StageAOptions info_opt;
  info_opt.model = CovarianceModel::kInformation;
  const StageAImu a = CalibrateStageA(d.series, d.refs, {sc.noise}).imus[0];
  const StageAImu b = CalibrateStageA(d.series, d.refs, {sc.noise}, info_opt).imus[0];
  EXPECT_EQ(a.model, CovarianceModel::kSandwich);
  EXPECT_EQ(b.model, CovarianceModel::kInformation);
  EXPECT_EQ(a.cov_information, b.cov);
  EXPECT_EQ(b.cov_information, b.cov);
  EXPECT_GE(a.hac_bandwidth, kMinHacBandwidth);
  EXPECT_EQ(b.hac_bandwidth, 0);
  EXPECT_NE(a.cov, b.cov);
}

}  // namespace
}  // namespace bacsim::fusion
