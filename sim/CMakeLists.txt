# bacsim::sim - MuJoCo rig, hand-held motion, IMU sampling, off-screen camera, AprilTag board
# pose, time sync and the EuRoC/ASL dataset writer/reader. One source per line.
bacsim_add_library(sim
  SOURCES
    src/mujoco_model.cc
    src/rig_spec.cc
    src/rig_model.cc
    src/motion.cc
    src/driver.cc
    src/time_sync.cc
    src/recording.cc
    src/dataset.cc
    src/tag_board.cc
    src/render.cc
    src/camera.cc
    src/board_pose.cc
    src/camera_reference.cc
  PUBLIC_DEPS
    bacsim::fusion
    bacsim::noise
    Eigen3::Eigen
  PRIVATE_DEPS
    mujoco::mujoco
    PkgConfig::OSMESA
    apriltag::apriltag
    apriltag::apriltag-utils
    PNG::PNG
    yaml-cpp)
