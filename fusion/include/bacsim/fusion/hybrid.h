// Hybrid estimators between AVE (eq. 12) and BAC (eq. 24), built from the evidence of BAC's own
// window (eq. 18). Both are weighted least squares over all 3N IMU axes: axis alpha of IMU i
// measures the Master rate through the alpha-th row r_ia of R_i_m (eq. 22),
//   y_ia = (C_i w~_i - b_i)_alpha = r_ia . w_M + error,
// and with weights W = diag(w_ia) >= 0
//   w_M = (H^T W H)^-1 H^T W y,   H = [R_1_m; ...; R_N_m]  (3N x 3),
// an affine map of the stacked rates like every other estimator (estimators.h). Equal weights
// give AVE exactly (H^T H = N I); weight on BAC's three axes only gives BAC exactly (the 3 x 3
// system of eq. 23). docs/extending.md derives both hybrids:
//  - mse_weighted: w_ia = 1 / MSE_ia, the inverse-variance (soft) form of BAC's choice;
//  - pruned_ave: the average of the axes that are not significantly worse than BAC's choice for
//    that axis, judged against the reference's own noise (its per-frame covariance).
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "bacsim/fusion/estimators.h"

namespace bacsim::fusion {

// The weighted least squares above; weights is N x 3 (row IMU, column axis). Throws when a weight
// is negative or not finite, the shapes differ, or H^T W H is singular (its condition number
// exceeds 1e12, e.g. an axis direction with no weight).
LinearFusion MakeWeightedAxes(const Eigen::MatrixXd& weights, const std::vector<GyroCalibration>& calibs,
                              const std::vector<core::Vec3>& biases, const std::string& name);

// mse_weighted: w_ia = 1 / max(MSE_ia, floor_rad2).
LinearFusion MakeMseWeighted(const Eigen::MatrixXd& mse, const std::vector<GyroCalibration>& calibs,
                             const std::vector<core::Vec3>& biases, double floor_rad2 = 1e-14);

// The standard error of a window MSE that only the reference's noise makes: with the per-frame
// rotation covariance Sigma_k (right perturbation of R_w_m, Master frame) the error of IMU i's
// axis alpha has variance s_ia,k = (R_i_m Sigma_k R_m_i)_alpha,alpha, its square has variance
// 2 s^2, so SE_ia = sqrt(2 sum_k s_ia,k^2) / p over the window's p frames. N x 3; throws when
// cov_window is empty or a covariance is not finite.
Eigen::MatrixXd WindowMseNoiseSe(const std::vector<core::Mat3>& cov_window, const std::vector<GyroCalibration>& calibs);

// pruned_ave's axes: 1 where IMU i's axis alpha is kept, 0 where
//   MSE_ia - MSE_(b alpha) > z sqrt(SE_ia^2 + SE_(b alpha)^2),  b = choice.imu_of_axis[alpha]
// (significantly worse than BAC's axis). BAC's axis is always kept.
Eigen::MatrixXd PrunedAxes(const Eigen::MatrixXd& mse, const Eigen::MatrixXd& noise_se, const BacChoice& choice,
                           double z);

struct HybridOptions {
  double z = 1.96;                // pruned_ave's threshold, in standard errors
  double mse_floor_rad2 = 1e-14;  // mse_weighted's smallest MSE
};

LinearFusion MakePrunedAve(const Eigen::MatrixXd& mse, const Eigen::MatrixXd& noise_se, const BacChoice& choice,
                           const std::vector<GyroCalibration>& calibs, const std::vector<core::Vec3>& biases,
                           double z = HybridOptions{}.z);

}  // namespace bacsim::fusion
