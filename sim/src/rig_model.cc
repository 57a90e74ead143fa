#include "bacsim/sim/rig_model.h"

#include <mujoco/mujoco.h>
#include <unistd.h>

#include <Eigen/Geometry>
#include <cmath>
#include <filesystem>
#include <fstream>
#include <sstream>
#include <stdexcept>

#include "bacsim/data/data_dir.h"
#include "bacsim/core/text_io.h"

namespace bacsim::sim {

namespace fs = std::filesystem;

namespace {

std::string ReadBytes(const std::string& path) {
  try {
    return core::ReadTextFile(path);  // regular files only: no read blocks
  } catch (const std::runtime_error& e) {
    throw std::runtime_error(std::string("rig model: the screen texture: ") + e.what());
  }
}

// Width and height of a PNG from its IHDR chunk (bytes 16-23, big-endian), -1 when not a PNG.
std::pair<int, int> PngSize(const std::string& bytes) {
  static const char kSig[] = "\x89PNG\r\n\x1a\n";
  if (bytes.size() < 24 || bytes.compare(0, 8, std::string(kSig, 8)) != 0) return {-1, -1};
  const auto be32 = [&](size_t at) {
    uint32_t v = 0;
    for (size_t i = 0; i < 4; ++i) v = (v << 8) | static_cast<unsigned char>(bytes[at + i]);
    return static_cast<int>(v);
  };
  return {be32(16), be32(20)};
}

// Id of a named element of the rig model, or an error naming the file and the element.
int NeedId(const mjModel* m, int type, const std::string& name, const std::string& file) {
  const int id = mj_name2id(m, type, name.c_str());
  if (id < 0) {
    throw std::runtime_error("rig model '" + file + "': no " + std::string(mju_type2Str(type)) + " named '" + name +
                             "'");
  }
  return id;
}

// The number of consecutive IMU sites imu0, imu1, ... on the rig body, each with its gyro.
int CheckImuSites(const mjModel* m, int needed, const std::string& file) {
  const int rig_body = NeedId(m, mjOBJ_BODY, kRigBody, file);
  int n = 0;
  while (mj_name2id(m, mjOBJ_SITE, ImuSiteName(n).c_str()) >= 0) ++n;
  if (n == 0) {
    throw std::runtime_error("rig model '" + file +
                             "' names no IMU site: the simulator looks for sites imu0, imu1, ... on body '" + kRigBody +
                             "'");
  }
  if (n < needed) {
    throw std::runtime_error("rig model '" + file + "' has " + std::to_string(n) + " IMU sites (imu0..imu" +
                             std::to_string(n - 1) + ") but the rig has " + std::to_string(needed) + " IMUs: site '" +
                             ImuSiteName(n) + "' is missing");
  }
  for (int k = 0; k < std::max(needed, 1); ++k) {
    const std::string site = ImuSiteName(k);
    const int sid = mj_name2id(m, mjOBJ_SITE, site.c_str());
    if (m->site_bodyid[sid] != rig_body) {
      throw std::runtime_error("rig model '" + file + "': IMU site '" + site + "' is not on body '" + kRigBody + "'");
    }
    const int s = mj_name2id(m, mjOBJ_SENSOR, GyroSensorName(site).c_str());
    if (s < 0 || m->sensor_type[s] != mjSENS_GYRO || m->sensor_objid[s] != sid) {
      throw std::runtime_error("rig model '" + file + "': IMU site '" + site + "' has no gyro sensor '" +
                               GyroSensorName(site) + "' on it");
    }
  }
  return n;
}

void SetSiteFrame(mjModel* m, int sid, const Eigen::Vector3d& p, const Eigen::Matrix3d& R) {
  const Eigen::Quaterniond q(R);
  const double qv[4] = {q.w(), q.x(), q.y(), q.z()};
  double norm2 = 0.0;
  for (double v : qv) norm2 += v * v;
  const double norm = std::sqrt(norm2);
  for (int a = 0; a < 3; ++a) m->site_pos[3 * sid + a] = p[a];
  for (int a = 0; a < 4; ++a) m->site_quat[4 * sid + a] = qv[a] / norm;  // as MuJoCo's compiler normalises
  // Kinematics copies the body frame for a site at the body origin (sameframe 1), else composes.
  const bool at_origin = p.isZero(0.0) && m->site_quat[4 * sid] == 1.0 && m->site_quat[4 * sid + 1] == 0.0 &&
                         m->site_quat[4 * sid + 2] == 0.0 && m->site_quat[4 * sid + 3] == 0.0;
  m->site_sameframe[sid] = at_origin ? 1 : 0;
}

}  // namespace

std::string ImuSiteName(int k) { return "imu" + std::to_string(k); }

std::string GyroSensorName(const std::string& site_name) { return "gyro_" + site_name; }

std::string ModelsDir(const std::string& given) {
  if (!given.empty()) {
    if (!fs::exists(fs::path(given) / kRigModelFile)) {
      throw std::runtime_error("models folder '" + given + "' holds no " + kRigModelFile);
    }
    return given;
  }
  std::string looked;
  const std::string data = data::FindDataDir(std::string("models/") + kRigModelFile, &looked);
  const fs::path dir = fs::path(data) / "models";
  if (data.empty() || !fs::exists(dir / kRigModelFile))
    throw std::runtime_error(std::string("cannot find the rig model ") + kRigModelFile + " (looked for " + looked +
                             "): give its path, or set BACSIM_DATA_DIR to a folder holding models/");
  return dir.string();
}

std::string RigModelFile(const std::string& given) {
  return given.empty() ? (fs::path(ModelsDir()) / kRigModelFile).string() : given;
}

ScreenModel MakeScreenModel(const TagBoard& board, const std::string& texture_png, int px_per_cell) {
  ScreenModel screen;
  screen.width_m = board.width_m;
  screen.height_m = board.height_m;
  screen.texture_png = fs::absolute(texture_png).string();
  WriteTagBoardPng(board, px_per_cell, screen.texture_png);
  return screen;
}

MujocoModel LoadRigModel(const RigSpec& rig, const ScreenModel& screen) {
  ValidateRigSpec(rig);
  const ScreenParams& sp = rig.screen;
  double width_m = screen.width_m;
  double height_m = screen.height_m;
  if (width_m == 0.0) width_m = sp.cols * sp.tag_size_m + (sp.cols + 1) * sp.gap_m;
  if (height_m == 0.0) height_m = sp.rows * sp.tag_size_m + (sp.rows + 1) * sp.gap_m;
  if (!(width_m > 0.0) || !(height_m > 0.0) || !(screen.thickness_m > 0.0)) {
    throw std::invalid_argument("rig model: screen width_m, height_m and thickness_m must be > 0");
  }
  if (screen.offsamples < 0) throw std::invalid_argument("rig model: offsamples must be >= 0");

  const std::string file = RigModelFile(rig.model_file);
  std::map<std::string, std::string> assets;
  std::pair<int, int> texture_size{-1, -1};
  if (!screen.texture_png.empty()) {
    std::string png = ReadBytes(screen.texture_png);
    texture_size = PngSize(png);
    if (texture_size.first < 1) throw std::runtime_error("rig model: '" + screen.texture_png + "' is not a PNG");
    assets[kScreenTextureFile] = std::move(png);
  }
  MujocoModel mj = MujocoModel::FromFile(file, assets);
  mjModel* m = mj.model();
  CheckImuSites(m, static_cast<int>(rig.imus.size()), file);
  const int cam = NeedId(m, mjOBJ_CAMERA, kCamera, file);
  const int joint = NeedId(m, mjOBJ_JOINT, kRigJoint, file);
  const int rig_body = NeedId(m, mjOBJ_BODY, kRigBody, file);
  NeedId(m, mjOBJ_BODY, kScreenBody, file);
  const int face = NeedId(m, mjOBJ_GEOM, kScreenGeom, file);
  const int tex = NeedId(m, mjOBJ_TEXTURE, kScreenTexture, file);
  if (m->jnt_type[joint] != mjJNT_FREE || m->jnt_bodyid[joint] != rig_body) {
    throw std::runtime_error("rig model '" + file + "': joint '" + kRigJoint + "' must be the free joint of body '" +
                             kRigBody + "'");
  }
  if (texture_size.first > 0 &&
      (m->tex_width[tex] != texture_size.first || m->tex_height[tex] != texture_size.second)) {
    throw std::runtime_error("rig model '" + file + "': texture '" + kScreenTexture + "' does not come from file " +
                             kScreenTextureFile + " (the board image is " + std::to_string(texture_size.first) + " x " +
                             std::to_string(texture_size.second) + " px, the texture " +
                             std::to_string(m->tex_width[tex]) + " x " + std::to_string(m->tex_height[tex]) + ")");
  }

  // The camera and its off-screen buffer.
  m->cam_fovy[cam] = rig.camera.fovy_deg;
  m->vis.global.offwidth = rig.camera.width_px;
  m->vis.global.offheight = rig.camera.height_px;
  m->vis.quality.offsamples = screen.offsamples;
  // No shadow map: the camera renders the self-luminous screen without lights (render.cc), and
  // MuJoCo's default 4096^2 map costs 64 MB and 0.26 s of llvmpipe per renderer for nothing.
  m->vis.quality.shadowsize = 0;
  // The rig at rest distance_m in front of the screen centre (the free joint's reference pose).
  const int qadr = m->jnt_qposadr[joint];
  m->body_pos[3 * rig_body + 2] = sp.distance_m;
  m->qpos0[qadr] = 0.0;
  m->qpos0[qadr + 1] = 0.0;
  m->qpos0[qadr + 2] = sp.distance_m;
  // The screen box: face in z = 0, thickness below.
  m->geom_size[3 * face] = 0.5 * width_m;
  m->geom_size[3 * face + 1] = 0.5 * height_m;
  m->geom_size[3 * face + 2] = 0.5 * screen.thickness_m;
  m->geom_pos[3 * face] = 0.0;
  m->geom_pos[3 * face + 1] = 0.0;
  m->geom_pos[3 * face + 2] = -0.5 * screen.thickness_m;
  m->geom_rbound[face] =
      0.5 * std::sqrt(width_m * width_m + height_m * height_m + screen.thickness_m * screen.thickness_m);
  m->geom_sameframe[face] = 0;
  // IMU k on site imu<k>: position and mounting R_m_i in {M}.
  for (size_t k = 0; k < rig.imus.size(); ++k) {
    const int sid = mj_name2id(m, mjOBJ_SITE, ImuSiteName(static_cast<int>(k)).c_str());
    SetSiteFrame(m, sid, rig.imus[k].position_m, rig.imus[k].R_m_i);
  }
  return mj;
}

std::vector<ImuSpec> ReadModelImus(const std::string& file) {
  MujocoModel mj = MujocoModel::FromFile(file);
  const mjModel* m = mj.model();
  const int n = CheckImuSites(m, 0, file);
  CheckImuSites(m, n, file);
  std::vector<ImuSpec> imus;
  for (int k = 0; k < n; ++k) {
    const int sid = mj_name2id(m, mjOBJ_SITE, ImuSiteName(k).c_str());
    ImuSpec s;
    s.name = ImuSiteName(k);
    s.position_m = Eigen::Vector3d(m->site_pos[3 * sid], m->site_pos[3 * sid + 1], m->site_pos[3 * sid + 2]);
    const mjtNum* q = m->site_quat + 4 * sid;
    s.R_m_i = Eigen::Quaterniond(q[0], q[1], q[2], q[3]).normalized().toRotationMatrix();
    imus.push_back(s);
  }
  return imus;
}

}  // namespace bacsim::sim
