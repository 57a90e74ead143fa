#include "bacsim/fusion/gyro_model.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::fusion {
using core::Mat3;

void ValidateCalibration(const GyroCalibration& calib, const std::string& who) {
  const Mat3& C = calib.C;
  if (!C.allFinite()) throw std::invalid_argument(who + ": C has a non-finite element");
  for (int r = 0; r < 3; ++r)
    for (int c = r + 1; c < 3; ++c)
      if (C(r, c) != 0.0) {
        std::ostringstream os;
        os << who << ": C must be lower triangular, but C(" << r << "," << c << ") = " << C(r, c);
        throw std::invalid_argument(os.str());
      }
  const double det = C.determinant();
  if (std::abs(det) < 1e-6) {
    std::ostringstream os;
    os << who << ": C is singular (det = " << det << ")";
    throw std::invalid_argument(os.str());
  }
  const Mat3& R = calib.R_m_i;
  if (!R.allFinite() || (R.transpose() * R - Mat3::Identity()).norm() > 1e-6 || std::abs(R.determinant() - 1.0) > 1e-6)
    throw std::invalid_argument(who + ": R_m_i is not a rotation matrix");
}

double GammaFromTau(double tau_s, double dt_s) {
  if (!(dt_s > 0.0)) throw std::invalid_argument("GammaFromTau: dt must be > 0 s");
  if (!(tau_s > 0.0)) throw std::invalid_argument("GammaFromTau: tau must be > 0 s");
  if (std::isinf(tau_s)) return 0.0;
  return -std::expm1(-dt_s / tau_s);
}

}  // namespace bacsim::fusion
