#include "bacsim/fusion/estimators.h"

#include <Eigen/SVD>
#include <cmath>
#include <limits>
#include <sstream>
#include <stdexcept>

namespace bacsim::fusion {
using core::Log;
using core::Mat3;
using core::Vec3;
namespace {

void CheckInputs(const std::vector<GyroCalibration>& calibs, const std::vector<Vec3>& biases, const char* who) {
  if (calibs.empty()) throw std::invalid_argument(std::string(who) + ": no IMUs given");
  if (biases.size() != calibs.size()) {
    std::ostringstream os;
    os << who << ": " << biases.size() << " biases for " << calibs.size() << " IMUs";
    throw std::invalid_argument(os.str());
  }
  for (size_t i = 0; i < calibs.size(); ++i) {
    ValidateCalibration(calibs[i], std::string(who) + ": IMU " + std::to_string(i));
    if (!biases[i].allFinite())
      throw std::invalid_argument(std::string(who) + ": bias of IMU " + std::to_string(i) + " is not finite");
  }
}

double ConditionNumber(const Mat3& B) {
  Eigen::JacobiSVD<Mat3> svd(B);
  const Vec3 s = svd.singularValues();
  return s(2) > 0.0 ? s(0) / s(2) : std::numeric_limits<double>::infinity();
}

Mat3 StackRows(const std::array<int, 3>& imu_of_axis, const std::vector<GyroCalibration>& calibs) {
  Mat3 B;
  for (int a = 0; a < 3; ++a) B.row(a) = calibs[imu_of_axis[a]].R_m_i.transpose().row(a);
  return B;
}

}  // namespace

LinearFusion MakeSingle(const std::vector<GyroCalibration>& calibs, const std::vector<Vec3>& biases, int imu) {
  CheckInputs(calibs, biases, "MakeSingle");
  const int n = static_cast<int>(calibs.size());
  if (imu < 0 || imu >= n)
    throw std::invalid_argument("MakeSingle: IMU index " + std::to_string(imu) + " not in [0, " + std::to_string(n) +
                                ")");
  LinearFusion f;
  f.name = "imu" + std::to_string(imu);
  f.M.setZero(3, 3 * n);
  f.M.block<3, 3>(0, 3 * imu) = calibs[imu].R_m_i * calibs[imu].C;
  f.c = -calibs[imu].R_m_i * biases[imu];
  return f;
}

LinearFusion MakeAve(const std::vector<GyroCalibration>& calibs, const std::vector<Vec3>& biases) {
  CheckInputs(calibs, biases, "MakeAve");
  const int n = static_cast<int>(calibs.size());
  LinearFusion f;
  f.name = "ave";
  f.M.setZero(3, 3 * n);
  for (int i = 0; i < n; ++i) {
    f.M.block<3, 3>(0, 3 * i) = calibs[i].R_m_i * calibs[i].C / n;
    f.c -= calibs[i].R_m_i * biases[i] / n;
  }
  return f;
}

Vec3 AxisError(const Mat3& R_w_m_ref, const Mat3& R_w_m_est, const Mat3& R_m_i) {
  return Log(R_m_i.transpose() * R_w_m_ref.transpose() * R_w_m_est * R_m_i);
}

Eigen::MatrixXd WindowAxisMse(const std::vector<Mat3>& R_w_m_ref, const std::vector<std::vector<Mat3>>& R_w_m_est,
                              const std::vector<GyroCalibration>& calibs, int p) {
  const size_t n = calibs.size();
  if (R_w_m_est.size() != n) {
    std::ostringstream os;
    os << "WindowAxisMse: estimates of " << R_w_m_est.size() << " IMUs for " << n << " calibrations";
    throw std::invalid_argument(os.str());
  }
  const int K = static_cast<int>(R_w_m_ref.size());
  for (size_t i = 0; i < n; ++i)
    if (static_cast<int>(R_w_m_est[i].size()) != K) {
      std::ostringstream os;
      os << "WindowAxisMse: IMU " << i << " has " << R_w_m_est[i].size() << " estimates but the "
         << "reference has " << K;
      throw std::invalid_argument(os.str());
    }
  if (p < 1 || p > K) {
    std::ostringstream os;
    os << "WindowAxisMse: window p = " << p << " must be in [1, " << K << "] (aided samples)";
    throw std::invalid_argument(os.str());
  }
  Eigen::MatrixXd mse = Eigen::MatrixXd::Zero(static_cast<Eigen::Index>(n), 3);
  for (size_t i = 0; i < n; ++i)
    for (int k = K - p; k < K; ++k)
      mse.row(static_cast<Eigen::Index>(i)) +=
          AxisError(R_w_m_ref[k], R_w_m_est[i][k], calibs[i].R_m_i).cwiseAbs2().transpose();
  return mse / p;
}

BacChoice ChooseBestAxes(const Eigen::MatrixXd& mse, const std::vector<GyroCalibration>& calibs,
                         const BacOptions& options) {
  const int n = static_cast<int>(calibs.size());
  if (n < 2) throw std::invalid_argument("ChooseBestAxes: BAC needs N >= 2 IMUs, got " + std::to_string(n));
  if (mse.rows() != n || mse.cols() != 3) {
    std::ostringstream os;
    os << "ChooseBestAxes: MSE must be " << n << " x 3, got " << mse.rows() << " x " << mse.cols();
    throw std::invalid_argument(os.str());
  }
  for (int i = 0; i < n; ++i) {
    ValidateCalibration(calibs[i], "ChooseBestAxes: IMU " + std::to_string(i));
    for (int a = 0; a < 3; ++a)
      if (!std::isfinite(mse(i, a)) || mse(i, a) < 0.0) {
        std::ostringstream os;
        os << "ChooseBestAxes: MSE of IMU " << i << " axis "
           << "xyz"[a] << " is " << mse(i, a);
        throw std::invalid_argument(os.str());
      }
  }
  if (!(options.max_condition >= 1.0)) throw std::invalid_argument("ChooseBestAxes: max_condition must be >= 1");

  BacChoice choice;
  choice.mse = mse;
  for (int a = 0; a < 3; ++a) mse.col(a).minCoeff(&choice.imu_of_axis[a]);  // eq. (18)
  choice.B = StackRows(choice.imu_of_axis, calibs);
  choice.condition = ConditionNumber(choice.B);
  if (choice.condition <= options.max_condition) return choice;

  // Fallback: the well-conditioned combination of lowest summed MSE (ties: lowest indices).
  choice.fallback = true;
  double best = std::numeric_limits<double>::infinity();
  bool found = false;
  std::array<int, 3> idx{};
  for (idx[0] = 0; idx[0] < n; ++idx[0])
    for (idx[1] = 0; idx[1] < n; ++idx[1])
      for (idx[2] = 0; idx[2] < n; ++idx[2]) {
        const double cost = mse(idx[0], 0) + mse(idx[1], 1) + mse(idx[2], 2);
        if (cost >= best) continue;
        const Mat3 B = StackRows(idx, calibs);
        const double cond = ConditionNumber(B);
        if (cond > options.max_condition) continue;
        best = cost;
        found = true;
        choice.imu_of_axis = idx;
        choice.B = B;
        choice.condition = cond;
      }
  if (!found) {
    std::ostringstream os;
    os << "ChooseBestAxes: no combination of axes has a condition number <= " << options.max_condition
       << "; the IMU mountings leave no well-conditioned composition";
    throw std::invalid_argument(os.str());
  }
  return choice;
}

LinearFusion MakeBac(const BacChoice& choice, const std::vector<GyroCalibration>& calibs,
                     const std::vector<Vec3>& biases) {
  CheckInputs(calibs, biases, "MakeBac");
  const int n = static_cast<int>(calibs.size());
  if (n < 2) throw std::invalid_argument("MakeBac: BAC needs N >= 2 IMUs, got " + std::to_string(n));
  Eigen::Matrix<double, 3, Eigen::Dynamic> G = Eigen::MatrixXd::Zero(3, 3 * n);
  Vec3 g0;
  for (int a = 0; a < 3; ++a) {
    const int i = choice.imu_of_axis[a];
    if (i < 0 || i >= n) throw std::invalid_argument("MakeBac: chosen IMU " + std::to_string(i) + " out of range");
    G.block<1, 3>(a, 3 * i) = calibs[i].C.row(a);  // alpha-th component of C_i w~_i
    g0(a) = -biases[i](a);
  }
  const Mat3 B = StackRows(choice.imu_of_axis, calibs);
  const Mat3 B_inv = B.inverse();  // eq. (24)
  LinearFusion f;
  f.name = "bac";
  f.M = B_inv * G;
  f.c = B_inv * g0;
  return f;
}

}  // namespace bacsim::fusion
