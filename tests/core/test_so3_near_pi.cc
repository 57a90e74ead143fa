// SO(3) near pi, where Log reads the axis from the symmetric part: conjugated rotations
// R = Q Rx(pi - eps) Q^T with random Q and eps in {0, 1e-9, 1e-6}, relative tolerances.
#include <gtest/gtest.h>

#include <random>

#include "bacsim/core/so3.h"

namespace bc = bacsim::core;

namespace {

struct NearPi {
  bc::Mat3 R;
  bc::Vec3 axis;  // Q e_x
  double angle;   // pi - eps
  double eps;
};

std::vector<NearPi> Cases() {
  std::vector<NearPi> out;
  std::mt19937_64 rng(2718);
  std::normal_distribution<double> g;
  for (int n = 0; n < 20; ++n) {
    const bc::Mat3 Q = bc::Exp(bc::Vec3(g(rng), g(rng), g(rng)));
    for (double eps : {0.0, 1e-9, 1e-6})
      out.push_back({Q * bc::Rx(M_PI - eps) * Q.transpose(), Q.col(0), M_PI - eps, eps});
  }
  return out;
}

double RelErr(const bc::Vec3& a, const bc::Vec3& b) { return (a - b).norm() / b.norm(); }
double RelErrM(const bc::Mat3& a, const bc::Mat3& b) { return (a - b).norm() / b.norm(); }

TEST(So3NearPi, LogRecoversAngleAndAxis) {
  for (const NearPi& c : Cases()) {
    const bc::Vec3 phi = bc::Log(c.R);
    const bc::Vec3 expect = c.angle * c.axis;
    if (c.eps > 0.0) {
      // Not exactly pi: the sign is fixed by the skew part.
      EXPECT_LT(RelErr(phi, expect), 1e-9)
          << "eps " << c.eps << ": " << phi.transpose() << " vs " << expect.transpose();
    } else {
      // Exactly pi: +-axis are the same rotation.
      EXPECT_LT(std::min(RelErr(phi, expect), RelErr(phi, -expect)), 1e-9) << phi.transpose();
    }
    EXPECT_NEAR(phi.norm() / c.angle, 1.0, 1e-12) << "eps " << c.eps;
    EXPECT_LT(RelErrM(bc::Exp(phi), c.R), 1e-13) << "eps " << c.eps;
  }
}

TEST(So3NearPi, JacobiansAreInversesAndFinite) {
  for (const NearPi& c : Cases()) {
    bc::Mat3 J_r_inv, J_r;
    const bc::Vec3 phi = bc::Log(c.R, &J_r_inv);
    bc::Exp(phi, &J_r);
    ASSERT_TRUE(J_r_inv.allFinite()) << "eps " << c.eps;
    // J_r^-1's coefficient 1/th^2 - (1 + cos th) / (2 th sin th): at th = pi - eps, 1 + cos th
    // ~ eps^2 / 2 falls below double resolution for eps = 1e-9, a relative error of ~4e-10.
    EXPECT_LT(RelErrM(J_r * J_r_inv, bc::Mat3::Identity()), 1e-9) << "eps " << c.eps;
    EXPECT_LT(RelErrM(J_r_inv, bc::RightJacobianInverse(phi)), 1e-14);
  }
}

TEST(So3NearPi, RightJacobianMatchesCentralDifferences) {
  // Exp(phi + d) = Exp(phi) Exp(J_r(phi) d) to first order; Exp has no branch at pi.
  const double h = 1e-6;
  for (const NearPi& c : Cases()) {
    const bc::Vec3 phi = c.angle * c.axis;
    bc::Mat3 J_num;
    for (int j = 0; j < 3; ++j) {
      const bc::Vec3 d = h * bc::Vec3::Unit(j);
      const bc::Mat3 R0 = bc::Exp(phi);
      J_num.col(j) =
          (bc::Log(R0.transpose() * bc::Exp(phi + d)) - bc::Log(R0.transpose() * bc::Exp(phi - d))) / (2 * h);
    }
    EXPECT_LT(RelErrM(J_num, bc::RightJacobian(phi)), 1e-8) << "eps " << c.eps;
  }
}

TEST(So3NearPi, LogJacobianMatchesCentralDifferencesBelowPi) {
  // Log(R Exp(d)) = Log(R) + J_r^-1 d to first order, for perturbations that stay below pi:
  // eps = 1e-6 with steps of 1e-9.
  const double h = 1e-9;
  for (const NearPi& c : Cases()) {
    if (c.eps < 1e-6) continue;
    bc::Mat3 J_r_inv;
    bc::Log(c.R, &J_r_inv);
    bc::Mat3 J_num;
    for (int j = 0; j < 3; ++j) {
      const bc::Vec3 d = h * bc::Vec3::Unit(j);
      J_num.col(j) = (bc::Log(c.R * bc::Exp(d)) - bc::Log(c.R * bc::Exp(-d))) / (2 * h);
    }
    EXPECT_LT(RelErrM(J_num, J_r_inv), 1e-4) << "eps " << c.eps << "\n" << J_num << "\n" << J_r_inv;
  }
}

}  // namespace
