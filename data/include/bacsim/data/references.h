// The one conversion from a track's camera frames to the fusion core's orientation references.
// A frame stamped t_cam on the camera clock was exposed at t_cam - time_offset_s on the IMU clock;
// valid frames from the first IMU sample up to until_s (IMU clock) become references with their
// covariance, every variance below cov_floor_rad2 (per eigen-direction) raised to it.
#pragma once

#include <limits>
#include <vector>

#include "bacsim/data/track.h"
#include "bacsim/fusion/calibration.h"

namespace bacsim::data {

struct ReferenceOptions {
  double time_offset_s = 0.0;  // [s] camera clock minus IMU clock used to stamp the frames
  double until_s = std::numeric_limits<double>::infinity();  // [s] IMU clock, last frame kept (+1 ns)
  double cov_floor_rad2 = 0.0;  // [rad^2] smallest variance per direction (a maximum, not added); 0 = none
};

// frame_cov: one tangent-space covariance [rad^2] per frame of the track. Throws
// std::invalid_argument when its size differs from the track's frame count.
std::vector<fusion::OrientationReference> TrackReferences(const Track& track, const std::vector<core::Mat3>& frame_cov,
                                                          const ReferenceOptions& options);

// sigma_rad^2 I for every frame of the track (a camera of known per-axis accuracy).
std::vector<core::Mat3> UniformFrameCovariance(const Track& track, double sigma_rad);

}  // namespace bacsim::data
