// SO(3) maths for the fusion core: hat/vee, Exp, Log, right Jacobians, averaging.
// Conventions follow Sola et al., "A micro Lie theory" (paper ref. [29]); equation numbers there
// are cited as (Sola N). Rotations are R_a_b: coordinates in frame b to frame a.
#pragma once

#include <Eigen/Core>
#include <Eigen/Geometry>
#include <vector>

namespace bacsim::core {

using Vec3 = Eigen::Vector3d;
using Mat3 = Eigen::Matrix3d;

// [v]x, paper eq. (8).
Mat3 Hat(const Vec3& v);
// Inverse of Hat; reads the skew part of a (near) skew matrix.
Vec3 Vee(const Mat3& S);

// Exp: R^3 -> SO(3), Rodrigues (Sola 77); optionally the right Jacobian J_r(phi) (Sola 143).
// Below |phi| = 1e-4 rad the second-order Taylor series is used (error O(|phi|^3) < 1e-12).
Mat3 Exp(const Vec3& phi, Mat3* J_r = nullptr);

// Log: SO(3) -> R^3, the inverse of Exp with |result| in [0, pi] (Sola 78-80); optionally the
// inverse right Jacobian J_r^-1(Log R) (Sola 144). Small-angle branch below 1e-4 rad (first
// order in the skew part); a near-pi branch (angle > pi - 1e-3) reads the axis from the diagonal.
Vec3 Log(const Mat3& R, Mat3* J_r_inv = nullptr);

// Right Jacobian of SO(3) and its inverse (Sola 143, 144), with small-angle series.
Mat3 RightJacobian(const Vec3& phi);
Mat3 RightJacobianInverse(const Vec3& phi);

// Angle of the rotation R_a^T R_b, |Log(R_a^T R_b)| in rad.
double AngleBetween(const Mat3& R_a, const Mat3& R_b);

// Nearest rotation to a 3x3 matrix (SVD projection, determinant forced to +1).
Mat3 ProjectToSO3(const Mat3& M);

// Geodesic (Karcher) mean on SO(3) of the rotations (paper ref. [31]); optional weights.
// Gauss-Newton on the tangent space from the chordal mean; converges in a few iterations.
Mat3 MeanRotation(const std::vector<Mat3>& Rs, const std::vector<double>* weights = nullptr);

// Rotation about a coordinate axis by an angle in rad.
Mat3 Rx(double angle_rad);
Mat3 Ry(double angle_rad);
Mat3 Rz(double angle_rad);

}  // namespace bacsim::core
