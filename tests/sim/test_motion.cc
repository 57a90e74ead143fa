// Motion generators: the tilt cone, the RMS rate, the analytic rate, calibration excitation.
#include <gtest/gtest.h>

#include <cmath>

#include "bacsim/core/so3.h"
#include "bacsim/sim/motion.h"

namespace bacsim::sim {
namespace {

constexpr double kDeg = M_PI / 180.0;

TEST(Motion, HandheldStaysInConeWithConfiguredRms) {
  MotionParams p;  // 40 deg/s RMS, 1.5 Hz, 20 deg cone
  for (uint64_t seed : {1u, 2u, 3u, 4u, 5u}) {
    const Motion mo = MakeMotion(p, 0.6, 15.0, seed);
    double max_angle = 0.0, max_dist = 0.0;
    for (int k = 0; k <= 15 * 500; ++k) {
      const double t = k / 500.0;
      max_angle = std::max(max_angle, core::AngleBetween(mo.R_w_rest(), mo.R_w_m(t)));
      max_dist = std::max(max_dist, (mo.p_w_m(t) - mo.p_w_rest()).norm());
    }
    EXPECT_LT(max_angle, p.max_tilt_deg * kDeg) << "seed " << seed;
    EXPECT_GT(max_angle, 0.5 * p.max_tilt_deg * kDeg) << "seed " << seed;  // it does move
    // Pivot at 0.3 m: at most 0.3 * 2 sin(10 deg) = 0.10 m, plus the small translation.
    EXPECT_LT(max_dist, 0.25) << "seed " << seed;
    // RMS measured on a finer grid than the one the generator scaled on.
    const double rms = RmsRatePerAxis(mo, 15.0, 1000.0);
    EXPECT_NEAR(rms / (p.rate_rms_dps * kDeg), 1.0, 0.02) << "seed " << seed;
    // All three axes move.
    Eigen::Vector3d ms = Eigen::Vector3d::Zero();
    for (int k = 0; k < 3000; ++k) ms += mo.RateM(k / 200.0).cwiseAbs2();
    ms /= 3000.0;
    EXPECT_GT(ms.minCoeff(), 0.3 * ms.maxCoeff()) << "seed " << seed;
  }
}

TEST(Motion, RateIsDerivativeOfOrientation) {
  const Motion mo = MakeMotion(MotionParams{}, 0.6, 15.0, 11);
  for (double t : {0.0, 0.37, 2.5, 7.77, 14.9}) {
    constexpr double h = 1e-6;
    const Eigen::Vector3d w_fd = core::Log(mo.R_w_m(t - h).transpose() * mo.R_w_m(t + h)) / (2.0 * h);
    EXPECT_LT((w_fd - mo.RateM(t)).norm(), 1e-6) << "t = " << t;
    const Eigen::Vector3d v_fd = (mo.p_w_m(t + h) - mo.p_w_m(t - h)) / (2.0 * h);
    EXPECT_LT((v_fd - mo.VelocityW(t)).norm(), 1e-7) << "t = " << t;
    const Eigen::Vector3d a_fd = (mo.VelocityW(t + h) - mo.VelocityW(t - h)) / (2.0 * h);
    EXPECT_LT((a_fd - mo.AccelerationW(t)).norm(), 1e-6) << "t = " << t;
  }
}

TEST(Motion, PivotAtScreenCentreKeepsItOnTheOpticalAxis) {
  MotionParams p;
  p.pivot_fraction = 1.0;
  p.translation_rms_m = 0.0;
  const Motion mo = MakeMotion(p, 0.6, 15.0, 8);
  for (int k = 0; k <= 150; ++k) {
    const double t = k * 0.1;
    const Eigen::Vector3d centre_m = mo.R_w_m(t).transpose() * (Eigen::Vector3d::Zero() - mo.p_w_m(t));
    EXPECT_LT((centre_m - Eigen::Vector3d(0.0, 0.0, 0.6)).norm(), 1e-12) << "t = " << t;
  }
  p.pivot_fraction = 1.5;
  EXPECT_THROW(MakeMotion(p, 0.6, 15.0, 8), std::invalid_argument);
}

TEST(Motion, SpecificForceAtRestIsGravityUp) {
  MotionParams p;
  p.kind = "static";
  const Motion mo = MakeMotion(p, 0.6, 10.0, 1);
  // The camera looks down (z_m = -z_w): +9.81 along z_w is -9.81 along z_m.
  const Eigen::Vector3d f = mo.SpecificForceM(3.0, Eigen::Vector3d(0.1, 0.0, 0.0));
  EXPECT_LT((f - Eigen::Vector3d(0.0, 0.0, -kGravity)).norm(), 1e-12);
  EXPECT_LT(mo.RateM(1.0).norm(), 1e-15);
}

TEST(Motion, CalibrationExcitesEveryAxisInTurn) {
  MotionParams p;
  p.kind = "calibration";
  p.rate_rms_dps = 60.0;
  const double T = 60.0;
  const Motion mo = MakeMotion(p, 0.6, T, 3);
  const double rest = 1.0, seg = (T - 2.0 * rest) / 7.0;
  // Single-axis segments: the active axis dominates, at about the configured RMS.
  for (int axis = 0; axis < 3; ++axis) {
    Eigen::Vector3d ms = Eigen::Vector3d::Zero();
    const int n = 2000;
    for (int k = 0; k < n; ++k) {
      const double t = rest + axis * seg + (0.1 + 0.8 * k / double(n)) * seg;
      ms += mo.RateM(t).cwiseAbs2();
    }
    ms /= n;
    for (int b = 0; b < 3; ++b) {
      if (b != axis) {
        EXPECT_LT(ms[b], 0.05 * ms[axis]) << "segment " << axis;
      }
    }
    EXPECT_NEAR(std::sqrt(ms[axis]) / (p.rate_rms_dps * kDeg), 1.0, 0.2) << "segment " << axis;
  }
  // At rest at both ends, inside the cone throughout.
  EXPECT_LT(mo.RateM(0.5).norm(), 1e-12);
  EXPECT_LT(mo.RateM(T - 0.5).norm(), 1e-12);
  for (int k = 0; k <= 6000; ++k) {
    EXPECT_LT(core::AngleBetween(mo.R_w_rest(), mo.R_w_m(k * T / 6000)), p.max_tilt_deg * kDeg);
  }
}

TEST(Motion, DeterministicInSeedAndRejectsBadParams) {
  const Motion a = MakeMotion(MotionParams{}, 0.6, 15.0, 42);
  const Motion b = MakeMotion(MotionParams{}, 0.6, 15.0, 42);
  const Motion c = MakeMotion(MotionParams{}, 0.6, 15.0, 43);
  EXPECT_EQ((a.R_w_m(3.3) - b.R_w_m(3.3)).norm(), 0.0);
  EXPECT_GT((a.R_w_m(3.3) - c.R_w_m(3.3)).norm(), 1e-3);
  MotionParams p;
  p.kind = "wobble";
  EXPECT_THROW(MakeMotion(p, 0.6, 15.0, 1), std::invalid_argument);
  p = MotionParams{};
  p.max_tilt_deg = 0.0;
  EXPECT_THROW(MakeMotion(p, 0.6, 15.0, 1), std::invalid_argument);
  EXPECT_THROW(MakeMotion(MotionParams{}, 0.6, -1.0, 1), std::invalid_argument);
}

}  // namespace
}  // namespace bacsim::sim
