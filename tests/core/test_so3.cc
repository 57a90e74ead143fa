// Property tests of the SO(3) maths over hard cases: 0, 1e-9, 1e-5, pi - 1e-6, pi, random.
#include <gtest/gtest.h>

#include <random>

#include "bacsim/core/so3.h"

namespace bc = bacsim::core;

namespace {

::testing::AssertionResult MatNear(const bc::Mat3& a, const bc::Mat3& b, double tol) {
  const double d = (a - b).cwiseAbs().maxCoeff();
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max |a - b| = " << d << " > " << tol << "\na =\n" << a << "\nb =\n" << b;
}

::testing::AssertionResult VecNear(const bc::Vec3& a, const bc::Vec3& b, double tol) {
  const double d = (a - b).norm();
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "|a - b| = " << d << " > " << tol << "\na = " << a.transpose()
                                       << "\nb = " << b.transpose();
}

// Tangent vectors of the hard cases, each along a few directions.
std::vector<bc::Vec3> HardCases() {
  std::vector<bc::Vec3> out;
  const std::vector<double> angles = {0.0, 1e-9, 1e-5, 1e-4, 0.3, 2.0, M_PI - 1e-6};
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g;
  std::vector<bc::Vec3> dirs = {bc::Vec3::UnitX(), bc::Vec3::UnitY(), bc::Vec3::UnitZ(),
                                bc::Vec3(1, 2, 3).normalized()};
  for (int i = 0; i < 6; ++i) dirs.push_back(bc::Vec3(g(rng), g(rng), g(rng)).normalized());
  for (double a : angles)
    for (const auto& d : dirs) out.push_back(a * d);
  return out;
}

}  // namespace

TEST(So3, HatVeeRoundTrip) {
  const bc::Vec3 v(0.1, -2.0, 3.5);
  EXPECT_TRUE(VecNear(bc::Vee(bc::Hat(v)), v, 0.0));
  EXPECT_TRUE(MatNear(bc::Hat(v).transpose(), -bc::Hat(v), 0.0));
  EXPECT_TRUE(VecNear(bc::Hat(v) * bc::Vec3(1, 1, 1), v.cross(bc::Vec3(1, 1, 1)), 1e-15));
}

TEST(So3, ExpIsRotation) {
  for (const auto& v : HardCases()) {
    const bc::Mat3 R = bc::Exp(v);
    EXPECT_TRUE(MatNear(R.transpose() * R, bc::Mat3::Identity(), 1e-14)) << v.transpose();
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  }
}

TEST(So3, LogExpRoundTrip) {
  for (const auto& v : HardCases())
    EXPECT_TRUE(VecNear(bc::Log(bc::Exp(v)), v, 1e-9 + 1e-9 * v.norm())) << v.transpose();
}

TEST(So3, ExpLogRoundTrip) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  std::vector<bc::Mat3> Rs;
  for (const auto& v : HardCases()) Rs.push_back(bc::Exp(v));
  for (int i = 0; i < 50; ++i) Rs.push_back(bc::Exp(bc::Vec3(g(rng), g(rng), g(rng))));
  // Exactly pi about several axes: Log must still return a valid rotation vector of length pi.
  for (const bc::Vec3& a : std::vector<bc::Vec3>{bc::Vec3::UnitX(), bc::Vec3::UnitY(), bc::Vec3(1, 1, 0).normalized(),
                                                 bc::Vec3(1, -2, 3).normalized()}) {
    const bc::Mat3 R = bc::Mat3::Identity() * -1.0 + 2.0 * a * a.transpose();  // rotation by pi
    Rs.push_back(R);
    EXPECT_NEAR(bc::Log(R).norm(), M_PI, 1e-12);
  }
  for (const auto& R : Rs) EXPECT_TRUE(MatNear(bc::Exp(bc::Log(R)), R, 1e-12));
}

TEST(So3, ExpMatchesAxisRotations) {
  const double a = 0.7;
  bc::Mat3 Rx_ref;
  Rx_ref << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  EXPECT_TRUE(MatNear(bc::Rx(a), Rx_ref, 1e-15));
  EXPECT_TRUE(MatNear(bc::Exp(bc::Vec3(0, 0, a)), Eigen::AngleAxisd(a, bc::Vec3::UnitZ()).toRotationMatrix(), 1e-15));
}

// J_r: Exp(phi + d) = Exp(phi) Exp(J_r(phi) d) to first order; checked by central differences.
TEST(So3, RightJacobianAgainstCentralDifferences) {
  const double h = 1e-6;
  for (const auto& phi : HardCases()) {
    if (phi.norm() > M_PI - 1e-3) continue;  // J_r^-1 is singular at pi
    bc::Mat3 J_r;
    const bc::Mat3 R = bc::Exp(phi, &J_r);
    bc::Mat3 J_num;
    for (int j = 0; j < 3; ++j) {
      const bc::Vec3 d = h * bc::Vec3::Unit(j);
      J_num.col(j) = (bc::Log(R.transpose() * bc::Exp(phi + d)) - bc::Log(R.transpose() * bc::Exp(phi - d))) / (2 * h);
    }
    EXPECT_TRUE(MatNear(J_r, J_num, 1e-7)) << phi.transpose();
    EXPECT_TRUE(MatNear(bc::RightJacobianInverse(phi) * J_r, bc::Mat3::Identity(), 1e-10)) << phi.transpose();
  }
}

// J_r^-1: Log(Exp(phi) Exp(d)) = phi + J_r^-1(phi) d to first order.
TEST(So3, RightJacobianInverseAgainstCentralDifferences) {
  const double h = 1e-6;
  for (const auto& phi : HardCases()) {
    if (phi.norm() > M_PI - 1e-3) continue;
    bc::Mat3 J_inv;
    const bc::Mat3 R = bc::Exp(phi);
    bc::Log(R, &J_inv);
    bc::Mat3 J_num;
    for (int j = 0; j < 3; ++j) {
      const bc::Vec3 d = h * bc::Vec3::Unit(j);
      J_num.col(j) = (bc::Log(R * bc::Exp(d)) - bc::Log(R * bc::Exp(-d))) / (2 * h);
    }
    EXPECT_TRUE(MatNear(J_inv, J_num, 1e-7)) << phi.transpose();
  }
}

TEST(So3, MeanRotationOfSymmetricSpreadIsCentre) {
  const bc::Mat3 C = bc::Exp(bc::Vec3(0.3, -0.2, 1.0));
  std::vector<bc::Mat3> Rs;
  for (int j = 0; j < 3; ++j) {
    Rs.push_back(C * bc::Exp(0.05 * bc::Vec3::Unit(j)));
    Rs.push_back(C * bc::Exp(-0.05 * bc::Vec3::Unit(j)));
  }
  EXPECT_TRUE(MatNear(bc::MeanRotation(Rs), C, 1e-12));
  EXPECT_THROW(bc::MeanRotation({}), std::invalid_argument);
}

TEST(So3, AngleBetweenAndProjection) {
  EXPECT_NEAR(bc::AngleBetween(bc::Rx(0.1), bc::Rx(0.35)), 0.25, 1e-14);
  bc::Mat3 M = bc::Rz(0.4) * 1.01;
  M(0, 1) += 1e-3;
  const bc::Mat3 P = bc::ProjectToSO3(M);
  EXPECT_TRUE(MatNear(P.transpose() * P, bc::Mat3::Identity(), 1e-14));
  EXPECT_LT(bc::AngleBetween(P, bc::Rz(0.4)), 1e-3);
}
