// Internal to bacsim_fusion (and its tests): the Ceres pieces of stages A and B.
// Rotation blocks are unit quaternions stored x, y, z, w (Eigen order) with a right-perturbation
// manifold q <- q (x) Exp(delta), so every tangent vector is a rotation vector in the local frame.
#pragma once

#include <ceres/ceres.h>

#include <vector>

#include "bacsim/core/so3.h"

namespace bacsim::fusion::internal {

// Rotation matrix of a stored quaternion (normalised first).
core::Mat3 QuatToRot(const double* q_xyzw);
void RotToQuat(const core::Mat3& R, double* q_xyzw);
// d(q (x) Exp(delta)) / d delta at delta = 0, 4 x 3, rows x, y, z, w. P^T P = I / 4.
Eigen::Matrix<double, 4, 3> QuatPlusJacobian(const double* q_xyzw);

// Lower-triangular C from its 6 parameters (C00, C10, C11, C20, C21, C22) and back.
core::Mat3 LowerFromParams(const double* c6);
void ParamsFromLower(const core::Mat3& C, double* c6);

class RightQuaternionManifold : public ceres::Manifold {
 public:
  int AmbientSize() const override { return 4; }
  int TangentSize() const override { return 3; }
  bool Plus(const double* x, const double* delta, double* x_plus_delta) const override;
  bool PlusJacobian(const double* x, double* jacobian) const override;
  bool Minus(const double* y, const double* x, double* y_minus_x) const override;
  bool MinusJacobian(const double* x, double* jacobian) const override;
};

// One piece of the gyro signal: measured rate u [rad/s] held for dt_s.
struct RateSegment {
  core::Vec3 u = core::Vec3::Zero();
  double dt_s = 0.0;
};

// dR = prod_k Exp((C u_k - b) dt_k), eqs. (4), (9). Optional right-perturbation Jacobians:
// dR(C + dc, b + db) = dR Exp(J_C dc + J_b db) to first order.
core::Mat3 Preintegrate(const std::vector<RateSegment>& segments, const core::Mat3& C, const core::Vec3& b,
                        Eigen::Matrix<double, 3, 6>* J_C = nullptr, core::Mat3* J_b = nullptr);

// Gyro residual between the states at t_a and t_b, parameters (C6, b, q_m_i, q_a, q_b):
//   r = sqrt_info * Log(dR^T R_m_i^T R_a^T R_b R_m_i).
class GyroIntervalCost : public ceres::SizedCostFunction<3, 6, 3, 4, 4, 4> {
 public:
  GyroIntervalCost(std::vector<RateSegment> segments, double sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;
  const std::vector<RateSegment>& segments() const { return segments_; }

 private:
  std::vector<RateSegment> segments_;
  double sqrt_info_;  // [1/rad] 1 / (noise_density sqrt(t_b - t_a))
};

// Reference residual, eq. (14) first term: r = sqrt_info * Log(R_ref^T R), parameter q.
class ReferenceCost : public ceres::SizedCostFunction<3, 4> {
 public:
  ReferenceCost(const core::Mat3& R_ref, const core::Mat3& sqrt_info);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  core::Mat3 R_ref_;
  core::Mat3 sqrt_info_;  // [1/rad] L^-1 with cov = L L^T
};

// Bias process, eq. (5): r = (b_next - (1 - gamma) b_prev) / sigma, parameters (b_prev, b_next).
class BiasProcessCost : public ceres::SizedCostFunction<3, 3, 3> {
 public:
  BiasProcessCost(double gamma, double sigma);
  bool Evaluate(double const* const* parameters, double* residuals, double** jacobians) const override;

 private:
  double gamma_;
  double inv_sigma_;  // [s/rad]
};

// The robust loss of the reference term (SolveOptions::reference_loss_k), on s = |r|^2 of the
// whitened residual: rho(s) = s for s <= a^2 (exactly quadratic), a^2 (1 + ln(s / a^2)) beyond
// (Cauchy's logarithmic tail, continuous with its first derivative at a^2). The pull of a residual
// u = |r| is u up to a and a^2 / u beyond: a frame thousands of a off pulls almost nothing.
// The threshold is read through a pointer so that one solve can switch it on (a = infinity: plain
// least squares, rho = s, rho' = 1, rho'' = 0, the same numbers as no loss).
class QuadraticLogTailLoss : public ceres::LossFunction {
 public:
  explicit QuadraticLogTailLoss(const double* a) : a_(a) {}
  void Evaluate(double s, double rho[3]) const override;

 private:
  const double* a_;
};

}  // namespace bacsim::fusion::internal
