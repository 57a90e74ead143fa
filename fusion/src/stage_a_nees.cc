#include "bacsim/fusion/stage_a_nees.h"

#include <Eigen/Cholesky>

namespace bacsim::fusion {

StageANees NeesOf(const StageAImu& m, const CalibrationTarget& target) {
  Eigen::Matrix<double, 9, 1> d;
  const core::Mat3 dC = m.calib.C - target.calib.C;
  d << dC(0, 0), dC(1, 0), dC(1, 1), dC(2, 0), dC(2, 1), dC(2, 2),
      core::Log(target.calib.R_m_i.transpose() * m.calib.R_m_i);
  const core::Vec3 dR = d.tail<3>();
  const Eigen::Matrix<double, 6, 1> dc = d.head<6>();
  StageANees n;
  n.R_m_i = dR.dot(m.CovR().ldlt().solve(dR));
  n.C = dc.dot(m.CovC().ldlt().solve(dc));
  n.joint = d.dot(m.cov.ldlt().solve(d));
  const core::Mat3 info_R = m.cov_information.bottomRightCorner<3, 3>();
  n.R_m_i_information = dR.dot(info_R.ldlt().solve(dR));
  n.z = d.cwiseQuotient(m.cov.diagonal().cwiseSqrt());
  return n;
}

}  // namespace bacsim::fusion
