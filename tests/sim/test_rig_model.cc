// The rig's model file models/bacsim_rig.xml: what it ships, the scenario applied to it, what an IMU
// site's pose in the MJCF does to the simulated rates, and the errors for unusable files.
#include <gtest/gtest.h>
#include <mujoco/mujoco.h>

#include <Eigen/Geometry>
#include <filesystem>
#include <functional>
#include <fstream>
#include <random>
#include <sstream>

#include "bacsim/core/so3.h"
#include "bacsim/sim/driver.h"
#include "bacsim/sim/rig_model.h"
#include "mujoco_fixture.h"
#include "common/message_of.h"
#include "common/temp_path.h"

namespace bacsim::sim {
namespace {

using bacsim::testutil::MessageOf;

namespace fs = std::filesystem;
using testing::MujocoTest;
using RowMat = Eigen::Matrix<double, 3, 3, Eigen::RowMajor>;
constexpr double kDeg = M_PI / 180.0;

std::string Slurp(const std::string& path) {
  std::ifstream in(path, std::ios::binary);
  std::ostringstream os;
  os << in.rdbuf();
  return os.str();
}

// A copy of the shipped model (with its texture) in a fresh folder, `edit` applied to its text.
std::string EditedModel(const std::string& name, const std::function<void(std::string*)>& edit) {
  const fs::path dir = testutil::TempPath("bacsim_rig_model_" + name);
  fs::remove_all(dir);
  fs::create_directories(dir);
  const fs::path shipped(ModelsDir());
  fs::copy_file(shipped / kScreenTextureFile, dir / kScreenTextureFile);
  std::string xml = Slurp((shipped / kRigModelFile).string());
  edit(&xml);
  const std::string path = (dir / kRigModelFile).string();
  std::ofstream(path) << xml;
  return path;
}

// Replaces attribute `attr` of site `site` ('name="imuK" pos=".." quat=".."') with `value`.
void SetSiteAttr(std::string* xml, const std::string& site, const std::string& attr, const std::string& value) {
  const size_t at = xml->find("<site name=\"" + site + "\"");
  ASSERT_NE(at, std::string::npos) << site;
  const size_t end = xml->find("/>", at);
  const size_t a = xml->find(" " + attr + "=\"", at);
  if (a == std::string::npos || a > end) {
    xml->insert(at + 12 + site.size() + 1, " " + attr + "=\"" + value + "\"");
    return;
  }
  const size_t v0 = a + attr.size() + 3;
  xml->replace(v0, xml->find('"', v0) - v0, value);
}

std::string Str(const Eigen::Vector3d& v) {
  std::ostringstream os;
  os.precision(17);
  os << v.x() << " " << v.y() << " " << v.z();
  return os.str();
}
std::string Str(const Eigen::Quaterniond& q) {
  std::ostringstream os;
  os.precision(17);
  os << q.w() << " " << q.x() << " " << q.y() << " " << q.z();
  return os.str();
}

TEST_F(MujocoTest, ShippedModelIsThePaperRigWithSixteenSites) {
  const std::string file = RigModelFile();
  MujocoModel mj = MujocoModel::FromFile(file);
  const mjModel* m = mj.model();
  const std::vector<ImuSpec> imus = ReadModelImus(file);
  ASSERT_EQ(imus.size(), 16u);
  // Its first three sites are the default rig's IMUs (the file writes 9 decimals).
  const RigSpec def = DefaultRigSpec();
  for (size_t k = 0; k < def.imus.size(); ++k) {
    EXPECT_LT(core::AngleBetween(imus[k].R_m_i, def.imus[k].R_m_i), 1e-8) << k;
    EXPECT_LT((imus[k].position_m - def.imus[k].position_m).norm(), 1e-12) << k;
  }
  // Its screen is the default board, and its texture the default board's image.
  const TagBoard board = MakeTagBoard(ScreenParams{});
  const int face = mj.Id(mjOBJ_GEOM, kScreenGeom);
  EXPECT_NEAR(2.0 * m->geom_size[3 * face], board.width_m, 1e-12);
  EXPECT_NEAR(2.0 * m->geom_size[3 * face + 1], board.height_m, 1e-12);
  const std::string png = testutil::TempPath("bacsim_default_board.png").string();
  WriteTagBoardPng(board, 8, png);
  EXPECT_EQ(Slurp(png), Slurp((fs::path(ModelsDir()) / kScreenTextureFile).string()))
      << "models/tag_board.png is not the default board: regenerate it with WriteTagBoardPng";
  EXPECT_NEAR(m->cam_fovy[mj.Id(mjOBJ_CAMERA, kCamera)], CameraParams{}.fovy_deg, 1e-12);
  EXPECT_EQ(m->vis.global.offwidth, CameraParams{}.width_px);
}

TEST_F(MujocoTest, ScenarioMountingsAndScreenAreAppliedToTheLoadedModel) {
  RigSpec rig = DefaultRigSpec();
  std::mt19937_64 rng(3);
  std::normal_distribution<double> n(0.0, 0.3);
  for (ImuSpec& imu : rig.imus) {
    imu.R_m_i = core::Exp(Eigen::Vector3d(n(rng), n(rng), n(rng)));
    imu.position_m = Eigen::Vector3d(n(rng), n(rng), n(rng)) * 0.1;
  }
  rig.camera.fovy_deg = 55.0;
  rig.camera.width_px = 320;
  rig.camera.height_px = 200;
  rig.screen.distance_m = 0.9;
  ScreenModel screen;
  screen.width_m = 0.52;
  screen.height_m = 0.31;
  screen.thickness_m = 0.02;
  MujocoModel mj = LoadRigModel(rig, screen);
  mjModel* m = mj.model();
  mjData* d = mj.data();
  const auto guard = Watch(d);
  mj.Reset();
  mj_forward(m, d);
  const int body = mj.Id(mjOBJ_BODY, kRigBody);
  EXPECT_NEAR(d->xpos[3 * body + 2], 0.9, 1e-15);
  const RowMat R_w_m(d->xmat + 9 * body);
  for (int k = 0; k < 3; ++k) {
    const int site = mj.Id(mjOBJ_SITE, ImuSiteName(k));
    const RowMat R_w_i(d->site_xmat + 9 * site);
    EXPECT_LT((R_w_m.transpose() * R_w_i - rig.imus[k].R_m_i).norm(), 1e-12) << k;
    const Eigen::Vector3d p_w(d->site_xpos + 3 * site);
    EXPECT_LT((R_w_m.transpose() * (p_w - Eigen::Vector3d(d->xpos + 3 * body)) - rig.imus[k].position_m).norm(), 1e-12)
        << k;
  }
  const int cam = mj.Id(mjOBJ_CAMERA, kCamera);
  EXPECT_EQ(m->cam_fovy[cam], 55.0);
  EXPECT_EQ(m->vis.global.offwidth, 320);
  EXPECT_EQ(m->vis.global.offheight, 200);
  // The screen: 0.52 x 0.31 m, face in z = 0, 2 cm deep.
  const int face = mj.Id(mjOBJ_GEOM, kScreenGeom);
  EXPECT_DOUBLE_EQ(2.0 * m->geom_size[3 * face], 0.52);
  EXPECT_DOUBLE_EQ(2.0 * m->geom_size[3 * face + 1], 0.31);
  EXPECT_NEAR(d->geom_xpos[3 * face + 2] + m->geom_size[3 * face + 2], 0.0, 1e-15);
  EXPECT_NEAR(d->geom_xpos[3 * face + 2] - m->geom_size[3 * face + 2], -0.02, 1e-15);
}

TEST_F(MujocoTest, ScreenTextureIsTheScenariosBoard) {
  // A 3 x 4 board: its image (a different size from the shipped 2 x 3 one) becomes the texture.
  ScreenParams sp;
  sp.rows = 3;
  sp.cols = 4;
  RigSpec rig = DefaultRigSpec();
  rig.screen = sp;
  const TagBoard board = MakeTagBoard(sp);
  const ScreenModel screen = MakeScreenModel(board, testutil::TempPath("bacsim_board_3x4.png").string(), 8);
  MujocoModel mj = LoadRigModel(rig, screen);
  MujocoModel shipped = MujocoModel::FromFile(RigModelFile());
  const int tex = mj.Id(mjOBJ_TEXTURE, kScreenTexture);
  const int w = mj.model()->tex_width[tex], h = mj.model()->tex_height[tex];
  EXPECT_NE(w, shipped.model()->tex_width[tex]);
  EXPECT_NEAR(w, board.width_m / board.height_m * h, 1.0);
  // The face is the board's size.
  const int face = mj.Id(mjOBJ_GEOM, kScreenGeom);
  EXPECT_DOUBLE_EQ(2.0 * mj.model()->geom_size[3 * face], board.width_m);
  EXPECT_DOUBLE_EQ(2.0 * mj.model()->geom_size[3 * face + 1], board.height_m);
}

// Simulates 2 s of hand-held motion of the rig whose IMUs are the file's sites.
data::Track SimulateFileRig(const std::string& file, int n_imus) {
  RigSpec rig;
  rig.model_file = file;
  std::vector<ImuSpec> imus = ReadModelImus(file);
  imus.resize(n_imus);
  rig.imus = imus;
  RigSimulator sim(rig);
  const Motion mo = MakeMotion(MotionParams{}, rig.screen.distance_m, 2.0, 11);
  SimOptions o;
  o.duration_s = 2.0;
  return sim.Simulate(mo, o, 1, 0);
}

TEST_F(MujocoTest, RotatingAnImuSiteInTheMjcfRotatesItsGyroReading) {
  const data::Track base = SimulateFileRig(RigModelFile(), 3);
  // Site imu1 turned by Q in its own frame: R_m_i' = R_m_i Q, so w' = Q^T w and f' = Q^T f.
  const Eigen::Matrix3d Q = core::Exp(Eigen::Vector3d(0.3, -0.7, 1.1));
  const Eigen::Quaterniond q_new(base.calib_true[1].R_m_i * Q);
  const std::string file = EditedModel("rotated", [&](std::string* x) { SetSiteAttr(x, "imu1", "quat", Str(q_new)); });
  const data::Track turned = SimulateFileRig(file, 3);
  double worst_w = 0.0, worst_f = 0.0, other = 0.0;
  for (int k = 0; k < base.NumImuSamples(); ++k) {
    worst_w = std::max(worst_w, (turned.w_true.Rate(1, k) - Q.transpose() * base.w_true.Rate(1, k)).norm());
    worst_f =
        std::max(worst_f, (turned.f_true.block<3, 1>(3, k) - Q.transpose() * base.f_true.block<3, 1>(3, k)).norm());
    other = std::max(other, (turned.w_true.Rate(0, k) - base.w_true.Rate(0, k)).norm() +
                                (turned.w_true.Rate(2, k) - base.w_true.Rate(2, k)).norm());
  }
  EXPECT_LT(worst_w, 1e-12);
  EXPECT_LT(worst_f, 1e-12);
  EXPECT_EQ(other, 0.0);  // the other sites are untouched
  // The rotation is not a no-op: the reading did change.
  EXPECT_GT((turned.w_true.Rate(1, 100) - base.w_true.Rate(1, 100)).norm(), 1e-3);
}

TEST_F(MujocoTest, MovingAnImuSiteInTheMjcfAddsTheRigidBodyTermsToItsSpecificForce) {
  const data::Track base = SimulateFileRig(RigModelFile(), 3);
  const Eigen::Vector3d dr(0.05, -0.08, 0.03);  // [m] in {M}
  const Eigen::Vector3d p_new = ReadModelImus(RigModelFile())[2].position_m + dr;
  const std::string file = EditedModel("moved", [&](std::string* x) { SetSiteAttr(x, "imu2", "pos", Str(p_new)); });
  const data::Track moved = SimulateFileRig(file, 3);
  const Motion mo = MakeMotion(MotionParams{}, ScreenParams{}.distance_m, 2.0, 11);
  const Eigen::Matrix3d& R_m_i = base.calib_true[2].R_m_i;
  const double h_s = 1.0 / 342.0 / 4;  // the driver's step: alpha is the rate's difference over it
  double worst_f = 0.0, largest_term = 0.0;
  for (int k = 0; k < base.NumImuSamples(); ++k) {
    // The gyro does not see where the site is on the rigid body.
    ASSERT_EQ(moved.w_true.Rate(2, k), base.w_true.Rate(2, k)) << k;
    const double t = base.t_imu_s[k];
    const Eigen::Vector3d w_m = R_m_i * base.w_true.Rate(2, k);
    const Eigen::Vector3d alpha_m = (mo.RateM(t + 0.5 * h_s) - mo.RateM(t - 0.5 * h_s)) / h_s;
    // f(r + dr) - f(r) = R_m_i^T (alpha x dr + w x (w x dr)).
    const Eigen::Vector3d term = R_m_i.transpose() * (alpha_m.cross(dr) + w_m.cross(w_m.cross(dr)));
    const Eigen::Vector3d df = moved.f_true.block<3, 1>(6, k) - base.f_true.block<3, 1>(6, k);
    worst_f = std::max(worst_f, (df - term).norm());
    largest_term = std::max(largest_term, term.norm());
  }
  EXPECT_LT(worst_f, 1e-9);
  EXPECT_GT(largest_term, 0.05);  // [m/s^2] the terms are there to see
}

TEST_F(MujocoTest, AnyNumberOfImusFromTwoToSixteen) {
  for (int n : {2, 16}) {
    RigSpec rig;
    std::mt19937_64 rng(n);
    std::normal_distribution<double> g(0.0, 0.5);
    for (int k = 0; k < n; ++k) {
      ImuSpec s;
      s.name = "a" + std::to_string(k);
      s.R_m_i = core::Exp(Eigen::Vector3d(g(rng), g(rng), g(rng)));
      s.position_m = Eigen::Vector3d(g(rng), g(rng), 0.0) * 0.05;
      rig.imus.push_back(s);
    }
    RigSimulator sim(rig);
    const Motion mo = MakeMotion(MotionParams{}, rig.screen.distance_m, 1.0, 5);
    SimOptions o;
    o.duration_s = 1.0;
    const data::Track tr = sim.Simulate(mo, o, 1, 0);
    ASSERT_EQ(tr.NumImus(), n);
    EXPECT_EQ(tr.imu_names.back(), "a" + std::to_string(n - 1));
    // Every IMU sees the one body rate through its own mounting: R_m_i w_i is the same for all.
    double worst = 0.0;
    for (int k = 0; k < tr.NumImuSamples(); ++k) {
      const Eigen::Vector3d w0 = rig.imus[0].R_m_i * tr.w_true.Rate(0, k);
      for (int i = 1; i < n; ++i) worst = std::max(worst, (rig.imus[i].R_m_i * tr.w_true.Rate(i, k) - w0).norm());
    }
    EXPECT_LT(worst, 1e-12) << n << " IMUs";
  }
}

TEST(RigModelErrors, NameTheFileAndWhatIsMissing) {
  RigSpec rig = DefaultRigSpec();
  // A file that does not load: the path and MuJoCo's text.
  rig.model_file = EditedModel("broken", [](std::string* x) { x->replace(x->find("</worldbody>"), 12, ""); });
  std::string msg = MessageOf([&] { LoadRigModel(rig); });
  EXPECT_NE(msg.find(rig.model_file), std::string::npos) << msg;
  EXPECT_NE(msg.find("XML"), std::string::npos) << msg;
  rig.model_file = "/nonexistent/bacsim_rig.xml";
  msg = MessageOf([&] { LoadRigModel(rig); });
  EXPECT_NE(msg.find("/nonexistent/bacsim_rig.xml"), std::string::npos) << msg;
  // No IMU site at all.
  rig.model_file = EditedModel("nosites", [](std::string* x) {
    for (int k = 15; k >= 0; --k) {
      const size_t a = x->find("<site name=\"imu" + std::to_string(k) + "\"");
      x->erase(a, x->find("/>", a) + 2 - a);
      const size_t s = x->find("<gyro name=\"gyro_imu" + std::to_string(k) + "\"");
      x->erase(s, x->find("/>", s) + 2 - s);
    }
  });
  msg = MessageOf([&] { LoadRigModel(rig); });
  EXPECT_NE(msg.find(rig.model_file), std::string::npos) << msg;
  EXPECT_NE(msg.find("names no IMU site"), std::string::npos) << msg;
  // Fewer sites than IMUs: 17 IMUs on the 16-site file.
  rig = DefaultRigSpec();
  while (rig.imus.size() < 17) {
    rig.imus.push_back(rig.imus[0]);
    rig.imus.back().name = "x" + std::to_string(rig.imus.size());
  }
  msg = MessageOf([&] { LoadRigModel(rig); });
  EXPECT_NE(msg.find(RigModelFile()), std::string::npos) << msg;
  EXPECT_NE(msg.find("has 16 IMU sites"), std::string::npos) << msg;
  EXPECT_NE(msg.find("site 'imu16' is missing"), std::string::npos) << msg;
  // A used site without its gyro.
  rig = DefaultRigSpec();
  rig.model_file = EditedModel("nogyro", [](std::string* x) {
    const size_t s = x->find("<gyro name=\"gyro_imu1\"");
    x->erase(s, x->find("/>", s) + 2 - s);
  });
  msg = MessageOf([&] { LoadRigModel(rig); });
  EXPECT_NE(msg.find(rig.model_file), std::string::npos) << msg;
  EXPECT_NE(msg.find("'imu1' has no gyro sensor 'gyro_imu1'"), std::string::npos) << msg;
  // No camera.
  rig.model_file = EditedModel("nocam", [](std::string* x) {
    const size_t s = x->find("<camera name=\"cam0\"");
    x->erase(s, x->find("/>", s) + 2 - s);
  });
  msg = MessageOf([&] { LoadRigModel(rig); });
  EXPECT_NE(msg.find(rig.model_file), std::string::npos) << msg;
  EXPECT_NE(msg.find("no camera named 'cam0'"), std::string::npos) << msg;
  // A models folder without the model.
  msg = MessageOf([] { ModelsDir("/tmp"); });
  EXPECT_NE(msg.find("'/tmp' holds no bacsim_rig.xml"), std::string::npos) << msg;
}

}  // namespace
}  // namespace bacsim::sim
