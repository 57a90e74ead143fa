// The one track-to-references conversion: clock, window, validity and covariance floor.
#include <gtest/gtest.h>

#include "bacsim/data/references.h"
#include "bacsim/core/so3.h"
#include "synthetic_track.h"

namespace bacsim::data {
namespace {

TEST(TrackReferences, StampsOnTheImuClockWithinTheWindow) {
  testing::SyntheticTrackOptions o;
  o.duration_s = 3.0;
  o.time_offset_s = 0.0073;
  Track t = testing::SyntheticTrack(o);
  t.ref_valid[4] = false;
  const std::vector<core::Mat3> cov = UniformFrameCovariance(t, 1e-3);
  ReferenceOptions ro;
  ro.time_offset_s = o.time_offset_s;
  ro.until_s = 2.0;
  ro.cov_floor_rad2 = 1e-8;
  const auto refs = TrackReferences(t, cov, ro);
  int expected = 0;
  for (int j = 0; j < t.NumFrames(); ++j) expected += t.ref_valid[j] && t.t_cam_exposure_s[j] <= 2.0 + 1e-9;
  ASSERT_EQ(static_cast<int>(refs.size()), expected);
  size_t q = 0;
  for (int j = 0; j < t.NumFrames() && q < refs.size(); ++j) {
    if (!t.ref_valid[j] || t.t_cam_exposure_s[j] > 2.0 + 1e-9) continue;
    EXPECT_NEAR(refs[q].t_s, t.t_cam_exposure_s[j], 1e-12);
    EXPECT_EQ(refs[q].R_w_m, t.R_w_m_ref[j]);
    EXPECT_NEAR(refs[q].cov(0, 0), 1e-6, 1e-20);  // above the floor: as stated, nothing added
    EXPECT_EQ(refs[q].cov(0, 1), 0.0);
    ++q;
  }
  EXPECT_LE(refs.back().t_s, 2.0 + 1e-9);
}

// The floor is a maximum per eigen-direction: a variance below it is raised to it, the rest of
// the covariance (its other directions, its axes) is left as stated.
TEST(TrackReferences, TheFloorRaisesOnlyTheDirectionsBelowIt) {
  const Track t = testing::SyntheticTrack({});
  const core::Mat3 R = core::Exp(core::Vec3(0.3, -0.5, 0.8));
  const core::Mat3 cov = R * core::Vec3(4e-8, 1e-9, 2e-6).asDiagonal() * R.transpose();
  ReferenceOptions ro;
  ro.cov_floor_rad2 = 1e-8;
  const auto refs = TrackReferences(t, std::vector<core::Mat3>(t.NumFrames(), cov), ro);
  ASSERT_FALSE(refs.empty());
  const core::Mat3 expected = R * core::Vec3(4e-8, 1e-8, 2e-6).asDiagonal() * R.transpose();
  EXPECT_LT((refs[0].cov - expected).cwiseAbs().maxCoeff(), 1e-18);
  ro.cov_floor_rad2 = 1e-9 * 0.5;  // below every variance: the covariance unchanged
  const auto same = TrackReferences(t, std::vector<core::Mat3>(t.NumFrames(), cov), ro);
  EXPECT_EQ(same[0].cov, cov);
}

TEST(TrackReferences, FramesBeforeTheFirstImuSampleAreLeftOut) {
  testing::SyntheticTrackOptions o;
  o.time_offset_s = 0.0;
  const Track t = testing::SyntheticTrack(o);
  ReferenceOptions ro;
  ro.time_offset_s = 0.02;  // an estimate 20 ms too large moves the first frame before t = 0
  const auto refs = TrackReferences(t, UniformFrameCovariance(t, 1e-3), ro);
  ASSERT_FALSE(refs.empty());
  EXPECT_GE(refs.front().t_s, t.t_imu_s.front());
  EXPECT_EQ(static_cast<int>(refs.size()), t.NumFrames() - 1);
}

TEST(TrackReferences, CovarianceCountMustMatchFrames) {
  const Track t = testing::SyntheticTrack({});
  try {
    TrackReferences(t, std::vector<core::Mat3>(3, core::Mat3::Identity()), {});
    FAIL() << "no exception";
  } catch (const std::invalid_argument& e) {
    EXPECT_NE(std::string(e.what()).find("3 covariances for " + std::to_string(t.NumFrames()) + " camera frames"),
              std::string::npos)
        << e.what();
  }
}

}  // namespace
}  // namespace bacsim::data
