// The rig as a scenario describes it (plain structs, no MuJoCo needed to include): N IMUs on a
// plate with the camera, the camera's parameters and the tag screen. experiments/ fills RigSpec
// from a scenario file; sim/ applies it to the rig's MJCF model (rig_model.h) and simulates it (driver.h).
//
// Frames (see tag_board.h): {W} world = board frame, {M} camera (Master) frame in the vision
// convention (x right, y down, z along the optical axis). The rig's MuJoCo body frame is {M}
// itself, so the body's xmat is R_w_m. {I_k} is IMU k's frame; R_m_i maps it into {M}.
#pragma once

#include <Eigen/Core>
#include <string>
#include <vector>

#include "bacsim/data/dataset.h"
#include "bacsim/noise/imu_error_params.h"
#include "bacsim/sim/params.h"

namespace bacsim::sim {

struct ImuSpec {
  std::string name;                                      // e.g. "imu0"; IMU k (0-based) rides site "imu<k>"
  Eigen::Matrix3d R_m_i = Eigen::Matrix3d::Identity();   // mounting, IMU frame -> {M}
  Eigen::Vector3d position_m = Eigen::Vector3d::Zero();  // [m] IMU origin in {M}
  noise::ImuErrorParams errors;                          // error model (default: ideal)
};

struct RigSpec {
  std::vector<ImuSpec> imus;
  CameraParams camera;
  ScreenParams screen;
  std::string model_file;  // MJCF of the rig (rig_model.h); empty = the shipped bacsim_rig.xml
};

// The paper's Fig. 1 rig: three IMUs a few degrees apart around the camera.
RigSpec DefaultRigSpec();

// Throws std::invalid_argument naming the IMU (index and name) when a mounting is not a rotation,
// a name is empty, repeated or not a valid MJCF name, or a value is not finite; and when the
// camera parameters are out of range (rate, resolution, fovy).
void ValidateRigSpec(const RigSpec& rig);

// What a dataset records of the rig: names, mountings, nominal C0, positions, and the pinhole
// intrinsics of the camera, f = (H/2) / tan(fovy/2), principal point at the image centre.
data::DatasetRig DatasetRigOf(const RigSpec& rig);

}  // namespace bacsim::sim
