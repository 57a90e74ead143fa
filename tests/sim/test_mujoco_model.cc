// MuJoCo wrappers and the rig model: loading, errors, and the gyro sensor's meaning.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <cstdio>
#include <fstream>
#include <random>

#include "bacsim/core/so3.h"
#include "bacsim/sim/mujoco_model.h"
#include "bacsim/sim/rig_model.h"
#include "mujoco_fixture.h"
#include "common/temp_path.h"

namespace bacsim::sim {
namespace {

using testing::MujocoTest;
using RowMat = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;

// A free body with two sites at arbitrary orientations, each with a gyro.
constexpr const char* kTwoSites = R"(
<mujoco>
  <option gravity="0 0 0"/>
  <worldbody>
    <body name="b" pos="0.1 0.2 0.3" quat="0.9 0.1 -0.3 0.2">
      <freejoint/>
      <geom type="box" size="0.05 0.03 0.01" contype="0" conaffinity="0"/>
      <site name="s1" pos="0.02 -0.01 0.03" quat="0.7 0.2 0.5 -0.4"/>
      <site name="s2" pos="-0.03 0.02 0" euler="0.3 -1.1 2.0"/>
    </body>
  </worldbody>
  <sensor>
    <gyro name="g1" site="s1"/>
    <gyro name="g2" site="s2"/>
  </sensor>
</mujoco>)";

TEST_F(MujocoTest, GyroSensorIsSiteRateInSiteFrame) {
  MujocoModel mj = MujocoModel::FromXmlString(kTwoSites);
  mjModel* m = mj.model();
  mjData* d = mj.data();
  const auto watch = Watch(d);
  const int body = mj.Id(mjOBJ_BODY, "b");
  std::mt19937_64 rng(7);
  std::normal_distribution<double> n(0.0, 2.0);
  for (int trial = 0; trial < 20; ++trial) {
    for (int v = 0; v < 6; ++v) d->qvel[v] = n(rng);
    for (int q = 3; q < 7; ++q) d->qpos[q] = n(rng);  // random orientation (normalised by MuJoCo)
    mj_forward(m, d);
    for (int s = 0; s < 2; ++s) {
      const int site = mj.Id(mjOBJ_SITE, s == 0 ? "s1" : "s2");
      const int sensor = mj.Id(mjOBJ_SENSOR, s == 0 ? "g1" : "g2");
      const Eigen::Vector3d gyro(d->sensordata + m->sensor_adr[sensor]);
      const RowMat R_w_site(d->site_xmat + 9 * site);
      // cvel[0:3] is the world-frame angular velocity.
      const Eigen::Vector3d w_w(d->cvel + 6 * body);
      EXPECT_LT((gyro - R_w_site.transpose() * w_w).norm(), 1e-12) << "site " << s;
      // The free joint's qvel[3:6] is the body-frame rate.
      const RowMat R_w_b(d->xmat + 9 * body);
      const Eigen::Vector3d w_b(d->qvel + 3);
      EXPECT_LT((gyro - R_w_site.transpose() * R_w_b * w_b).norm(), 1e-12) << "site " << s;
    }
  }
}

TEST_F(MujocoTest, RigModelHasNamedElementsAndMountings) {
  RigSpec rig = DefaultRigSpec();
  MujocoModel mj = LoadRigModel(rig);
  mjModel* m = mj.model();
  mjData* d = mj.data();
  const auto watch = Watch(d);
  mj_forward(m, d);
  const int body = mj.Id(mjOBJ_BODY, kRigBody);
  const RowMat R_w_m(d->xmat + 9 * body);
  for (int k = 0; k < static_cast<int>(rig.imus.size()); ++k) {
    const ImuSpec& imu = rig.imus[k];
    const int site = mj.Id(mjOBJ_SITE, ImuSiteName(k));
    mj.Id(mjOBJ_SENSOR, GyroSensorName(ImuSiteName(k)));
    const RowMat R_w_i(d->site_xmat + 9 * site);
    EXPECT_LT((R_w_m.transpose() * R_w_i - imu.R_m_i).norm(), 1e-12) << imu.name;
    const Eigen::Vector3d p_w(d->site_xpos + 3 * site);
    const Eigen::Vector3d p_b(d->xpos + 3 * body);
    EXPECT_LT((R_w_m.transpose() * (p_w - p_b) - imu.position_m).norm(), 1e-12) << imu.name;
  }
  // MuJoCo's camera frame is R_m_gl = diag(1, -1, -1).
  const int cam = mj.Id(mjOBJ_CAMERA, kCamera);
  const RowMat R_w_gl(d->cam_xmat + 9 * cam);
  EXPECT_LT((R_w_m.transpose() * R_w_gl - Eigen::Matrix3d(Eigen::Vector3d(1, -1, -1).asDiagonal())).norm(), 1e-12);
  EXPECT_NEAR(m->cam_fovy[cam], rig.camera.fovy_deg, 1e-12);
  EXPECT_EQ(m->vis.global.offwidth, rig.camera.width_px);
  EXPECT_EQ(m->vis.global.offheight, rig.camera.height_px);
  // Screen face at z = 0 of {W}.
  const int screen = mj.Id(mjOBJ_GEOM, "screen_face");
  EXPECT_NEAR(d->geom_xpos[3 * screen + 2] + m->geom_size[3 * screen + 2], 0.0, 1e-15);
  EXPECT_THROW(mj.Id(mjOBJ_SITE, "imu16"), std::invalid_argument);
}

TEST_F(MujocoTest, MalformedXmlGivesMujocoErrorText) {
  try {
    MujocoModel::FromXmlString("<mujoco><worldbody><body><geom type='sphere'/></worldbody>", "bad.xml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find("bad.xml"), std::string::npos) << msg;
    EXPECT_NE(msg.find("XML"), std::string::npos) << msg;  // MuJoCo's own text
  }
  try {
    MujocoModel::FromXmlString("<mujoco><worldbody><geom type='sphere' size='-1'/></worldbody></mujoco>", "neg.xml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("neg.xml"), std::string::npos) << e.what();
  }
}

TEST_F(MujocoTest, MissingAndMalformedModelFiles) {
  try {
    MujocoModel::FromFile("/nonexistent/rig.xml");
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    EXPECT_NE(std::string(e.what()).find("/nonexistent/rig.xml"), std::string::npos) << e.what();
  }
  const std::string path = testutil::TempPath("bacsim_bad_model.xml").string();
  std::ofstream(path) << "<mujoco><worldbody><body name='a'><joint type='hinge'/></body>"
                         "<body name='a'/></worldbody></mujoco>";
  try {
    MujocoModel::FromFile(path);
    FAIL() << "no exception";
  } catch (const std::runtime_error& e) {
    const std::string msg = e.what();
    EXPECT_NE(msg.find(path), std::string::npos) << msg;
    EXPECT_NE(msg.find("repeated name"), std::string::npos) << msg;
  }
  std::remove(path.c_str());
}

TEST(RigModel, RejectsBadSpecs) {
  RigSpec rig = DefaultRigSpec();
  rig.imus[1].R_m_i(0, 0) = 2.0;
  EXPECT_THROW(LoadRigModel(rig), std::invalid_argument);
  rig = DefaultRigSpec();
  rig.imus[2].name = rig.imus[0].name;
  EXPECT_THROW(LoadRigModel(rig), std::invalid_argument);
  rig = DefaultRigSpec();
  rig.imus[0].name = "a b";
  EXPECT_THROW(LoadRigModel(rig), std::invalid_argument);
  rig = DefaultRigSpec();
  rig.camera.fovy_deg = 0.0;
  EXPECT_THROW(LoadRigModel(rig), std::invalid_argument);
}

}  // namespace
}  // namespace bacsim::sim
