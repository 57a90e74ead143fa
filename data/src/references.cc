#include "bacsim/data/references.h"

#include <Eigen/Eigenvalues>
#include <cmath>
#include <stdexcept>
#include <string>

namespace bacsim::data {

std::vector<fusion::OrientationReference> TrackReferences(const Track& t, const std::vector<core::Mat3>& frame_cov,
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
    r.cov = frame_cov[j];
    if (o.cov_floor_rad2 > 0.0) {
      // A maximum, not a sum: variances below the floor (per eigen-direction) are raised to it,
      // the others are left as stated.
      const Eigen::SelfAdjointEigenSolver<core::Mat3> es(0.5 * (r.cov + r.cov.transpose()));
      const core::Vec3 ev = es.eigenvalues().cwiseMax(o.cov_floor_rad2);
      if ((es.eigenvalues().array() < o.cov_floor_rad2).any())
        r.cov = es.eigenvectors() * ev.asDiagonal() * es.eigenvectors().transpose();
    }
    refs.push_back(r);
  }
  return refs;
}

std::vector<core::Mat3> UniformFrameCovariance(const Track& t, double sigma_rad) {
  return std::vector<core::Mat3>(t.NumFrames(), core::Mat3::Identity() * std::pow(sigma_rad, 2));
}

}  // namespace bacsim::data
