#include "bacsim/core/so3.h"

#include <Eigen/SVD>
#include <cmath>
#include <stdexcept>

namespace bacsim::core {
namespace {
constexpr double kSmallAngle = 1e-4;     // [rad] below: Taylor branches
constexpr double kNearPi = M_PI - 1e-3;  // [rad] above: Log reads the axis from the diagonal
}  // namespace

Mat3 Hat(const Vec3& v) {
  Mat3 S;
  S << 0.0, -v.z(), v.y(), v.z(), 0.0, -v.x(), -v.y(), v.x(), 0.0;
  return S;
}

Vec3 Vee(const Mat3& S) { return Vec3(S(2, 1) - S(1, 2), S(0, 2) - S(2, 0), S(1, 0) - S(0, 1)) * 0.5; }

Mat3 RightJacobian(const Vec3& phi) {
  const double th2 = phi.squaredNorm();
  const Mat3 W = Hat(phi);
  if (th2 < kSmallAngle * kSmallAngle) {
    // J_r = I - W/2 + W^2/6 + O(th^3).
    return Mat3::Identity() - 0.5 * W + (1.0 / 6.0) * W * W;
  }
  const double th = std::sqrt(th2);
  const double s = std::sin(0.5 * th);
  const double one_minus_cos = 2.0 * s * s;  // 1 - cos(th), numerically better
  return Mat3::Identity() - (one_minus_cos / th2) * W + ((th - std::sin(th)) / (th2 * th)) * W * W;
}

Mat3 RightJacobianInverse(const Vec3& phi) {
  const double th2 = phi.squaredNorm();
  const Mat3 W = Hat(phi);
  if (th2 < kSmallAngle * kSmallAngle) {
    // J_r^-1 = I + W/2 + W^2/12 + O(th^4).
    return Mat3::Identity() + 0.5 * W + (1.0 / 12.0) * W * W;
  }
  const double th = std::sqrt(th2);
  const double c = 1.0 / th2 - (1.0 + std::cos(th)) / (2.0 * th * std::sin(th));
  return Mat3::Identity() + 0.5 * W + c * W * W;
}

Mat3 Exp(const Vec3& phi, Mat3* J_r) {
  const double th2 = phi.squaredNorm();
  const Mat3 W = Hat(phi);
  Mat3 R;
  if (th2 < kSmallAngle * kSmallAngle) {
    // R = I + W + W^2/2 + O(th^3); the truncation is below 1e-12 here.
    R = Mat3::Identity() + W + 0.5 * W * W;
  } else {
    const double th = std::sqrt(th2);
    const double s = std::sin(0.5 * th);
    R = Mat3::Identity() + (std::sin(th) / th) * W + (2.0 * s * s / th2) * W * W;
  }
  if (J_r) *J_r = RightJacobian(phi);
  return R;
}

Vec3 Log(const Mat3& R, Mat3* J_r_inv) {
  const double cos_th = std::clamp(0.5 * (R.trace() - 1.0), -1.0, 1.0);
  const Vec3 skew = Vee(R);  // sin(th) * axis
  Vec3 phi;
  const double sin_th = skew.norm();
  const double th = std::atan2(sin_th, cos_th);
  if (th < kSmallAngle) {
    // th / sin(th) = 1 + th^2/6 + O(th^4).
    phi = skew * (1.0 + th * th / 6.0);
  } else if (th > kNearPi) {
    // Near pi the skew part vanishes; R + R^T = 2 cos(th) I + 2 (1 - cos(th)) a a^T.
    const Mat3 S = 0.5 * (R + R.transpose()) - cos_th * Mat3::Identity();
    int k = 0;
    S.diagonal().maxCoeff(&k);
    Vec3 a = S.col(k) / std::sqrt(std::max(S(k, k), 1e-300));
    a.normalize();
    // The skew part fixes the sign of the axis when it is not exactly pi.
    if (a.dot(skew) < 0.0) a = -a;
    phi = th * a;
  } else {
    phi = skew * (th / sin_th);
  }
  if (J_r_inv) *J_r_inv = RightJacobianInverse(phi);
  return phi;
}

double AngleBetween(const Mat3& R_a, const Mat3& R_b) { return Log(R_a.transpose() * R_b).norm(); }

Mat3 ProjectToSO3(const Mat3& M) {
  Eigen::JacobiSVD<Mat3> svd(M, Eigen::ComputeFullU | Eigen::ComputeFullV);
  Mat3 D = Mat3::Identity();
  D(2, 2) = (svd.matrixU() * svd.matrixV().transpose()).determinant() < 0 ? -1.0 : 1.0;
  return svd.matrixU() * D * svd.matrixV().transpose();
}

Mat3 MeanRotation(const std::vector<Mat3>& Rs, const std::vector<double>* weights) {
  if (Rs.empty()) throw std::invalid_argument("MeanRotation: no rotations given");
  if (weights && weights->size() != Rs.size())
    throw std::invalid_argument("MeanRotation: " + std::to_string(weights->size()) + " weights for " +
                                std::to_string(Rs.size()) + " rotations");
  double w_sum = 0.0;
  Mat3 M = Mat3::Zero();
  for (size_t i = 0; i < Rs.size(); ++i) {
    const double w = weights ? (*weights)[i] : 1.0;
    M += w * Rs[i];
    w_sum += w;
  }
  if (!(w_sum > 0.0)) throw std::invalid_argument("MeanRotation: weights must sum to > 0");
  Mat3 R_mean = ProjectToSO3(M);  // chordal mean as the start
  for (int iter = 0; iter < 20; ++iter) {
    Vec3 step = Vec3::Zero();
    for (size_t i = 0; i < Rs.size(); ++i) step += (weights ? (*weights)[i] : 1.0) * Log(R_mean.transpose() * Rs[i]);
    step /= w_sum;
    R_mean = R_mean * Exp(step);
    if (step.norm() < 1e-15) break;
  }
  return R_mean;
}

Mat3 Rx(double a) { return Exp(Vec3(a, 0, 0)); }
Mat3 Ry(double a) { return Exp(Vec3(0, a, 0)); }
Mat3 Rz(double a) { return Exp(Vec3(0, 0, a)); }

}  // namespace bacsim::core
