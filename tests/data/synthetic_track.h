// A track made without the simulator, for the data suite: rotation R_w_m(t) = Exp(phi(t)) with
// phi a sum of sinusoids per axis (hand-held-like, 0.3-1.7 Hz), body rate from the exact
// derivative w_m = J_r(phi) dphi/dt (right Jacobian of SO(3)), each IMU's true rate R_m_i^T w_m,
// measured rate C0^-1 (w + b) + white noise (fixed seed), so that eq. (4) w = C0 w_meas - b holds. Camera frames at
// cam_rate_hz stamped on the camera clock (exposure + time_offset_s), the reference the truth perturbed by sigma per
// axis.
#pragma once

#include <cmath>
#include <random>
#include <string>

#include "bacsim/data/track.h"
#include "bacsim/core/so3.h"

namespace bacsim::data::testing {

struct SyntheticTrackOptions {
  double duration_s = 2.0;
  double imu_rate_hz = 342.0;
  double cam_rate_hz = 30.0;
  double time_offset_s = 0.0;   // [s] camera clock minus IMU clock
  double gyro_sigma = 0.005;    // [rad/s] white noise per sample
  double ref_sigma_deg = 0.05;  // [deg] per-axis reference noise
  uint32_t seed = 1;
};

inline core::Vec3 SyntheticPhi(double t, core::Vec3* phi_dot) {
  static const double kAmp[3][2] = {{0.35, 0.12}, {0.28, 0.15}, {0.22, 0.10}};
  static const double kHz[3][2] = {{0.31, 1.13}, {0.47, 1.71}, {0.23, 0.89}};
  static const double kPhase[3][2] = {{0.1, 1.3}, {2.0, 0.4}, {0.7, 2.9}};
  core::Vec3 phi = core::Vec3::Zero();
  phi_dot->setZero();
  for (int a = 0; a < 3; ++a)
    for (int h = 0; h < 2; ++h) {
      const double w = 2.0 * M_PI * kHz[a][h];
      phi(a) += kAmp[a][h] * std::sin(w * t + kPhase[a][h]);
      (*phi_dot)(a) += kAmp[a][h] * w * std::cos(w * t + kPhase[a][h]);
    }
  return phi;
}

inline Track SyntheticTrack(const SyntheticTrackOptions& o) {
  Track tr;
  std::mt19937_64 rng(o.seed);
  std::normal_distribution<double> unit(0.0, 1.0);
  const std::vector<core::Mat3> R_m_i = {core::Mat3::Identity(), core::Exp(core::Vec3(0.05, -0.03, 0.02)),
                                         core::Exp(core::Vec3(-0.04, 0.02, 0.06))};
  const int n = static_cast<int>(R_m_i.size());
  for (int i = 0; i < n; ++i) {
    tr.imu_names.push_back("imu" + std::to_string(i));
    fusion::GyroCalibration c;
    c.R_m_i = R_m_i[i];
    c.C = core::Mat3::Identity() + 0.01 * (i + 1) * core::Mat3::Identity();
    tr.calib_true.push_back(c);
  }
  const int K = static_cast<int>(std::floor(o.duration_s * o.imu_rate_hz)) + 1;
  tr.w_true.w.resize(3 * n, K);
  tr.w_meas.w.resize(3 * n, K);
  tr.f_true = Eigen::MatrixXd::Zero(3 * n, K);
  tr.bias_true.resize(3 * n, K);
  tr.C_true.assign(n, std::vector<Eigen::Matrix3d>(K));
  for (int k = 0; k < K; ++k) {
    const double t = k / o.imu_rate_hz;
    tr.t_imu_s.push_back(t);
    core::Vec3 phi_dot;
    const core::Vec3 phi = SyntheticPhi(t, &phi_dot);
    tr.R_w_m.push_back(core::Exp(phi));
    tr.p_w_m.emplace_back(0.01 * std::sin(t), 0.0, 0.6);
    const core::Vec3 w_m = core::RightJacobian(phi) * phi_dot;
    for (int i = 0; i < n; ++i) {
      const core::Vec3 w = R_m_i[i].transpose() * w_m;
      const core::Vec3 b(0.001 * (i + 1), -0.002, 0.0005 * i);
      tr.w_true.w.block<3, 1>(3 * i, k) = w;
      tr.bias_true.block<3, 1>(3 * i, k) = b;
      tr.C_true[i][k] = tr.calib_true[i].C;
      const core::Vec3 noise(unit(rng), unit(rng), unit(rng));
      tr.w_meas.w.block<3, 1>(3 * i, k) = tr.calib_true[i].C.inverse() * (w + b) + o.gyro_sigma * noise;
    }
  }
  tr.w_true.t_s = tr.w_meas.t_s = tr.t_imu_s;
  tr.time_offset_s = o.time_offset_s;
  const double t_last = tr.t_imu_s.back();
  const int j_first = std::max(0, static_cast<int>(std::ceil(o.time_offset_s * o.cam_rate_hz - 1e-9)));
  const int j_last = static_cast<int>(std::floor((t_last + o.time_offset_s) * o.cam_rate_hz + 1e-9));
  const double sigma = o.ref_sigma_deg * M_PI / 180.0;
  for (int j = j_first; j <= j_last; ++j) {
    const double stamp = j / o.cam_rate_hz;
    const double t = stamp - o.time_offset_s;
    core::Vec3 phi_dot;
    const core::Mat3 R = core::Exp(SyntheticPhi(t, &phi_dot));
    tr.t_cam_s.push_back(stamp);
    tr.t_cam_exposure_s.push_back(t);
    tr.R_w_m_cam.push_back(R);
    tr.p_w_m_cam.emplace_back(0.01 * std::sin(t), 0.0, 0.6);
    const core::Vec3 e(unit(rng), unit(rng), unit(rng));
    tr.R_w_m_ref.push_back(R * core::Exp(sigma * e));
    tr.ref_valid.push_back(true);
  }
  return tr;
}

}  // namespace bacsim::data::testing
