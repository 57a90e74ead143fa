#include "bacsim/fusion/integration.h"

#include <cmath>
#include <sstream>
#include <stdexcept>

namespace bacsim::fusion {
using core::Mat3;
using core::Vec3;

const char* ToString(RateHold hold) {
  switch (hold) {
    case RateHold::kLinear:
      return "linear";
    case RateHold::kZeroOrder:
      return "zero_order";
  }
  return "?";
}

void ValidateTimes(const std::vector<double>& t_s, const std::string& who) {
  for (size_t k = 0; k < t_s.size(); ++k) {
    if (!std::isfinite(t_s[k])) {
      std::ostringstream os;
      os << who << ": timestamp " << k << " is not finite";
      throw std::invalid_argument(os.str());
    }
    if (k > 0 && !(t_s[k] > t_s[k - 1])) {
      std::ostringstream os;
      os.precision(12);
      os << who << ": timestamps must increase strictly, but t[" << k << "] = " << t_s[k] << " s after t[" << k - 1
         << "] = " << t_s[k - 1] << " s";
      throw std::invalid_argument(os.str());
    }
  }
}

void ValidateSeries(const MultiImuSeries& s, const std::string& who) {
  if (s.w.rows() == 0 || s.w.rows() % 3 != 0) {
    std::ostringstream os;
    os << who << ": rate rows must be 3 per IMU, got " << s.w.rows();
    throw std::invalid_argument(os.str());
  }
  if (static_cast<size_t>(s.w.cols()) != s.t_s.size()) {
    std::ostringstream os;
    os << who << ": " << s.w.cols() << " rate samples but " << s.t_s.size() << " timestamps";
    throw std::invalid_argument(os.str());
  }
  ValidateTimes(s.t_s, who);
  for (Eigen::Index k = 0; k < s.w.cols(); ++k)
    for (Eigen::Index r = 0; r < s.w.rows(); ++r)
      if (!std::isfinite(s.w(r, k))) {
        std::ostringstream os;
        os << who << ": rate of IMU " << r / 3 << " axis "
           << "xyz"[r % 3] << " at sample " << k << " is not finite";
        throw std::invalid_argument(os.str());
      }
}

std::vector<Mat3> Integrate(const Mat3& R_0, const std::vector<double>& t_s, const std::vector<Vec3>& w) {
  if (w.size() != t_s.size()) {
    std::ostringstream os;
    os << "Integrate: " << w.size() << " rates for " << t_s.size() << " timestamps";
    throw std::invalid_argument(os.str());
  }
  ValidateTimes(t_s, "Integrate");
  std::vector<Mat3> R(t_s.size());
  if (t_s.empty()) return R;
  R[0] = R_0;
  for (size_t k = 0; k + 1 < t_s.size(); ++k) {
    if (!w[k].allFinite()) {
      std::ostringstream os;
      os << "Integrate: rate at sample " << k << " is not finite";
      throw std::invalid_argument(os.str());
    }
    R[k + 1] = IntegrateStep(R[k], w[k], t_s[k + 1] - t_s[k]);
  }
  return R;
}

}  // namespace bacsim::fusion
