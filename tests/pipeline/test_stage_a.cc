// The one stage A (pipeline/stage_a.h): the density precedence, and the covariance policy and
// check applied to a solve on a synthetic track whose truth is known.
#include "bacsim/pipeline/stage_a.h"

#include <gtest/gtest.h>

#include "bacsim/data/references.h"
#include "bacsim/data/stage_a_target.h"
#include "data/synthetic_track.h"

namespace bacsim::pipeline {
namespace {

TEST(ChooseDensities, OptionThenSensorYamlThenAllanThenDefault) {
  std::vector<DensityEvidence> imus(4);
  for (size_t i = 0; i < imus.size(); ++i) imus[i].name = "imu" + std::to_string(i);
  imus[0].stated_noise = 2e-3;
  imus[0].stated_random_walk = 3e-5;
  imus[1].stated_noise = 2e-3;
  imus[2].allan = core::Vec3(1e-3, 2e-3, 2e-3);
  std::vector<std::string> source, warnings;
  DensityOverride none;
  none.static_min_s = 4.0;
  const auto d = ChooseDensities(imus, none, &source, &warnings);
  ASSERT_EQ(d.size(), 4u);
  EXPECT_EQ(source, (std::vector<std::string>{"sensor.yaml", "sensor.yaml", "allan", "default"}));
  EXPECT_DOUBLE_EQ(d[0].noise_density, 2e-3);
  EXPECT_DOUBLE_EQ(d[0].bias_random_walk, 3e-5);
  EXPECT_DOUBLE_EQ(d[2].noise_density, std::sqrt((1e-6 + 4e-6 + 4e-6) / 3.0));  // RMS over the axes
  const fusion::ImuNoiseDensities library_default;
  EXPECT_DOUBLE_EQ(d[3].noise_density, library_default.noise_density);
  EXPECT_DOUBLE_EQ(d[1].bias_random_walk, library_default.bias_random_walk);
  // imu3 lacks both densities, imu1 and imu2 the random walk: four warnings, each naming its IMU.
  ASSERT_EQ(warnings.size(), 4u);
  EXPECT_NE(warnings[0].find("imu1: no gyroscope_random_walk"), std::string::npos) << warnings[0];
  EXPECT_NE(warnings[2].find("imu3: no gyroscope_noise_density"), std::string::npos) << warnings[2];
  EXPECT_NE(warnings[2].find(">= 4 s"), std::string::npos) << warnings[2];

  DensityOverride chosen;
  chosen.noise = 5e-3;
  chosen.random_walk = 7e-5;
  warnings.clear();
  const auto o = ChooseDensities(imus, chosen, &source, &warnings);
  for (const auto& x : o) {
    EXPECT_DOUBLE_EQ(x.noise_density, 5e-3);
    EXPECT_DOUBLE_EQ(x.bias_random_walk, 7e-5);
  }
  EXPECT_EQ(source, std::vector<std::string>(4, "option"));
  EXPECT_TRUE(warnings.empty());
}


// A 20 s synthetic track of known calibration: the solve passes the check against the constant C
// the track supports; the same solve judged against a C 20 % off (a scale jump) fails it, naming
// the IMU.
TEST(RunStageA, PassesAgainstTheTruthAndFailsAgainstAWrongC) {
  data::testing::SyntheticTrackOptions o;
  o.duration_s = 20.0;
  o.gyro_sigma = 0.002;
  const data::Track t = data::testing::SyntheticTrack(o);
  const double sigma = o.ref_sigma_deg * M_PI / 180.0;
  const auto refs = data::TrackReferences(t, data::UniformFrameCovariance(t, sigma), {});
  fusion::ImuNoiseDensities d;
  d.noise_density = o.gyro_sigma / std::sqrt(o.imu_rate_hz);
  d.bias_random_walk = 1e-6;
  StageARun run;
  run.targets = data::ConstantCTargets(t, refs.front().t_s, refs.back().t_s);
  const StageAOutcome good = RunStageA(t.w_meas, refs, std::vector<fusion::ImuNoiseDensities>(3, d), run);
  ASSERT_EQ(good.result.imus.size(), 3u);
  EXPECT_TRUE(good.check.problems.empty()) << good.check.problems.front();
  EXPECT_LT(good.check.worst_ratio, 1.0);
  for (int i = 0; i < 3; ++i)
    EXPECT_LT((good.result.calibs[i].C - t.calib_true[i].C).cwiseAbs().maxCoeff(), 5e-3) << "imu" << i;

  run.targets[1].calib.C *= 1.2;
  const StageAOutcome bad = RunStageA(t.w_meas, refs, std::vector<fusion::ImuNoiseDensities>(3, d), run);
  ASSERT_FALSE(bad.check.problems.empty());
  EXPECT_NE(bad.check.problems.front().find("imu1"), std::string::npos) << bad.check.problems.front();
  EXPECT_GT(bad.check.worst_ratio, 1.0);
}

}  // namespace
}  // namespace bacsim::pipeline
