// MJCF of the rig in front of the tag screen, built from a RigSpec.
//
// Model contents (names are the contract with the renderer and the driver):
// - body "rig" with a free joint "rig_free": its frame is {M} (camera, vision convention), so
//   xmat of "rig" is R_w_m. A thin plate geom behind the camera, no collisions.
// - camera "cam0" at the body origin with MuJoCo's camera frame R_m_gl = diag(1, -1, -1), fovy from
//   CameraParams; <visual><global offwidth offheight/> = the camera resolution.
// - sites "imu0".."imu<N-1>" (RigSpec names) at position_m with orientation R_m_i; a gyro sensor
//   "gyro_<name>" on each. No sensornoise (noise/ adds noise).
// - static body "screen": a box whose +z face lies in z = 0 of {W}, showing the tag texture with
//   texrepeat 1 1 and emission 1 (image right = +x, image up = +y of {W}).
#pragma once

#include <string>

#include "bacsim/sim/rig_spec.h"
#include "bacsim/sim/tag_board.h"

namespace bacsim::sim {

inline constexpr const char* kRigBody = "rig";
inline constexpr const char* kRigJoint = "rig_free";
inline constexpr const char* kCamera = "cam0";
inline constexpr const char* kScreenBody = "screen";

struct ScreenModel {
  double width_m = 0.0;          // [m] screen face along x of {W} (TagBoard::width_m); 0 = from
                                 //     ScreenParams as rows x cols tags with gaps plus one gap
  double height_m = 0.0;         // [m] screen face along y of {W} (TagBoard::height_m)
  std::string texture_png;       // absolute path of the board image; empty = plain white screen
  double thickness_m = 0.01;     // [m] box depth below z = 0
  int offsamples = 0;            // off-screen MSAA samples (0: fastest; 4x MSAA costs 2-4x, same pose accuracy)
};

// MuJoCo's name of the gyro sensor on an IMU site.
std::string GyroSensorName(const std::string& imu_name);

// The screen showing `board`: writes the board's texture to texture_png (an absolute path is
// stored) with px_per_cell pixels per tag cell, sizes the face from the board.
ScreenModel MakeScreenModel(const TagBoard& board, const std::string& texture_png, int px_per_cell = 8);

// The MJCF text. Validates the rig (ValidateRigSpec) and the screen size first.
std::string BuildRigXml(const RigSpec& rig, const ScreenModel& screen);

}  // namespace bacsim::sim
