# bacsim::fusion - the fusion core: gyro model, integration, AVE, BAC, open loop,
# calibration (stages A and B, Ceres), stage C and the per-track stage B + C pipeline.
# Needs bacsim::core (SO(3), number text), Eigen and Ceres only.
bacsim_add_library(fusion
  SOURCES
    src/gyro_model.cc
    src/integration.cc
    src/estimators.cc
    src/open_loop.cc
    src/stage_c.cc
    src/track_fusion.cc
    src/online_bac.cc
    src/hybrid.cc
    src/baselines.cc
    src/streaming.cc
    src/estimator_registry.cc
    src/calibration_costs.cc
    src/calibration.cc
    src/stage_a_sandwich.cc
    src/stage_a_nees.cc
  PUBLIC_DEPS bacsim::core Eigen3::Eigen
  PRIVATE_DEPS Ceres::ceres)
install(TARGETS bacsim_fusion EXPORT bacsimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
