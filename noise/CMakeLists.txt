# bacsim::noise - IMU error models (white noise, biases, C, nonlinearity, g-sensitivity,
# temperature, quantisation, saturation, non-stationary per-axis systematic errors), seeded random
# streams and the Allan deviation. Needs Eigen and the fusion core's maths only.
bacsim_add_library(noise
  SOURCES
    src/imu_error_params.cc
    src/gyro_simulator.cc
    src/accel_simulator.cc
    src/measure_track.cc
    src/allan.cc
  PUBLIC_DEPS bacsim::core bacsim::fusion Eigen3::Eigen)
install(TARGETS bacsim_noise EXPORT bacsimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
