#include "bacsim/data/stage_a_target.h"

#include <Eigen/Cholesky>
#include <Eigen/LU>
#include <cmath>
#include <stdexcept>
#include <string>

namespace bacsim::data {

namespace {
constexpr int kMinSamples = 10;

// One IMU's constant-C fit over samples [k0, k1]: per row r the normal equations of
// C(r, 0..r) u = w_true(r), then the u(c)^2-weighted spread of C(t)(r, c) about the fit.
fusion::CalibrationTarget FitOne(const Track& t, int i, int k0, int k1) {
  Eigen::Matrix3d UU = Eigen::Matrix3d::Zero(), UY = Eigen::Matrix3d::Zero();  // sum u u^T, sum u y^T
  std::vector<Eigen::Vector3d> u(k1 - k0 + 1);
  for (int k = k0; k <= k1; ++k) {
    const Eigen::Vector3d w = t.w_true.w.block<3, 1>(3 * i, k);
    u[k - k0] = t.C_true[i][k].partialPivLu().solve(w);
    UU += u[k - k0] * u[k - k0].transpose();
    UY += u[k - k0] * w.transpose();
  }
  fusion::CalibrationTarget out;
  out.calib = t.calib_true[i];
  out.C_nominal = t.calib_true[i].C;
  out.calib.C.setZero();
  for (int r = 0; r < 3; ++r) {
    const Eigen::MatrixXd A = UU.topLeftCorner(r + 1, r + 1);
    const Eigen::LDLT<Eigen::MatrixXd> ldlt(A);
    if (ldlt.info() != Eigen::Success || !(ldlt.rcond() > 1e-10))
      throw std::invalid_argument("ConstantCTargets: imu" + std::to_string(i) +
                                  ": the motion over the span leaves row " + std::to_string(r) + " of C undetermined");
    const Eigen::VectorXd row = ldlt.solve(UY.col(r).head(r + 1));
    for (int c = 0; c <= r; ++c) out.calib.C(r, c) = row(c);
  }
  for (int r = 0; r < 3; ++r)
    for (int c = 0; c <= r; ++c) {
      double num = 0.0, den = 0.0;
      for (int k = k0; k <= k1; ++k) {
        const double wgt = u[k - k0](c) * u[k - k0](c), d = t.C_true[i][k](r, c) - out.calib.C(r, c);
        num += wgt * d * d;
        den += wgt;
      }
      out.C_spread(r, c) = den > 0.0 ? std::sqrt(num / den) : 0.0;
    }
  return out;
}
}  // namespace

std::vector<fusion::CalibrationTarget> ConstantCTargets(const Track& track, double t_begin_s, double t_end_s) {
  const int n = track.NumImus(), K = track.NumImuSamples();
  if (static_cast<int>(track.C_true.size()) != n || static_cast<int>(track.calib_true.size()) != n ||
      track.w_true.w.rows() != 3 * n || track.w_true.w.cols() != K)
    throw std::invalid_argument("ConstantCTargets: the track has no true C(t), mounting or rates for each of its " +
                                std::to_string(n) + " IMUs");
  int k0 = 0, k1 = K - 1;
  while (k0 < K && track.t_imu_s[k0] < t_begin_s) ++k0;
  while (k1 >= 0 && track.t_imu_s[k1] > t_end_s) --k1;
  if (k1 - k0 + 1 < kMinSamples)
    throw std::invalid_argument("ConstantCTargets: " + std::to_string(std::max(0, k1 - k0 + 1)) +
                                " IMU samples in the span, at least " + std::to_string(kMinSamples) + " needed");
  std::vector<fusion::CalibrationTarget> out;
  for (int i = 0; i < n; ++i) {
    if (static_cast<int>(track.C_true[i].size()) != K)
      throw std::invalid_argument("ConstantCTargets: imu" + std::to_string(i) + " has no true C(t) per sample");
    out.push_back(FitOne(track, i, k0, k1));
  }
  return out;
}

void ReferenceSpan(const Track& track, double* t_begin_s, double* t_end_s) {
  *t_begin_s = track.t_imu_s.empty() ? 0.0 : track.t_imu_s.front();
  *t_end_s = track.t_imu_s.empty() ? 0.0 : track.t_imu_s.back();
  int first = -1, last = -1;
  for (int j = 0; j < track.NumFrames(); ++j)
    if (track.ref_valid[j]) {
      if (first < 0) first = j;
      last = j;
    }
  if (first < 0) return;
  *t_begin_s = track.t_cam_exposure_s[first];
  *t_end_s = track.t_cam_exposure_s[last];
}

}  // namespace bacsim::data
