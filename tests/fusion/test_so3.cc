// Property tests of the SO(3) maths over hard cases: 0, 1e-9, 1e-5, pi - 1e-6, pi, random.
#include <gtest/gtest.h>

#include <random>

#include "bacsim/fusion/so3.h"

namespace bf = bacsim::fusion;

namespace {

::testing::AssertionResult MatNear(const bf::Mat3& a, const bf::Mat3& b, double tol) {
  const double d = (a - b).cwiseAbs().maxCoeff();
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "max |a - b| = " << d << " > " << tol << "\na =\n"
                                       << a << "\nb =\n" << b;
}

::testing::AssertionResult VecNear(const bf::Vec3& a, const bf::Vec3& b, double tol) {
  const double d = (a - b).norm();
  if (d <= tol) return ::testing::AssertionSuccess();
  return ::testing::AssertionFailure() << "|a - b| = " << d << " > " << tol << "\na = "
                                       << a.transpose() << "\nb = " << b.transpose();
}

// Tangent vectors of the hard cases, each along a few directions.
std::vector<bf::Vec3> HardCases() {
  std::vector<bf::Vec3> out;
  const std::vector<double> angles = {0.0, 1e-9, 1e-5, 1e-4, 0.3, 2.0, M_PI - 1e-6};
  std::mt19937_64 rng(42);
  std::normal_distribution<double> g;
  std::vector<bf::Vec3> dirs = {bf::Vec3::UnitX(), bf::Vec3::UnitY(), bf::Vec3::UnitZ(),
                                bf::Vec3(1, 2, 3).normalized()};
  for (int i = 0; i < 6; ++i) dirs.push_back(bf::Vec3(g(rng), g(rng), g(rng)).normalized());
  for (double a : angles)
    for (const auto& d : dirs) out.push_back(a * d);
  return out;
}

}  // namespace

TEST(So3, HatVeeRoundTrip) {
  const bf::Vec3 v(0.1, -2.0, 3.5);
  EXPECT_TRUE(VecNear(bf::Vee(bf::Hat(v)), v, 0.0));
  EXPECT_TRUE(MatNear(bf::Hat(v).transpose(), -bf::Hat(v), 0.0));
  EXPECT_TRUE(VecNear(bf::Hat(v) * bf::Vec3(1, 1, 1), v.cross(bf::Vec3(1, 1, 1)), 1e-15));
}

TEST(So3, ExpIsRotation) {
  for (const auto& v : HardCases()) {
    const bf::Mat3 R = bf::Exp(v);
    EXPECT_TRUE(MatNear(R.transpose() * R, bf::Mat3::Identity(), 1e-14)) << v.transpose();
    EXPECT_NEAR(R.determinant(), 1.0, 1e-14);
  }
}

TEST(So3, LogExpRoundTrip) {
  for (const auto& v : HardCases()) EXPECT_TRUE(VecNear(bf::Log(bf::Exp(v)), v, 1e-9 + 1e-9 * v.norm())) << v.transpose();
}

TEST(So3, ExpLogRoundTrip) {
  std::mt19937_64 rng(7);
  std::normal_distribution<double> g;
  std::vector<bf::Mat3> Rs;
  for (const auto& v : HardCases()) Rs.push_back(bf::Exp(v));
  for (int i = 0; i < 50; ++i) Rs.push_back(bf::Exp(bf::Vec3(g(rng), g(rng), g(rng))));
  // Exactly pi about several axes: Log must still return a valid rotation vector of length pi.
  for (const bf::Vec3& a : std::vector<bf::Vec3>{bf::Vec3::UnitX(), bf::Vec3::UnitY(),
                                                  bf::Vec3(1, 1, 0).normalized(),
                                                  bf::Vec3(1, -2, 3).normalized()}) {
    const bf::Mat3 R = bf::Mat3::Identity() * -1.0 + 2.0 * a * a.transpose();  // rotation by pi
    Rs.push_back(R);
    EXPECT_NEAR(bf::Log(R).norm(), M_PI, 1e-12);
  }
  for (const auto& R : Rs) EXPECT_TRUE(MatNear(bf::Exp(bf::Log(R)), R, 1e-12));
}

TEST(So3, ExpMatchesAxisRotations) {
  const double a = 0.7;
  bf::Mat3 Rx_ref;
  Rx_ref << 1, 0, 0, 0, std::cos(a), -std::sin(a), 0, std::sin(a), std::cos(a);
  EXPECT_TRUE(MatNear(bf::Rx(a), Rx_ref, 1e-15));
  EXPECT_TRUE(MatNear(bf::Exp(bf::Vec3(0, 0, a)), Eigen::AngleAxisd(a, bf::Vec3::UnitZ()).toRotationMatrix(), 1e-15));
}

// J_r: Exp(phi + d) = Exp(phi) Exp(J_r(phi) d) to first order; checked by central differences.
TEST(So3, RightJacobianAgainstCentralDifferences) {
  const double h = 1e-6;
  for (const auto& phi : HardCases()) {
    if (phi.norm() > M_PI - 1e-3) continue;  // J_r^-1 is singular at pi
    bf::Mat3 J_r;
    const bf::Mat3 R = bf::Exp(phi, &J_r);
    bf::Mat3 J_num;
    for (int j = 0; j < 3; ++j) {
      const bf::Vec3 d = h * bf::Vec3::Unit(j);
      J_num.col(j) = (bf::Log(R.transpose() * bf::Exp(phi + d)) - bf::Log(R.transpose() * bf::Exp(phi - d))) / (2 * h);
    }
    EXPECT_TRUE(MatNear(J_r, J_num, 1e-7)) << phi.transpose();
    EXPECT_TRUE(MatNear(bf::RightJacobianInverse(phi) * J_r, bf::Mat3::Identity(), 1e-10)) << phi.transpose();
  }
}

// J_r^-1: Log(Exp(phi) Exp(d)) = phi + J_r^-1(phi) d to first order.
TEST(So3, RightJacobianInverseAgainstCentralDifferences) {
  const double h = 1e-6;
  for (const auto& phi : HardCases()) {
    if (phi.norm() > M_PI - 1e-3) continue;
    bf::Mat3 J_inv;
    const bf::Mat3 R = bf::Exp(phi);
    bf::Log(R, &J_inv);
    bf::Mat3 J_num;
    for (int j = 0; j < 3; ++j) {
      const bf::Vec3 d = h * bf::Vec3::Unit(j);
      J_num.col(j) = (bf::Log(R * bf::Exp(d)) - bf::Log(R * bf::Exp(-d))) / (2 * h);
    }
    EXPECT_TRUE(MatNear(J_inv, J_num, 1e-7)) << phi.transpose();
  }
}

TEST(So3, MeanRotationOfSymmetricSpreadIsCentre) {
  const bf::Mat3 C = bf::Exp(bf::Vec3(0.3, -0.2, 1.0));
  std::vector<bf::Mat3> Rs;
  for (int j = 0; j < 3; ++j) {
    Rs.push_back(C * bf::Exp(0.05 * bf::Vec3::Unit(j)));
    Rs.push_back(C * bf::Exp(-0.05 * bf::Vec3::Unit(j)));
  }
  EXPECT_TRUE(MatNear(bf::MeanRotation(Rs), C, 1e-12));
  EXPECT_THROW(bf::MeanRotation({}), std::invalid_argument);
}

TEST(So3, AngleBetweenAndProjection) {
  EXPECT_NEAR(bf::AngleBetween(bf::Rx(0.1), bf::Rx(0.35)), 0.25, 1e-14);
  bf::Mat3 M = bf::Rz(0.4) * 1.01;
  M(0, 1) += 1e-3;
  const bf::Mat3 P = bf::ProjectToSO3(M);
  EXPECT_TRUE(MatNear(P.transpose() * P, bf::Mat3::Identity(), 1e-14));
  EXPECT_LT(bf::AngleBetween(P, bf::Rz(0.4)), 1e-3);
}
