#include "calibration_costs.h"

#include <Eigen/Geometry>
#include <cmath>
#include <utility>

namespace bacsim::fusion::internal {
using core::Exp;
using core::Hat;
using core::Log;
using core::Mat3;
using core::Vec3;
namespace {

// Quaternion of Exp(delta): [sin(|d|/2) d/|d|, cos(|d|/2)], second-order series near 0.
Eigen::Quaterniond QuatExp(const Vec3& delta) {
  const double th = delta.norm();
  if (th < 1e-8) {
    Eigen::Quaterniond q(1.0, 0.5 * delta.x(), 0.5 * delta.y(), 0.5 * delta.z());
    return q.normalized();
  }
  const Vec3 v = std::sin(0.5 * th) / th * delta;
  return Eigen::Quaterniond(std::cos(0.5 * th), v.x(), v.y(), v.z());
}

// Ceres wants d r / d q in the ambient space; with J_amb = 4 J_t P^T, J_amb P = J_t exactly.
void WriteRotationJacobian(const Mat3& J_t, const double* q, double* out) {
  const Eigen::Matrix<double, 3, 4> J = 4.0 * J_t * QuatPlusJacobian(q).transpose();
  Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>{out} = J;
}

}  // namespace

Mat3 QuatToRot(const double* q) { return Eigen::Map<const Eigen::Quaterniond>(q).normalized().toRotationMatrix(); }

void RotToQuat(const Mat3& R, double* q) { Eigen::Map<Eigen::Quaterniond>{q} = Eigen::Quaterniond(R).normalized(); }

Eigen::Matrix<double, 4, 3> QuatPlusJacobian(const double* q) {
  const Vec3 v(q[0], q[1], q[2]);
  const double w = q[3];
  Eigen::Matrix<double, 4, 3> P;
  P.topRows<3>() = 0.5 * (w * Mat3::Identity() + Hat(v));
  P.row(3) = -0.5 * v.transpose();
  return P;
}

Mat3 LowerFromParams(const double* c) {
  Mat3 C;
  C << c[0], 0.0, 0.0, c[1], c[2], 0.0, c[3], c[4], c[5];
  return C;
}

void ParamsFromLower(const Mat3& C, double* c) {
  c[0] = C(0, 0);
  c[1] = C(1, 0);
  c[2] = C(1, 1);
  c[3] = C(2, 0);
  c[4] = C(2, 1);
  c[5] = C(2, 2);
}

bool RightQuaternionManifold::Plus(const double* x, const double* delta, double* x_plus_delta) const {
  const Eigen::Map<const Eigen::Quaterniond> q(x);
  Eigen::Map<Eigen::Quaterniond>{x_plus_delta} = (q * QuatExp(Vec3(delta))).normalized();
  return true;
}

bool RightQuaternionManifold::PlusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 4, 3, Eigen::RowMajor>>{jacobian} = QuatPlusJacobian(x);
  return true;
}

bool RightQuaternionManifold::Minus(const double* y, const double* x, double* y_minus_x) const {
  Eigen::Map<Vec3>{y_minus_x} = Log(QuatToRot(x).transpose() * QuatToRot(y));
  return true;
}

bool RightQuaternionManifold::MinusJacobian(const double* x, double* jacobian) const {
  Eigen::Map<Eigen::Matrix<double, 3, 4, Eigen::RowMajor>>{jacobian} = 4.0 * QuatPlusJacobian(x).transpose();
  return true;
}

Mat3 Preintegrate(const std::vector<RateSegment>& segments, const Mat3& C, const Vec3& b,
                  Eigen::Matrix<double, 3, 6>* J_C, Mat3* J_b) {
  // Backward pass: B = prod_(m > k) Exp(phi_m). A change d phi_k moves dR by
  // dR Exp(B^T J_r(phi_k) d phi_k) (Forster et al., paper ref. [8]).
  Mat3 B = Mat3::Identity();
  if (J_C) J_C->setZero();
  if (J_b) J_b->setZero();
  const bool want_jacobians = J_C || J_b;
  for (auto it = segments.rbegin(); it != segments.rend(); ++it) {
    const Vec3& u = it->u;
    const double dt = it->dt_s;
    const Vec3 phi = (C * u - b) * dt;
    Mat3 J_r;
    const Mat3 E = Exp(phi, want_jacobians ? &J_r : nullptr);
    if (want_jacobians) {
      const Mat3 M = B.transpose() * J_r * dt;
      if (J_C) {
        // d(C u) / d(C00, C10, C11, C20, C21, C22).
        J_C->col(0) += M.col(0) * u.x();
        J_C->col(1) += M.col(1) * u.x();
        J_C->col(2) += M.col(1) * u.y();
        J_C->col(3) += M.col(2) * u.x();
        J_C->col(4) += M.col(2) * u.y();
        J_C->col(5) += M.col(2) * u.z();
      }
      if (J_b) *J_b -= M;
    }
    B = E * B;
  }
  return B;
}

GyroIntervalCost::GyroIntervalCost(std::vector<RateSegment> segments, double sqrt_info)
    : segments_(std::move(segments)), sqrt_info_(sqrt_info) {}

bool GyroIntervalCost::Evaluate(double const* const* p, double* residuals, double** jacobians) const {
  const Mat3 C = LowerFromParams(p[0]);
  const Vec3 b(p[1]);
  const Mat3 R_m = QuatToRot(p[2]);
  const Mat3 R_a = QuatToRot(p[3]);
  const Mat3 R_b = QuatToRot(p[4]);
  const bool want_calib = jacobians && (jacobians[0] || jacobians[1]);
  Eigen::Matrix<double, 3, 6> J_C;
  Mat3 J_b;
  const Mat3 dR = Preintegrate(segments_, C, b, want_calib ? &J_C : nullptr, want_calib ? &J_b : nullptr);
  const Mat3 Q = R_m.transpose() * R_a.transpose() * R_b * R_m;
  const Mat3 E = dR.transpose() * Q;
  Mat3 J_inv;
  const Vec3 r0 = Log(E, jacobians ? &J_inv : nullptr);
  Eigen::Map<Vec3>{residuals} = sqrt_info_ * r0;
  if (!jacobians) return true;
  const Mat3 S = sqrt_info_ * J_inv;
  if (want_calib) {
    const Mat3 G = -S * E.transpose();  // d r / d(right perturbation of dR)
    if (jacobians[0]) Eigen::Map<Eigen::Matrix<double, 3, 6, Eigen::RowMajor>>{jacobians[0]} = G * J_C;
    if (jacobians[1]) Eigen::Map<Eigen::Matrix<double, 3, 3, Eigen::RowMajor>>{jacobians[1]} = G * J_b;
  }
  if (jacobians[2]) WriteRotationJacobian(S * (Mat3::Identity() - Q.transpose()), p[2], jacobians[2]);
  if (jacobians[3]) WriteRotationJacobian(-S * Q.transpose() * R_m.transpose(), p[3], jacobians[3]);
  if (jacobians[4]) WriteRotationJacobian(S * R_m.transpose(), p[4], jacobians[4]);
  return true;
}

ReferenceCost::ReferenceCost(const Mat3& R_ref, const Mat3& sqrt_info) : R_ref_(R_ref), sqrt_info_(sqrt_info) {}

bool ReferenceCost::Evaluate(double const* const* p, double* residuals, double** jacobians) const {
  Mat3 J_inv;
  const Vec3 r0 = Log(R_ref_.transpose() * QuatToRot(p[0]), jacobians ? &J_inv : nullptr);
  Eigen::Map<Vec3>{residuals} = sqrt_info_ * r0;
  if (jacobians && jacobians[0]) WriteRotationJacobian(sqrt_info_ * J_inv, p[0], jacobians[0]);
  return true;
}

BiasProcessCost::BiasProcessCost(double gamma, double sigma) : gamma_(gamma), inv_sigma_(1.0 / sigma) {}

bool BiasProcessCost::Evaluate(double const* const* p, double* residuals, double** jacobians) const {
  const Vec3 b_prev(p[0]);
  const Vec3 b_next(p[1]);
  Eigen::Map<Vec3>{residuals} = inv_sigma_ * (b_next - (1.0 - gamma_) * b_prev);
  if (jacobians) {
    using J3 = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
    if (jacobians[0]) Eigen::Map<J3>{jacobians[0]} = -inv_sigma_ * (1.0 - gamma_) * Mat3::Identity();
    if (jacobians[1]) Eigen::Map<J3>{jacobians[1]} = inv_sigma_ * Mat3::Identity();
  }
  return true;
}

void QuadraticLogTailLoss::Evaluate(double s, double rho[3]) const {
  const double a2 = *a_ * *a_;
  if (!(s > a2)) {
    rho[0] = s;
    rho[1] = 1.0;
    rho[2] = 0.0;
    return;
  }
  rho[0] = a2 * (1.0 + std::log(s / a2));
  rho[1] = a2 / s;
  rho[2] = -a2 / (s * s);
}

}  // namespace bacsim::fusion::internal
