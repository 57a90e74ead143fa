# bacsim::scenario - scenario files (strict YAML reader, resolved writer) and static IMU
# recordings. Builds without the simulator: it needs only the plain parameter headers of sim/
# (params.h) and experiments/ (protocol.h).
bacsim_add_library(scenario
  SOURCES
    src/strict_yaml.cc
    src/scenario.cc
    src/static_noise.cc
  PUBLIC_DEPS bacsim::noise bacsim::fusion bacsim::data yaml-cpp Eigen3::Eigen)
target_include_directories(bacsim_scenario PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/experiments/include>
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/sim/include>)
target_compile_definitions(bacsim_scenario PRIVATE
  BACSIM_SCENARIO_DIR="${PROJECT_SOURCE_DIR}/experiments/scenarios")
