#include "bacsim/sim/rig_spec.h"

#include <cctype>
#include <cmath>
#include <set>
#include <stdexcept>

#include "bacsim/core/so3.h"

namespace bacsim::sim {

RigSpec DefaultRigSpec() {
  // Three IMUs mounted a few degrees apart around the camera, as in the paper's Fig. 1.
  constexpr double kDeg = M_PI / 180.0;
  RigSpec rig;
  const auto imu = [](const char* name, const Eigen::Matrix3d& R_m_i, const Eigen::Vector3d& p_m) {
    ImuSpec s;
    s.name = name;
    s.R_m_i = R_m_i;
    s.position_m = p_m;
    return s;
  };
  rig.imus = {
      imu("imu0", core::Rz(2.0 * kDeg) * core::Rx(-3.0 * kDeg), Eigen::Vector3d(-0.04, 0.02, -0.01)),
      imu("imu1", core::Ry(4.0 * kDeg) * core::Rz(-1.5 * kDeg), Eigen::Vector3d(0.04, 0.02, -0.01)),
      imu("imu2", core::Rx(2.5 * kDeg) * core::Ry(-3.5 * kDeg), Eigen::Vector3d(0.0, -0.03, -0.01)),
  };
  return rig;
}

namespace {
bool ValidName(const std::string& name) {
  if (name.empty()) return false;
  for (char c : name) {
    if (!(std::isalnum(static_cast<unsigned char>(c)) || c == '_' || c == '-')) return false;
  }
  return true;
}
}  // namespace

void ValidateRigSpec(const RigSpec& rig) {
  if (rig.imus.empty()) throw std::invalid_argument("rig: no IMUs");
  std::set<std::string> names;
  for (size_t k = 0; k < rig.imus.size(); ++k) {
    const ImuSpec& imu = rig.imus[k];
    const std::string who = "rig: imu " + std::to_string(k) + " ('" + imu.name + "')";
    if (!ValidName(imu.name)) throw std::invalid_argument(who + ": name must be [A-Za-z0-9_-]+");
    if (!names.insert(imu.name).second) throw std::invalid_argument(who + ": repeated name");
    if (!imu.R_m_i.allFinite() || !imu.position_m.allFinite()) {
      throw std::invalid_argument(who + ": non-finite mounting or position");
    }
    const double orth = (imu.R_m_i.transpose() * imu.R_m_i - Eigen::Matrix3d::Identity()).norm();
    if (orth > 1e-9 || imu.R_m_i.determinant() < 0.0) {
      throw std::invalid_argument(who + ": R_m_i is not a rotation (|R^T R - I| = " + std::to_string(orth) + ")");
    }
  }
  const CameraParams& c = rig.camera;
  if (!(c.rate_hz > 0.0) || !std::isfinite(c.rate_hz)) {
    throw std::invalid_argument("rig: camera rate_hz must be > 0");
  }
  if (c.width_px < 16 || c.height_px < 16 || c.width_px > 8192 || c.height_px > 8192) {
    throw std::invalid_argument("rig: camera resolution must be 16..8192 px");
  }
  if (!(c.fovy_deg > 1.0 && c.fovy_deg < 170.0)) {
    throw std::invalid_argument("rig: camera fovy_deg must be in (1, 170)");
  }
  if (!std::isfinite(c.time_offset_s)) throw std::invalid_argument("rig: camera time_offset_s");
  const ScreenParams& s = rig.screen;
  if (!(s.distance_m > 0.0) || !(s.tag_size_m > 0.0) || s.rows < 1 || s.cols < 1 || !(s.gap_m >= 0.0)) {
    throw std::invalid_argument("rig: screen distance_m, tag_size_m > 0, rows, cols >= 1, gap_m >= 0");
  }
}

data::DatasetRig DatasetRigOf(const RigSpec& rig) {
  data::DatasetRig out;
  for (const ImuSpec& imu : rig.imus) {
    data::DatasetImu d;
    d.name = imu.name;
    d.R_m_i = imu.R_m_i;
    d.C0 = imu.errors.C;
    d.position_m = imu.position_m;
    out.imus.push_back(d);
  }
  const CameraParams& c = rig.camera;
  const double f = 0.5 * c.height_px / std::tan(0.5 * c.fovy_deg * M_PI / 180.0);
  data::DatasetCamera& cam = out.camera;
  cam.width_px = c.width_px;
  cam.height_px = c.height_px;
  cam.fovy_deg = c.fovy_deg;
  cam.fx_px = f;
  cam.fy_px = f;
  cam.cx_px = 0.5 * c.width_px;
  cam.cy_px = 0.5 * c.height_px;
  cam.rate_hz = c.rate_hz;
  cam.time_offset_s = c.time_offset_s;
  cam.pixel_noise_sigma = c.pixel_noise_sigma;
  return out;
}

}  // namespace bacsim::sim
