# bacsim::sim_params - the simulator's plain parameter structs (rig geometry, motion, camera,
# screen: params.h), header-only and without MuJoCo. The scenario parser fills them, so they are
# part of both builds; the simulator (sim/) takes them.
add_library(bacsim_sim_params INTERFACE)
add_library(bacsim::sim_params ALIAS bacsim_sim_params)
set_target_properties(bacsim_sim_params PROPERTIES EXPORT_NAME sim_params)
target_include_directories(bacsim_sim_params INTERFACE $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
  $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
target_link_libraries(bacsim_sim_params INTERFACE Eigen3::Eigen)
install(TARGETS bacsim_sim_params EXPORT bacsimTargets)
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
