// Camera-IMU time offset from angular-speed cross-correlation.
#include <gtest/gtest.h>

#include <cstdio>

#include "bacsim/data/time_sync.h"
#include "synthetic_track.h"

namespace bacsim::data {
namespace {

// 15 s of hand-held-like motion, camera-like reference noise (0.05 deg per axis).
Track NoisyTrack(double offset_s, uint32_t track) {
  testing::SyntheticTrackOptions o;
  o.duration_s = 15.0;
  o.time_offset_s = offset_s;
  o.ref_sigma_deg = 0.05;
  o.seed = 2024 + track;
  return testing::SyntheticTrack(o);
}

TEST(TimeSync, RecoversKnownOffsetsWithinOneMillisecond) {
  int t = 0;
  for (double offset : {0.0073, -0.0121, 0.0, 0.0456}) {
    const Track tr = NoisyTrack(offset, t++);
    const TimeOffsetEstimate est =
        EstimateTimeOffset(tr.t_cam_s, tr.R_w_m_ref, tr.ref_valid, tr.w_meas);
    EXPECT_NEAR(est.offset_s, offset, 1e-3) << "offset " << offset;
    std::printf("time offset %+.4f s: estimate %+.5f s, error %+.3f ms\n", offset, est.offset_s,
                1e3 * (est.offset_s - offset));
    EXPECT_GT(est.peak_correlation, 0.9);
    EXPECT_GT(est.intervals_used, 300);
  }
}

TEST(TimeSync, SkipsInvalidFramesAndRejectsBadInput) {
  Track tr = NoisyTrack(0.0073, 7);
  for (size_t j = 0; j < tr.ref_valid.size(); j += 4) tr.ref_valid[j] = false;
  const TimeOffsetEstimate est = EstimateTimeOffset(tr.t_cam_s, tr.R_w_m_ref, tr.ref_valid, tr.w_meas);
  EXPECT_NEAR(est.offset_s, 0.0073, 1e-3);
  std::vector<bool> short_valid(3, true);
  EXPECT_THROW(EstimateTimeOffset(tr.t_cam_s, tr.R_w_m_ref, short_valid, tr.w_meas),
               std::invalid_argument);
  std::vector<bool> none(tr.ref_valid.size(), false);
  EXPECT_THROW(EstimateTimeOffset(tr.t_cam_s, tr.R_w_m_ref, none, tr.w_meas), std::invalid_argument);
  // Offset outside the search range: the peak is at the edge.
  const Track far = NoisyTrack(0.2, 8);
  TimeOffsetOptions o;
  o.max_offset_s = 0.05;
  EXPECT_THROW(EstimateTimeOffset(far.t_cam_s, far.R_w_m_ref, far.ref_valid, far.w_meas, o),
               std::invalid_argument);
}

}  // namespace
}  // namespace bacsim::data
