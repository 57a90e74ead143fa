#include "bacsim/data/references.h"

#include <cmath>
#include <stdexcept>
#include <string>

namespace bacsim::data {

std::vector<fusion::OrientationReference> TrackReferences(const Track& t,
                                                          const std::vector<core::Mat3>& frame_cov,
                                                          const ReferenceOptions& o) {
  if (static_cast<int>(frame_cov.size()) != t.NumFrames())
    throw std::invalid_argument("TrackReferences: " + std::to_string(frame_cov.size()) + " covariances for " +
                                std::to_string(t.NumFrames()) + " camera frames");
  std::vector<fusion::OrientationReference> refs;
  if (t.t_imu_s.empty()) return refs;
  for (int j = 0; j < t.NumFrames(); ++j) {
    const double t_imu = t.t_cam_s[j] - o.time_offset_s;
    if (!t.ref_valid[j] || t_imu > o.until_s + 1e-9 || t_imu < t.t_imu_s.front()) continue;
    fusion::OrientationReference r;
    r.t_s = t_imu;
    r.R_w_m = t.R_w_m_ref[j];
    r.cov = frame_cov[j] + core::Mat3::Identity() * o.cov_floor_rad2;
    refs.push_back(r);
  }
  return refs;
}

std::vector<core::Mat3> UniformFrameCovariance(const Track& t, double sigma_rad) {
  return std::vector<core::Mat3>(t.NumFrames(), core::Mat3::Identity() * std::pow(sigma_rad, 2));
}

}  // namespace bacsim::data
