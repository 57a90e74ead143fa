// The normalised estimation error squared (NEES) of one IMU's stage-A calibration against the
// calibration its track supports: d^T Cov^-1 d with d = (C - C_target in stage A's lower-triangular
// order C00, C10, C11, C20, C21, C22; Log(R_m_i,target^T R_m_i,est)). Its mean over independent
// solves is the dof (3 for R_m_i, 6 for C, 9 joint) when the stated covariance is right.
#pragma once

#include "bacsim/fusion/calibration.h"

namespace bacsim::fusion {

struct StageANees {
  double R_m_i = 0.0;              // against CovR() (3 dof)
  double C = 0.0;                  // against CovC() (6 dof)
  double joint = 0.0;              // against cov (9 dof)
  double R_m_i_information = 0.0;  // R_m_i against the information's block (cov_information)
  // d / sqrt(diag(cov)): each parameter's error over its stated sigma. Its mean over solves is 0
  // for an unbiased estimate (a mean of m adds about m^2 to the NEES).
  Eigen::Matrix<double, 9, 1> z = Eigen::Matrix<double, 9, 1>::Zero();
};

StageANees NeesOf(const StageAImu& estimate, const CalibrationTarget& target);

}  // namespace bacsim::fusion
