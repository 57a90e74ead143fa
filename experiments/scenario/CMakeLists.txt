# bacsim::scenario - scenario files (strict YAML reader, resolved writer) and static IMU
# recordings, with the typed protocol they hold (protocol.h). Builds without the simulator: it
# needs only the plain parameter header of sim/ (params.h).
bacsim_add_library(scenario
  SOURCES
    src/strict_yaml.cc
    src/scenario.cc
    src/static_noise.cc
  PUBLIC_DEPS bacsim::noise bacsim::fusion bacsim::data yaml-cpp Eigen3::Eigen)
target_include_directories(bacsim_scenario PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sim/include>)
