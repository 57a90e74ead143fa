#include "bacsim/fusion/hybrid.h"

#include <Eigen/LU>
#include <Eigen/SVD>
#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::fusion {
using core::Mat3;
using core::Vec3;
namespace {

void CheckShape(const Eigen::MatrixXd& m, size_t n, const char* who, const char* what) {
  if (m.rows() != static_cast<Eigen::Index>(n) || m.cols() != 3) {
    std::ostringstream os;
    os << who << ": " << what << " must be " << n << " x 3, got " << m.rows() << " x " << m.cols();
    throw std::invalid_argument(os.str());
  }
}

}  // namespace

LinearFusion MakeWeightedAxes(const Eigen::MatrixXd& weights, const std::vector<GyroCalibration>& calibs,
                              const std::vector<Vec3>& biases, const std::string& name) {
  const int n = static_cast<int>(calibs.size());
  if (n < 1 || static_cast<int>(biases.size()) != n)
    throw std::invalid_argument("MakeWeightedAxes: " + std::to_string(biases.size()) + " biases for " +
                                std::to_string(n) + " IMUs");
  CheckShape(weights, calibs.size(), "MakeWeightedAxes", "weights");
  Mat3 HtWH = Mat3::Zero();
  Eigen::Matrix<double, 3, Eigen::Dynamic> HtWG = Eigen::MatrixXd::Zero(3, 3 * n);
  Vec3 HtWg0 = Vec3::Zero();
  for (int i = 0; i < n; ++i) {
    ValidateCalibration(calibs[i], "MakeWeightedAxes: IMU " + std::to_string(i));
    const Mat3 R_i_m = calibs[i].R_m_i.transpose();
    for (int a = 0; a < 3; ++a) {
      const double w = weights(i, a);
      if (!std::isfinite(w) || w < 0.0) {
        std::ostringstream os;
        os << "MakeWeightedAxes: weight of IMU " << i << " axis "
           << "xyz"[a] << " is " << w;
        throw std::invalid_argument(os.str());
      }
      if (w == 0.0) continue;
      const Vec3 r = R_i_m.row(a).transpose();  // eq. (22)
      HtWH += w * r * r.transpose();
      HtWG.block<3, 3>(0, 3 * i) += w * r * calibs[i].C.row(a);  // y_ia = C_i.row(a) w~_i - b_ia
      HtWg0 -= w * r * biases[i](a);
    }
  }
  Eigen::JacobiSVD<Mat3> svd(HtWH);
  const Vec3 s = svd.singularValues();
  if (!(s(2) > 0.0) || s(0) / s(2) > 1e12)
    throw std::invalid_argument("MakeWeightedAxes: the weighted axes do not span three directions");
  const Mat3 inv = HtWH.inverse();
  LinearFusion f;
  f.name = name;
  f.M = inv * HtWG;
  f.c = inv * HtWg0;
  return f;
}

LinearFusion MakeMseWeighted(const Eigen::MatrixXd& mse, const std::vector<GyroCalibration>& calibs,
                             const std::vector<Vec3>& biases, double floor_rad2) {
  CheckShape(mse, calibs.size(), "MakeMseWeighted", "MSE");
  if (!(floor_rad2 > 0.0)) throw std::invalid_argument("MakeMseWeighted: the MSE floor must be > 0");
  Eigen::MatrixXd w(mse.rows(), 3);
  for (Eigen::Index i = 0; i < mse.rows(); ++i)
    for (int a = 0; a < 3; ++a) {
      if (!std::isfinite(mse(i, a)) || mse(i, a) < 0.0) {
        std::ostringstream os;
        os << "MakeMseWeighted: MSE of IMU " << i << " axis "
           << "xyz"[a] << " is " << mse(i, a);
        throw std::invalid_argument(os.str());
      }
      w(i, a) = 1.0 / std::max(mse(i, a), floor_rad2);
    }
  return MakeWeightedAxes(w, calibs, biases, "mse_weighted");
}

Eigen::MatrixXd WindowMseNoiseSe(const std::vector<Mat3>& cov_window, const std::vector<GyroCalibration>& calibs) {
  if (cov_window.empty()) throw std::invalid_argument("WindowMseNoiseSe: no reference covariance in the window");
  const int n = static_cast<int>(calibs.size());
  Eigen::MatrixXd sum4 = Eigen::MatrixXd::Zero(n, 3);
  for (size_t k = 0; k < cov_window.size(); ++k) {
    if (!cov_window[k].allFinite())
      throw std::invalid_argument("WindowMseNoiseSe: reference covariance " + std::to_string(k) + " is not finite");
    for (int i = 0; i < n; ++i) {
      const Mat3 S = calibs[i].R_m_i.transpose() * cov_window[k] * calibs[i].R_m_i;
      for (int a = 0; a < 3; ++a) sum4(i, a) += S(a, a) * S(a, a);
    }
  }
  return (2.0 * sum4).cwiseSqrt() / static_cast<double>(cov_window.size());
}

Eigen::MatrixXd PrunedAxes(const Eigen::MatrixXd& mse, const Eigen::MatrixXd& noise_se, const BacChoice& choice,
                           double z) {
  const size_t n = static_cast<size_t>(mse.rows());
  CheckShape(mse, n, "PrunedAxes", "MSE");
  CheckShape(noise_se, n, "PrunedAxes", "noise SE");
  if (!(z >= 0.0)) throw std::invalid_argument("PrunedAxes: z must be >= 0");
  Eigen::MatrixXd keep = Eigen::MatrixXd::Ones(static_cast<Eigen::Index>(n), 3);
  for (int a = 0; a < 3; ++a) {
    const int b = choice.imu_of_axis[a];
    if (b < 0 || b >= static_cast<int>(n)) throw std::invalid_argument("PrunedAxes: BAC's IMU out of range");
    for (Eigen::Index i = 0; i < static_cast<Eigen::Index>(n); ++i) {
      const double se = std::sqrt(noise_se(i, a) * noise_se(i, a) + noise_se(b, a) * noise_se(b, a));
      if (i != b && mse(i, a) - mse(b, a) > z * se) keep(i, a) = 0.0;
    }
  }
  return keep;
}

LinearFusion MakePrunedAve(const Eigen::MatrixXd& mse, const Eigen::MatrixXd& noise_se, const BacChoice& choice,
                           const std::vector<GyroCalibration>& calibs, const std::vector<Vec3>& biases, double z) {
  CheckShape(mse, calibs.size(), "MakePrunedAve", "MSE");
  return MakeWeightedAxes(PrunedAxes(mse, noise_se, choice, z), calibs, biases, "pruned_ave");
}

}  // namespace bacsim::fusion
