// Motion of the hand-held rig over the tag screen, as smooth analytic functions of time.
//
// Orientation R_w_m(t) = R_w_rest * Exp(s(u(t))): u(t) in R^3 is a sum of windowed sinusoids
// (rotation vector in the rest camera frame) and s(u) = u * L tanh(|u|/L) / |u| a soft limit that
// keeps the geodesic angle to the rest pose below L = max_tilt_deg (so the screen stays in view).
// Position p_w_m(t) = p_w_rest + R_w_rest l e_z - R_w_m(t) l e_z + a sum of sinusoids: the rig
// turns about the pivot point l = pivot_m ahead of the camera on its rest optical axis (a hand
// keeping the screen in view), plus a small translation.
// Rest pose: camera at ScreenParams::distance_m above the screen centre looking down on it, image
// right = +x and image up = +y of {W}: R_w_rest = diag(1, -1, -1), p_w_rest = (0, 0, distance_m).
// The body rate is exact: w_m = J_r(phi) * Ds(u) * du/dt (Sola 143), phi = s(u).
#pragma once

#include <Eigen/Core>
#include <cstdint>
#include <vector>

#include "bacsim/sim/params.h"

namespace bacsim::sim {

// amplitude * window(t) * sin(2 pi freq_hz t + phase_rad), window = 1 on [t_begin_s, t_end_s] with
// sin^2 ramps of ramp_s inside both ends (ramp_s = 0 and infinite bounds: always on).
struct MotionTerm {
  Eigen::Vector3d amplitude = Eigen::Vector3d::Zero();  // [rad] or [m], along a fixed direction
  double freq_hz = 0.0;                                 // [Hz]
  double phase_rad = 0.0;                               // [rad]
  double t_begin_s = -1e300;                            // [s]
  double t_end_s = 1e300;                               // [s]
  double ramp_s = 0.0;                                  // [s]
};

class Motion {
 public:
  Motion(const Eigen::Matrix3d& R_w_rest, const Eigen::Vector3d& p_w_rest, double max_angle_rad,
         std::vector<MotionTerm> rotation_terms, std::vector<MotionTerm> translation_terms, double pivot_m = 0.0);

  Eigen::Matrix3d R_w_m(double t_s) const;
  Eigen::Vector3d p_w_m(double t_s) const;
  Eigen::Vector3d RateM(double t_s) const;          // [rad/s] body rate, {M}
  Eigen::Vector3d AngularAccelM(double t_s) const;  // [rad/s^2] d/dt RateM (central difference)
  Eigen::Vector3d VelocityW(double t_s) const;      // [m/s] of the {M} origin, {W}
  Eigen::Vector3d AccelerationW(double t_s) const;  // [m/s^2] of the {M} origin, {W}
  // The same from the orientation, body rate and angular acceleration at t_s (no re-evaluation).
  Eigen::Vector3d AccelerationW(double t_s, const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& w_m,
                                const Eigen::Vector3d& alpha_m) const;
  double pivot_m() const { return pivot_m_; }
  // [m/s^2] specific force a - g at a point r_m of the rig, in {M}, with g = (0, 0, -9.81) in {W}.
  Eigen::Vector3d SpecificForceM(double t_s, const Eigen::Vector3d& r_m) const;
  // Orientation, position and body rate in one pass over the terms (what the driver needs at
  // every step end).
  void PoseAndRate(double t_s, Eigen::Matrix3d* R_w_m, Eigen::Vector3d* p_w_m, Eigen::Vector3d* w_m) const;

  const Eigen::Matrix3d& R_w_rest() const { return R_w_rest_; }
  const Eigen::Vector3d& p_w_rest() const { return p_w_rest_; }
  double max_angle_rad() const { return max_angle_rad_; }
  const std::vector<MotionTerm>& rotation_terms() const { return rotation_terms_; }

  // Multiplies every rotation amplitude by `factor` (used to hit an RMS rate).
  void ScaleRotation(double factor);

 private:
  Eigen::Vector3d Phi(double t_s, Eigen::Vector3d* phi_dot) const;

  Eigen::Matrix3d R_w_rest_;
  Eigen::Vector3d p_w_rest_;
  double max_angle_rad_;
  std::vector<MotionTerm> rotation_terms_;
  std::vector<MotionTerm> translation_terms_;
  double pivot_m_;
};

inline constexpr double kGravity = 9.81;  // [m/s^2] along -z of {W}

// [m/s^2] specific force at r_m (in {M}) of a rigid body with orientation R_w_m, body rate w_m,
// body angular acceleration alpha_m and origin acceleration a_w: R^T (a_w + alpha x r +
// w x (w x r) - g), g = (0, 0, -kGravity) in {W}.
Eigen::Vector3d SpecificForceM(const Eigen::Matrix3d& R_w_m, const Eigen::Vector3d& w_m, const Eigen::Vector3d& alpha_m,
                               const Eigen::Vector3d& a_w, const Eigen::Vector3d& r_m);

// Rest pose over the screen centre (see above).
Eigen::Matrix3d RestOrientation();

// MotionParams::kind:
// - "handheld": per axis 8 sinusoids with random frequencies in [bandwidth/4, bandwidth] and
//   phases, equal rate amplitudes, scaled so that the RMS rate per axis over [0, duration_s]
//   equals rate_rms_dps (after the soft limit); translation 4 sinusoids per axis of RMS
//   translation_rms_m.
// - "calibration" (stage A): rest, then one segment per axis x, y, z, then the combined pairs xy,
//   yz, zx and all three, each active axis oscillating with RMS rate rate_rms_dps at an amplitude
//   of 0.8 max_tilt / sqrt(active axes), then rest again.
// - "static": the rest pose.
// Deterministic in seed. Throws std::invalid_argument naming the bad field.
Motion MakeMotion(const MotionParams& params, double distance_m, double duration_s, uint64_t seed);

// [rad/s] RMS body rate per axis, sqrt(mean |w_m|^2 / 3), sampled at sample_hz over [0, duration_s].
double RmsRatePerAxis(const Motion& motion, double duration_s, double sample_hz = 200.0);

}  // namespace bacsim::sim
