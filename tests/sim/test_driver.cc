// The MuJoCo driver: truth consistency (ideal gyros reproduce MuJoCo's orientation), sampling on
// one clock, noise, the camera hook.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <cmath>
#include <cstdio>

#include "bacsim/fusion/integration.h"
#include "bacsim/sim/driver.h"
#include "mujoco_fixture.h"

namespace bacsim::sim {
namespace {

using testing::MujocoTest;
constexpr double kDeg = M_PI / 180.0;

// Max over IMUs and samples of |Log(R_mujoco^T R_integrated)|, integrating each IMU's true rate
// rotated into {M} by R_m_i (eq. 11) from the true initial orientation.
double MaxIntegrationError(const data::Track& tr) {
  double worst = 0.0;
  for (int i = 0; i < tr.NumImus(); ++i) {
    std::vector<core::Vec3> w_m;
    for (int k = 0; k < tr.NumImuSamples(); ++k) {
      w_m.push_back(tr.calib_true[i].R_m_i * tr.w_true.Rate(i, k));
    }
    const auto R = fusion::Integrate(tr.R_w_m[0], tr.t_imu_s, w_m);
    for (int k = 0; k < tr.NumImuSamples(); ++k) {
      worst = std::max(worst, core::AngleBetween(tr.R_w_m[k], R[k]));
    }
  }
  return worst;
}

class DriverTest : public MujocoTest {
 protected:
  data::Track Run(double imu_rate_hz, int substeps, double duration_s = 15.0, uint64_t seed = 5,
                  const CameraHook& hook = {}) {
    RigSimulator sim(rig_);
    const Motion mo = MakeMotion(motion_, rig_.screen.distance_m, duration_s, 77);
    SimOptions o;
    o.duration_s = duration_s;
    o.imu_rate_hz = imu_rate_hz;
    o.substeps = substeps;
    data::Track tr = sim.Simulate(mo, o, seed, 0, hook);
    // Test the warning counters before the simulator (and its mjData) goes away.
    for (int i = 0; i < mjNWARNING; ++i) EXPECT_EQ(sim.mujoco().data()->warning[i].number, 0);
    last_motion_error_ = 0.0;
    for (int k = 0; k < tr.NumImuSamples(); ++k) {
      last_motion_error_ = std::max(last_motion_error_, core::AngleBetween(tr.R_w_m[k], mo.R_w_m(tr.t_imu_s[k])));
    }
    for (int j = 0; j < tr.NumFrames(); ++j) {
      last_motion_error_ =
          std::max(last_motion_error_, core::AngleBetween(tr.R_w_m_cam[j], mo.R_w_m(tr.t_cam_exposure_s[j])));
    }
    return tr;
  }

  RigSpec rig_ = DefaultRigSpec();
  MotionParams motion_;
  double last_motion_error_ = 0.0;
};

TEST_F(DriverTest, IdealGyroIntegrationReproducesMujocoOrientation) {
  const data::Track coarse = Run(342.0, 4);
  // MuJoCo's pose is the Motion's at step ends; samples sit mid-step, O(h^2) off the curve.
  EXPECT_LT(last_motion_error_, 1e-5);
  const data::Track fine = Run(684.0, 4);
  const double e_coarse = MaxIntegrationError(coarse);
  const double e_fine = MaxIntegrationError(fine);
  // Rates held constant over a sample period (eq. 9): first-order in the period.
  EXPECT_LT(e_coarse, 0.5 * kDeg);
  std::printf("ideal-gyro integration error: %.3g rad at 342 Hz, %.3g rad at 684 Hz\n", e_coarse, e_fine);
  EXPECT_GT(e_coarse, 1e-6);
  EXPECT_NEAR(e_coarse / e_fine, 2.0, 0.4) << e_coarse << " vs " << e_fine;
}

TEST_F(DriverTest, AllImusSeeOneRigidBodyRate) {
  const data::Track tr = Run(342.0, 4, 3.0);
  ASSERT_EQ(tr.NumImus(), 3);
  for (int k = 0; k < tr.NumImuSamples(); ++k) {
    const core::Vec3 w0 = tr.calib_true[0].R_m_i * tr.w_true.Rate(0, k);
    for (int i = 1; i < 3; ++i) {
      EXPECT_LT((tr.calib_true[i].R_m_i * tr.w_true.Rate(i, k) - w0).norm(), 1e-12);
    }
    // Ideal sensors: measured = true, bias zero, C = I; specific force about g.
    EXPECT_EQ((tr.w_meas.w.col(k) - tr.w_true.w.col(k)).norm(), 0.0);
    EXPECT_EQ(tr.bias_true.col(k).norm(), 0.0);
  }
  // Specific force = R_w_i^T (a_site + g e_z), a_site from the second difference of MuJoCo's site
  // positions (error ~1e-2 m/s^2 from the difference and the O(h^2) mid-step offsets).
  const double dt = tr.t_imu_s[1] - tr.t_imu_s[0];
  double worst = 0.0;
  for (int i = 0; i < 3; ++i) {
    const ImuSpec& imu = rig_.imus[i];
    const auto site = [&](int k) { return tr.p_w_m[k] + tr.R_w_m[k] * imu.position_m; };
    for (int k = 1; k + 1 < tr.NumImuSamples(); ++k) {
      const Eigen::Vector3d a_w = (site(k + 1) - 2.0 * site(k) + site(k - 1)) / (dt * dt);
      const Eigen::Vector3d f = (tr.R_w_m[k] * imu.R_m_i).transpose() * (a_w + Eigen::Vector3d(0.0, 0.0, kGravity));
      worst = std::max(worst, (f - tr.f_true.block<3, 1>(3 * i, k)).norm());
    }
  }
  EXPECT_LT(worst, 0.05);
  EXPECT_GT(tr.f_true.row(0).cwiseAbs().maxCoeff(), 0.5);  // the hand's accelerations show
}

TEST_F(DriverTest, ClockAndCameraOffset) {
  rig_.camera.time_offset_s = 0.0073;
  const data::Track tr = Run(342.0, 4, 5.0);
  EXPECT_EQ(tr.NumImuSamples(), 5 * 342 + 1);
  EXPECT_NEAR(tr.t_imu_s[1], 1.0 / 342.0, 1e-15);
  EXPECT_LT(last_motion_error_, 1e-5);  // exposures are hit, to the secant path's O(h^2)
  ASSERT_GT(tr.NumFrames(), 140);
  for (int j = 0; j < tr.NumFrames(); ++j) {
    EXPECT_NEAR(tr.t_cam_s[j] - tr.t_cam_exposure_s[j], 0.0073, 1e-15);
    EXPECT_GE(tr.t_cam_exposure_s[j], 0.0);
    EXPECT_LE(tr.t_cam_exposure_s[j], tr.t_imu_s.back());
    EXPECT_NEAR(tr.t_cam_s[j] * 30.0, std::round(tr.t_cam_s[j] * 30.0), 1e-9) << j;
  }
}

TEST_F(DriverTest, NoiseModelsAreAppliedAndSeeded) {
  for (ImuSpec& imu : rig_.imus) {
    imu.errors.gyroscope_noise_density = core::Vec3::Constant(1e-3);
    imu.errors.gyroscope_bias = core::Vec3(0.01, -0.02, 0.005);
  }
  const data::Track a = Run(342.0, 4, 10.0, 9);
  const data::Track b = Run(342.0, 4, 10.0, 9);
  const data::Track c = Run(342.0, 4, 10.0, 10);
  EXPECT_EQ((a.w_meas.w - b.w_meas.w).norm(), 0.0);
  EXPECT_GT((a.w_meas.w - c.w_meas.w).norm(), 1e-3);
  // w_meas = C^-1 (w + b + n) with C = I: residual mean = bias, std = N sqrt(rate).
  const Eigen::MatrixXd e = a.w_meas.w - a.w_true.w;
  const double sigma = 1e-3 * std::sqrt(342.0);
  for (int r = 0; r < e.rows(); ++r) {
    const double mean = e.row(r).mean();
    const double sd = std::sqrt((e.row(r).array() - mean).square().mean());
    EXPECT_NEAR(mean, a.bias_true(r, 0), 5.0 * sigma / std::sqrt(double(e.cols()))) << "row " << r;
    EXPECT_NEAR(sd / sigma, 1.0, 0.06) << "row " << r;
  }
}

TEST_F(DriverTest, HookSeesTheStateAtTheExposure) {
  int calls = 0;
  const CameraHook hook = [&](const CameraFrame& f) {
    ++calls;
    const int body = mj_name2id(f.model, mjOBJ_BODY, kRigBody);
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> R(f.data->xmat + 9 * body);
    EXPECT_LT((R - f.R_w_m).norm(), 1e-15);
    EXPECT_NEAR(f.data->time, f.t_exposure_s, 1e-12);
    // The scratch state at the exposure is the Motion's pose there (O(h^2) from MuJoCo's).
    const mjData* s = f.simulator->StateAt(f.t_exposure_s);
    const Eigen::Matrix<double, 3, 3, Eigen::RowMajor> Rs(s->xmat + 9 * body);
    EXPECT_LT(core::AngleBetween(Rs, f.R_w_m), 1e-5);
    CameraReading r;
    r.valid = f.index % 3 != 0;
    r.R_w_m = f.R_w_m;
    return r;
  };
  const data::Track tr = Run(342.0, 4, 2.0, 5, hook);
  EXPECT_EQ(calls, tr.NumFrames());
  for (int j = 0; j < tr.NumFrames(); ++j) EXPECT_EQ(tr.ref_valid[j], j % 3 != 0);
}

TEST_F(DriverTest, SyntheticReferenceNoise) {
  rig_.camera.synthetic_noise_deg = 0.05;
  const data::Track tr = Run(342.0, 4, 15.0);
  double ss = 0.0;
  for (int j = 0; j < tr.NumFrames(); ++j) {
    ASSERT_TRUE(tr.ref_valid[j]);
    ss += core::Log(tr.R_w_m_cam[j].transpose() * tr.R_w_m_ref[j]).squaredNorm();
  }
  const double sd = std::sqrt(ss / (3.0 * tr.NumFrames()));
  EXPECT_NEAR(sd / (0.05 * kDeg), 1.0, 0.1);
}

TEST(Driver, BadOptions) {
  RigSimulator sim(DefaultRigSpec());
  const Motion mo = MakeMotion(MotionParams{}, 0.6, 1.0, 1);
  SimOptions o;
  o.substeps = 0;
  EXPECT_THROW(sim.Simulate(mo, o, 1, 0), std::invalid_argument);
  o = SimOptions{};
  o.imu_rate_hz = -1.0;
  EXPECT_THROW(sim.Simulate(mo, o, 1, 0), std::invalid_argument);
}

}  // namespace
}  // namespace bacsim::sim
