// data::ConstantCTargets: the constant C a stage A can recover from a track whose true C(t)
// varies, and fusion::CheckStageA judging a stage-A result against it.
#include <gtest/gtest.h>

#include "bacsim/data/stage_a_target.h"
#include "synthetic_track.h"

namespace bd = bacsim::data;
namespace bf = bacsim::fusion;
namespace bc = bacsim::core;

namespace {

// A stage-A result holding the given calibrations with the given 1-sigma on every element.
bf::StageAResult ResultOf(const std::vector<bf::GyroCalibration>& calibs, double sigma_c) {
  bf::StageAResult r;
  for (const auto& c : calibs) {
    bf::StageAImu m;
    m.calib = c;
    m.converged = true;
    m.sigma_C = bc::Mat3::Constant(sigma_c).triangularView<Eigen::Lower>();
    m.sigma_R_m_i_rad = bc::Vec3::Constant(1e-4);
    r.imus.push_back(m);
    r.calibs.push_back(c);
  }
  return r;
}

}  // namespace

TEST(ConstantCTarget, ConstantCIsRecoveredExactlyWithNoSpread) {
  bd::testing::SyntheticTrackOptions o;
  o.duration_s = 6.0;
  const bd::Track t = bd::testing::SyntheticTrack(o);
  const auto targets = bd::ConstantCTargets(t, 0.0, 6.0);
  ASSERT_EQ(targets.size(), 3u);
  for (int i = 0; i < 3; ++i) {
    EXPECT_LT((targets[i].calib.C - t.calib_true[i].C).cwiseAbs().maxCoeff(), 1e-12) << i;
    EXPECT_LT(targets[i].C_spread.maxCoeff(), 1e-12) << i;
    EXPECT_TRUE(targets[i].calib.R_m_i.isApprox(t.calib_true[i].R_m_i));
    EXPECT_TRUE(targets[i].C_nominal.isApprox(t.calib_true[i].C));
  }
}

// C(1,1) of imu2 steps by +4 % half way: the target sits between the two levels (2 % up, the
// rate-weighted middle), the spread is about half the step, the other elements stay exact; only
// the span's samples count.
TEST(ConstantCTarget, StepInCGivesTheMiddleAndItsSpread) {
  bd::testing::SyntheticTrackOptions o;
  o.duration_s = 20.0;
  bd::Track t = bd::testing::SyntheticTrack(o);
  const double c0 = t.calib_true[2].C(1, 1);
  for (int k = 0; k < t.NumImuSamples(); ++k)
    if (t.t_imu_s[k] >= 10.0) t.C_true[2][k](1, 1) = c0 + 0.04;
  const auto targets = bd::ConstantCTargets(t, 0.0, 20.0);
  EXPECT_NEAR(targets[2].calib.C(1, 1), c0 + 0.02, 0.006);
  EXPECT_NEAR(targets[2].C_spread(1, 1), 0.02, 0.004);
  EXPECT_LT(std::abs(targets[2].calib.C(0, 0) - t.calib_true[2].C(0, 0)), 1e-12);
  EXPECT_LT(targets[2].C_spread(0, 0), 1e-12);
  EXPECT_LT(targets[0].C_spread.maxCoeff(), 1e-12);
  // Before the step only: C0 again, no spread.
  const auto early = bd::ConstantCTargets(t, 0.0, 9.9);
  EXPECT_LT(std::abs(early[2].calib.C(1, 1) - c0), 1e-12);
  EXPECT_LT(early[2].C_spread(1, 1), 1e-12);
}

TEST(ConstantCTarget, RefusesATrackWithoutTruthOrSamples) {
  bd::testing::SyntheticTrackOptions o;
  bd::Track t = bd::testing::SyntheticTrack(o);
  EXPECT_THROW(bd::ConstantCTargets(t, 5.0, 6.0), std::invalid_argument);  // no sample in the span
  t.C_true.clear();
  EXPECT_THROW(bd::ConstantCTargets(t, 0.0, 2.0), std::invalid_argument);
}

// The check: an estimate at the target passes, one off the target by more than 5 sigma + spread +
// floor fails naming the element, the target and the nominal; a spread above kMaxCSpread fails
// whatever the estimate; the worst ratio names where.
TEST(ConstantCTarget, CheckStageAAgainstTheTarget) {
  bd::testing::SyntheticTrackOptions o;
  o.duration_s = 20.0;
  bd::Track t = bd::testing::SyntheticTrack(o);
  const double c0 = t.calib_true[1].C(0, 0);
  for (int k = 0; k < t.NumImuSamples(); ++k)
    if (t.t_imu_s[k] >= 10.0) t.C_true[1][k](0, 0) = c0 - 0.03;
  const auto targets = bd::ConstantCTargets(t, 0.0, 20.0);
  std::vector<bf::GyroCalibration> at_target;
  for (const auto& g : targets) at_target.push_back(g.calib);
  const bf::StageACheck ok = bf::CheckStageA(ResultOf(at_target, 1e-4), targets);
  EXPECT_TRUE(ok.problems.empty()) << ok.problems.front();
  EXPECT_LT(ok.worst_ratio, 1e-6);
  // The nominal C0 is 1.5 % from the target: within 5 sigma + spread (~1.5 %) + floor, so the
  // check against the target passes where the old one against the nominal (floor 0.01) fails.
  std::vector<bf::GyroCalibration> nominal = t.calib_true;
  EXPECT_TRUE(bf::CheckStageA(ResultOf(nominal, 1e-4), targets).problems.empty());
  EXPECT_FALSE(bf::StageAProblems(ResultOf(at_target, 1e-4), t.calib_true).empty());
  // 0.03 beyond the target: out, named.
  std::vector<bf::GyroCalibration> off = at_target;
  off[1].C(0, 0) += 0.03;
  const bf::StageACheck bad = bf::CheckStageA(ResultOf(off, 1e-4), targets);
  ASSERT_EQ(bad.problems.size(), 1u);
  EXPECT_EQ(bad.problems[0].rfind("imu1: C(0,0) = ", 0), 0u) << bad.problems[0];
  EXPECT_NE(bad.problems[0].find("the constant C the calibration track supports; nominal"), std::string::npos);
  EXPECT_GT(bad.worst_ratio, 1.0);
  EXPECT_EQ(bad.worst, "imu1 C(0,0)");
  // A 20 % step: the spread (~10 %) is more than any constant C stands for.
  for (int k = 0; k < t.NumImuSamples(); ++k)
    if (t.t_imu_s[k] >= 10.0) t.C_true[1][k](0, 0) = c0 * 1.2;
  const auto jump = bd::ConstantCTargets(t, 0.0, 20.0);
  std::vector<bf::GyroCalibration> at_jump;
  for (const auto& g : jump) at_jump.push_back(g.calib);
  const bf::StageACheck j = bf::CheckStageA(ResultOf(at_jump, 1e-4), jump);
  ASSERT_EQ(j.problems.size(), 1u);
  EXPECT_NE(j.problems[0].find("imu1: the true C(t) moves by"), std::string::npos) << j.problems[0];
}
