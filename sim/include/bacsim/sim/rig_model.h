// The rig's MuJoCo model: the MJCF file models/bacsim_rig.xml (the hand-held rig in front of the
// tag screen, openable in MuJoCo's viewer) loaded and set to a RigSpec.
//
// The file is loaded as it is and the scenario is written into the compiled mjModel (MuJoCo 2.2
// has no model-editing API; a text template would leave a file no viewer can open): site_pos and
// site_quat of the IMU sites, cam_fovy, the off-screen buffer size, the rig's rest distance, the
// screen box's size, and the board texture (the PNG the file names, tag_board.png, is served from
// the scenario's board image through MuJoCo's virtual file system).
//
// Names are the contract with the renderer and the driver:
// - body "rig" with a free joint "rig_free": its frame is {M} (camera, vision convention), so
//   xmat of "rig" is R_w_m.
// - camera "cam0" at the body origin with MuJoCo's camera frame R_m_gl = diag(1, -1, -1).
// - sites "imu0", "imu1", ... on body "rig", one per IMU slot, each with a gyro sensor
//   "gyro_imuK"; IMU k of a RigSpec (0-based) is site "imu<k>", whatever its name. The shipped
//   file has 16 (an IMU array); a rig of N IMUs uses the first N, the others stay where the file
//   puts them and are not read. No sensornoise (noise/ adds noise).
// - static body "screen" with box geom "screen_face" whose +z face lies in z = 0 of {W}, material
//   "tagboard" with texture "tagboard" from file tag_board.png, texrepeat 1 1, emission 1 (image
//   right = +x, image up = +y of {W}).
#pragma once

#include <string>
#include <vector>

#include "bacsim/sim/mujoco_model.h"
#include "bacsim/sim/rig_spec.h"
#include "bacsim/sim/tag_board.h"

namespace bacsim::sim {

inline constexpr const char* kRigBody = "rig";
inline constexpr const char* kRigJoint = "rig_free";
inline constexpr const char* kCamera = "cam0";
inline constexpr const char* kScreenBody = "screen";
inline constexpr const char* kScreenGeom = "screen_face";
inline constexpr const char* kScreenTexture = "tagboard";
inline constexpr const char* kScreenTextureFile = "tag_board.png";
inline constexpr const char* kRigModelFile = "bacsim_rig.xml";

struct ScreenModel {
  double width_m = 0.0;       // [m] screen face along x of {W} (TagBoard::width_m); 0 = from
                              //     ScreenParams as rows x cols tags with gaps plus one gap
  double height_m = 0.0;      // [m] screen face along y of {W} (TagBoard::height_m)
  std::string texture_png;    // board image shown on the screen; empty = the one the model
                              //     file ships (the default 2 x 3 board)
  double thickness_m = 0.01;  // [m] box depth below z = 0
  int offsamples = 0;         // off-screen MSAA samples (0: fastest; 4x MSAA costs 2-4x, same pose accuracy)
};

// Site of IMU k (0-based): "imu<k>".
std::string ImuSiteName(int k);
// MuJoCo's name of the gyro sensor on an IMU site.
std::string GyroSensorName(const std::string& site_name);

// The folder of the shipped model files: `given` when not empty (it must hold kRigModelFile);
// else models/ of the data folder (data::FindDataDir: $BACSIM_DATA_DIR, or share/bacsim of the
// install or build tree, which gets a copy of models/ at configure time). Throws
// std::runtime_error listing the places looked at.
std::string ModelsDir(const std::string& given = "");
// The rig's model file: `given` when not empty, else ModelsDir()/kRigModelFile.
std::string RigModelFile(const std::string& given = "");

// The screen showing `board`: writes the board's texture to texture_png with px_per_cell pixels
// per tag cell, sizes the face from the board.
ScreenModel MakeScreenModel(const TagBoard& board, const std::string& texture_png, int px_per_cell = 8);

// Loads RigModelFile(rig.model_file) and applies the rig and the screen to it (see above).
// Validates the rig (ValidateRigSpec) and the screen size first. Throws std::runtime_error naming
// the file and what is missing when it does not load, names no IMU site, has fewer IMU sites than
// the rig has IMUs, lacks a gyro sensor on a used site, or lacks a named element above.
MujocoModel LoadRigModel(const RigSpec& rig, const ScreenModel& screen = {});

// The IMU sites of a model file as it places them (name = site name, R_m_i and position_m from the
// site's quat and pos, ideal error model): for a rig designed in MJCF. Throws as LoadRigModel.
std::vector<ImuSpec> ReadModelImus(const std::string& file);

}  // namespace bacsim::sim
