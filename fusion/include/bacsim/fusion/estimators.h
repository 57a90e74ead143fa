// Rate estimators of the fusion core: each turns the N IMUs' measured rates into one Master-frame
// rate. With calibration fixed and biases frozen (the open loop of section IV-D) every estimator is
// an affine map of the stacked measured rates,
//   w_M = M * [w~_1; ...; w~_N] + c,
// so a single IMU (eq. 11), AVE (eq. 12) and BAC (eqs. 16-24) share one fast evaluation.
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "bacsim/fusion/gyro_model.h"

namespace bacsim::fusion {

struct LinearFusion {
  std::string name;
  Eigen::Matrix<double, 3, Eigen::Dynamic> M;  // [-] 3 x 3N
  core::Vec3 c = core::Vec3::Zero();           // [rad/s]
  core::Vec3 Apply(const Eigen::Ref<const Eigen::VectorXd>& w_stack) const { return M * w_stack + c; }
};

// Single IMU i: w_M = R_m_i (C_i w~_i - b_i), eq. (11).
LinearFusion MakeSingle(const std::vector<GyroCalibration>& calibs, const std::vector<core::Vec3>& biases, int imu);
// AVE, eq. (12) with the C_i correction: the mean of all IMUs' corrected rates in the Master frame.
LinearFusion MakeAve(const std::vector<GyroCalibration>& calibs, const std::vector<core::Vec3>& biases);

// Per-axis orientation error of IMU i in its own frame, eq. (16):
//   e_i = Log( R_i_m R_m_w^ref R_w_m^i R_m_i ).
core::Vec3 AxisError(const core::Mat3& R_w_m_ref, const core::Mat3& R_w_m_est, const core::Mat3& R_m_i);

// Mean squared per-axis error of each IMU over the last p samples of the window, eq. (18):
// row i, column alpha = mean_k e_i^alpha(t_k)^2 for k in [K-p, K). R_w_m_est[i] holds IMU i's
// estimated Master orientations at the same times as R_w_m_ref. Throws when p < 1 or p exceeds the
// window, or the sequences differ in length.
Eigen::MatrixXd WindowAxisMse(const std::vector<core::Mat3>& R_w_m_ref,
                              const std::vector<std::vector<core::Mat3>>& R_w_m_est,
                              const std::vector<GyroCalibration>& calibs, int p);

struct BacOptions {
  double max_condition = 5.0;  // [-] largest allowed condition number of the stacked rows, eq. (24)
};

// The axes BAC composes: imu_of_axis[alpha] is the IMU whose axis alpha is used.
struct BacChoice {
  std::array<int, 3> imu_of_axis{{0, 0, 0}};
  core::Mat3 B = core::Mat3::Identity();  // stacked rows r^alpha of R_i_m of the chosen IMUs, eq. (23)
  double condition = 1.0;                 // [-] 2-norm condition number of B
  bool fallback = false;                  // true when the per-axis argmin (eq. 18) was ill-conditioned
  Eigen::MatrixXd mse;                    // N x 3 per-axis MSE the choice was made on
};

// BAC's choice, eqs. (18)-(19): per axis the IMU of lowest MSE. When that composition's condition
// number exceeds options.max_condition, the well-conditioned combination with the lowest summed
// MSE is taken instead (fallback = true). Throws when N < 2, mse is not N x 3 with N matching the
// calibrations, an MSE is negative or non-finite, or no combination is well conditioned.
BacChoice ChooseBestAxes(const Eigen::MatrixXd& mse, const std::vector<GyroCalibration>& calibs,
                         const BacOptions& options = {});

// The composed estimator, eq. (24): w_M = B^-1 [ (C_i w~_i - b_i)^x ; (..)^y ; (..)^z ].
LinearFusion MakeBac(const BacChoice& choice, const std::vector<GyroCalibration>& calibs,
                     const std::vector<core::Vec3>& biases);

}  // namespace bacsim::fusion
