# bacsim::data - what a recording holds, without the simulator: the track, the EuRoC/ASL dataset
# writer/reader, the track-to-references conversion, camera-IMU time sync, the calibration files
# (calib.yaml and Kalibr's), where the shipped data is (data_dir.h).
# Needs Eigen, the fusion core's types and yaml-cpp; no MuJoCo, GL or AprilTag.
bacsim_add_library(data
  SOURCES
    src/dataset.cc
    src/calibration_io.cc
    src/data_dir.cc
    src/kalibr_export.cc
    src/recording.cc
    src/recording_source.cc
    src/bacsim_source.cc
    src/euroc_source.cc
    src/references.cc
    src/time_sync.cc
    src/stage_a_target.cc
  PUBLIC_DEPS
    bacsim::core
    bacsim::fusion
    Eigen3::Eigen
  PRIVATE_DEPS
    yaml-cpp)
install(TARGETS bacsim_data EXPORT bacsimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
