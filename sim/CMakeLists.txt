# bacsim::sim - MuJoCo rig, hand-held motion, IMU sampling, off-screen camera, AprilTag board
# pose. Tracks and datasets are bacsim::data's. One source per line.
bacsim_add_library(sim
  SOURCES
    src/mujoco_model.cc
    src/rig_spec.cc
    src/rig_model.cc
    src/motion.cc
    src/driver.cc
    src/tag_board.cc
    src/render.cc
    src/camera.cc
    src/board_pose.cc
    src/tag_tracking.cc
    src/camera_reference.cc
  PUBLIC_DEPS
    bacsim::fusion
    bacsim::data
    bacsim::noise
    bacsim::sim_params
    Eigen3::Eigen
  PRIVATE_DEPS
    mujoco::mujoco
    PkgConfig::OSMESA
    apriltag::apriltag
    apriltag::apriltag-utils
    PNG::PNG
    yaml-cpp)
