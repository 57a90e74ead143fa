// Gyroscope model of the paper, eqs. (3)-(6): w_I = C * w_meas - b - n_g, with a lower-triangular
// scale-misalignment matrix C and a first-order Gauss-Markov bias b(k+1) - b(k) = -gamma b(k) + n_b.
#pragma once

#include <string>
#include <vector>

#include "bacsim/core/so3.h"

namespace bacsim::fusion {

// Calibration of one IMU as the fusion core uses it.
struct GyroCalibration {
  core::Mat3 C = core::Mat3::Identity();      // [-] lower-triangular scale + misalignment, eq. (3)
  core::Mat3 R_m_i = core::Mat3::Identity();  // rotation IMU -> Master (camera) frame, eq. (11)
};

// Throws std::invalid_argument naming `who` when C is not lower triangular, is singular or not
// finite, or R_m_i is not a rotation.
void ValidateCalibration(const GyroCalibration& calib, const std::string& who);

// Corrected rate in the IMU frame, eq. (4) without the noise term: C * w_meas - b. [rad/s]
inline core::Vec3 CorrectRate(const core::Mat3& C, const core::Vec3& w_meas, const core::Vec3& b) {
  return C * w_meas - b;
}

// Bias process of eq. (5): b(k+1) = b(k) - gamma * b(k) + n_b.
inline core::Vec3 PropagateBias(const core::Vec3& b, double gamma, const core::Vec3& n_b) {
  return b - gamma * b + n_b;
}

// gamma of eq. (5) for a correlation time tau and a step dt, exact discretisation of eq. (2):
// 1 - exp(-dt/tau); gamma = 0 is a pure random walk (tau = infinity).
double GammaFromTau(double tau_s, double dt_s);

}  // namespace bacsim::fusion
