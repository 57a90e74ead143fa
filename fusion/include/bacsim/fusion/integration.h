// Orientation integration of the paper, eqs. (9)-(11), under Assumption 1 (rates piecewise
// constant on [t_k, t_(k+1)]): R(k+1) = R(k) * Exp(w(k) * dt_k).
#pragma once

#include <Eigen/Core>
#include <array>
#include <string>
#include <vector>

#include "bacsim/core/so3.h"

namespace bacsim::fusion {

// How a rate sample stands for the rate between samples.
enum class RateHold {
  kLinear,     // instantaneous samples (MEMS gyros, MuJoCo's gyro sensor): linear between samples,
               // each step integrated with the rate at its midpoint (second order)
  kZeroOrder,  // sample k held over [t_k, t_k+1), Assumption 1 of the paper (eq. 9); integrating
               // instantaneous samples this way lags by half a sample
};
inline constexpr std::array<RateHold, 2> kRateHolds = {RateHold::kLinear, RateHold::kZeroOrder};
// The name scenario files, the command line and the outputs use: "linear", "zero_order".
const char* ToString(RateHold hold);

// Synchronised rate samples of N IMUs: column k of w holds [w_1; ...; w_N] at t_s[k].
struct MultiImuSeries {
  std::vector<double> t_s;  // [s] strictly increasing sample times
  Eigen::MatrixXd w;        // [rad/s] 3N x K measured rates, each IMU in its own frame
  int NumImus() const { return static_cast<int>(w.rows() / 3); }
  int NumSamples() const { return static_cast<int>(t_s.size()); }
  core::Vec3 Rate(int imu, int k) const { return w.block<3, 1>(3 * imu, k); }
};

// Throws std::invalid_argument naming `who` and the first bad sample: non-finite times or rates,
// times not strictly increasing, a row count not a multiple of 3, or a column count != times.
void ValidateSeries(const MultiImuSeries& series, const std::string& who);
void ValidateTimes(const std::vector<double>& t_s, const std::string& who);

// One step of eq. (9).
inline core::Mat3 IntegrateStep(const core::Mat3& R, const core::Vec3& w, double dt_s) {
  return R * core::Exp(w * dt_s);
}

// Orientations at every t_s[k] from R_0 at t_s[0], rates w[k] held over [t_k, t_(k+1)].
// Uneven dt allowed; w must have one rate per time (the last one is not used).
std::vector<core::Mat3> Integrate(const core::Mat3& R_0, const std::vector<double>& t_s,
                                  const std::vector<core::Vec3>& w);

}  // namespace bacsim::fusion
