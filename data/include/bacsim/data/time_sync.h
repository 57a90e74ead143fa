// Camera-IMU time offset from the angular speed both sensors see (the paper reached < 3 ms).
//
// Camera: the mean angular speed over each pair of consecutive valid frames,
// |Log(R_j^T R_(j+1))| / (t_(j+1) - t_j), on the camera clock. Gyros: |w| averaged over the IMUs
// (a magnitude, so no mounting or frame is needed), integrated to S(t) = int |w| dt so that the
// gyros' mean speed over any interval [a, b] is (S(b) - S(a)) / (b - a). For a candidate offset d
// (camera clock minus IMU clock) each camera interval maps to [a - d, b - d] on the IMU clock; the
// normalised cross-correlation of the two speed series is evaluated on a grid of d with the IMU
// period as spacing, and the peak is refined below one sample by a parabola through the best grid
// point and its two neighbours.
#pragma once

#include <Eigen/Core>
#include <vector>

#include "bacsim/fusion/integration.h"

namespace bacsim::data {

struct TimeOffsetOptions {
  double max_offset_s = 0.1;  // [s] search range +-max_offset_s
  double grid_step_s = 0.0;   // [s] lag grid; 0 = the IMU sample period
};

struct TimeOffsetEstimate {
  double offset_s = 0.0;          // [s] camera clock minus IMU clock
  double peak_correlation = 0.0;  // [-] normalised correlation at the best grid lag
  int intervals_used = 0;         // camera intervals inside the gyro span at every lag
};

// Throws std::invalid_argument when sizes disagree, fewer than 10 camera intervals remain, or the
// best lag is at the edge of the search range (the offset would be outside it).
TimeOffsetEstimate EstimateTimeOffset(const std::vector<double>& t_cam_s,
                                      const std::vector<Eigen::Matrix3d>& R_w_m_cam,
                                      const std::vector<bool>& valid,
                                      const fusion::MultiImuSeries& gyro,
                                      const TimeOffsetOptions& options = {});

}  // namespace bacsim::data
