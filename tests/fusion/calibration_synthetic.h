// Synthetic multi-IMU data with known truth for the calibration tests and benchmark, made
// without MuJoCo: R_w_m(t) = Exp(phi(t)) with phi a sum of sinusoids per axis (exact body rate
// J_r(phi) phi_dot), a known C_i, R_m_i and bias per IMU, white rate noise and a bias random walk
// from fixed seed streams per (seed, IMU, term), references at 30 fps with optional noise.
#pragma once

#include <cmath>
#include <cstdint>
#include <random>
#include <vector>

#include "bacsim/fusion/calibration.h"

namespace bacsim::fusion::synthetic {

constexpr double kDeg = M_PI / 180.0;

// R_w_m(t) = Exp(phi(t)) with phi a sum of sinusoids per axis; body rate J_r(phi) phi_dot.
struct Motion {
  double scale = 1.0;        // [-] amplitude factor
  bool single_axis = false;  // rotate about the Master x axis only (degenerate case)
  core::Vec3 Phi(double t, core::Vec3* phi_dot) const {
    static const double A[3][2] = {{0.6, 0.25}, {0.5, 0.2}, {0.7, 0.3}};
    static const double F[3][2] = {{0.31, 1.13}, {0.43, 0.87}, {0.23, 1.37}};
    static const double P[3][2] = {{0.3, 0.0}, {1.0, 2.0}, {2.0, 0.5}};
    core::Vec3 phi, dphi;
    for (int a = 0; a < 3; ++a) {
      phi(a) = dphi(a) = 0.0;
      for (int h = 0; h < 2; ++h) {
        const double w = 2.0 * M_PI * F[a][h];
        phi(a) += scale * A[a][h] * std::sin(w * t + P[a][h]);
        dphi(a) += scale * A[a][h] * w * std::cos(w * t + P[a][h]);
      }
    }
    if (single_axis) {
      phi.tail<2>().setZero();
      dphi.tail<2>().setZero();
    }
    *phi_dot = dphi;
    return phi;
  }
  core::Mat3 R(double t) const {
    core::Vec3 d;
    return core::Exp(Phi(t, &d));
  }
  core::Vec3 RateM(double t) const {
    core::Vec3 d;
    const core::Vec3 phi = Phi(t, &d);
    return core::RightJacobian(phi) * d;
  }
};

struct ImuTruth {
  GyroCalibration calib;
  core::Vec3 b0 = core::Vec3::Zero();  // [rad/s] bias at t = 0
};

struct Scenario {
  double duration_s = 60.0;
  double imu_rate_hz = 342.0;
  double cam_rate_hz = 30.0;
  double cam_offset_s = 0.0113;        // [s] first reference time
  double ref_sigma_rad = 0.0;          // [rad] applied reference noise per axis
  double ref_stated_sigma_rad = 1e-6;  // [rad] covariance given to the solver
  // [-] reference errors as an AR(1) across frames with this coefficient (stationary sigma
  // ref_sigma_rad): errors correlated in time, as rendered frames of a slow motion have; 0 = iid
  double ref_ar1_rho = 0.0;
  ImuNoiseDensities noise;
  bool zero_order_samples = false;  // samples are the mean rate over [t_k, t_k+1)
  Motion motion;
  std::vector<ImuTruth> imus;
  uint64_t seed = 1;
};

struct Data {
  MultiImuSeries series;
  std::vector<OrientationReference> refs;
  std::vector<std::vector<core::Vec3>> bias;  // truth per IMU per sample
  std::vector<core::Mat3> R_true_ref;         // truth at the reference times
};

inline core::Mat3 TruthC(int i) {
  const double s = 1.0 + 0.5 * i;
  core::Mat3 C;
  C << 1.0 + 0.012 * s, 0, 0, 0.004 * s, 1.0 - 0.015 * s, 0, -0.006 * s, 0.003 * s, 1.0 + 0.02 / s;
  return C;
}

inline std::vector<ImuTruth> ThreeImus() {
  std::vector<ImuTruth> v(3);
  v[0].calib.R_m_i = core::Exp(core::Vec3(0.1, -0.2, 0.3));
  v[1].calib.R_m_i = core::Rz(M_PI / 2) * core::Exp(core::Vec3(-0.05, 0.02, 0.01));
  v[2].calib.R_m_i = core::Rx(M_PI) * core::Ry(0.3);
  const core::Vec3 b[3] = {core::Vec3(0.01, -0.02, 0.005), core::Vec3(-0.004, 0.008, 0.012),
                           core::Vec3(0.0, 0.015, -0.01)};
  for (int i = 0; i < 3; ++i) {
    v[i].calib.C = TruthC(i);
    v[i].b0 = b[i];
  }
  return v;
}

inline Data Generate(const Scenario& sc) {
  Data d;
  const int N = static_cast<int>(sc.imus.size());
  const int K = static_cast<int>(std::floor(sc.duration_s * sc.imu_rate_hz)) + 1;
  const double dt = 1.0 / sc.imu_rate_hz;
  d.series.t_s.resize(K);
  d.series.w.resize(3 * N, K);
  for (int k = 0; k < K; ++k) d.series.t_s[k] = k * dt;
  std::vector<core::Vec3> w_m(K);
  for (int k = 0; k < K; ++k) {
    const double t = d.series.t_s[k];
    w_m[k] =
        sc.zero_order_samples ? core::Log(sc.motion.R(t).transpose() * sc.motion.R(t + dt)) / dt : sc.motion.RateM(t);
  }
  d.bias.resize(N);
  for (int i = 0; i < N; ++i) {
    // Seed streams per (seed, IMU, term).
    std::mt19937_64 rng_white(sc.seed * 1000003ULL + 17ULL * i + 1);
    std::mt19937_64 rng_bias(sc.seed * 1000003ULL + 17ULL * i + 2);
    std::normal_distribution<double> nd(0.0, 1.0);
    const double sw = sc.noise.noise_density * std::sqrt(sc.imu_rate_hz);
    const double sb = sc.noise.bias_random_walk * std::sqrt(dt);
    const core::Mat3 C_inv = sc.imus[i].calib.C.inverse();
    core::Vec3 b = sc.imus[i].b0;
    for (int k = 0; k < K; ++k) {
      d.bias[i].push_back(b);
      const core::Vec3 n(nd(rng_white), nd(rng_white), nd(rng_white));
      const core::Vec3 w_i = sc.imus[i].calib.R_m_i.transpose() * w_m[k];
      d.series.w.block<3, 1>(3 * i, k) = C_inv * (w_i + b + sw * n);  // eq. (4) inverted
      b += sb * core::Vec3(nd(rng_bias), nd(rng_bias), nd(rng_bias));
    }
  }
  std::mt19937_64 rng_ref(sc.seed * 1000003ULL + 999ULL);
  std::normal_distribution<double> nd(0.0, 1.0);
  core::Vec3 delta = core::Vec3::Zero();
  bool first = true;
  for (double t = sc.cam_offset_s; t <= d.series.t_s.back(); t += 1.0 / sc.cam_rate_hz) {
    OrientationReference r;
    r.t_s = t;
    const core::Mat3 R = sc.motion.R(t);
    d.R_true_ref.push_back(R);
    const core::Vec3 n(nd(rng_ref), nd(rng_ref), nd(rng_ref));
    delta = first ? n : (sc.ref_ar1_rho * delta + std::sqrt(1.0 - sc.ref_ar1_rho * sc.ref_ar1_rho) * n).eval();
    first = false;
    r.R_w_m = R * core::Exp(sc.ref_sigma_rad * delta);
    const double s = std::max(sc.ref_stated_sigma_rad, sc.ref_sigma_rad);
    r.cov = core::Mat3::Identity() * s * s;
    d.refs.push_back(r);
  }
  return d;
}

}  // namespace bacsim::fusion::synthetic
