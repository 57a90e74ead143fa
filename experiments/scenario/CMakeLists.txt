# bacsim::scenario - scenario files (strict YAML reader, resolved writer) and static IMU
# recordings, with the typed protocol they hold (protocol.h). Builds without the simulator: of
# it, it needs only the plain parameter structs (bacsim::sim_params, sim/params/).
bacsim_add_library(scenario
  SOURCES
    src/strict_yaml.cc
    src/scenario.cc
    src/static_noise.cc
  PUBLIC_DEPS bacsim::noise bacsim::fusion bacsim::data bacsim::sim_params yaml-cpp Eigen3::Eigen)
install(TARGETS bacsim_scenario EXPORT bacsimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
