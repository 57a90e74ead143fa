cmake_minimum_required(VERSION 3.18)
project(bacsim VERSION 0.1.0 LANGUAGES C CXX)

# bacsim: simulation-based validation harness for multi-gyroscope orientation fusion.
# fusion/, data/, noise/ and the CLI's subcommands on recorded data (calibrate, fuse, sync, compare,
# evaluate, summarize) build without MuJoCo or GL; BACSIM_WITH_SIM adds sim/, the runner and the
# simulating subcommands.
option(BACSIM_WITH_SIM "Build the MuJoCo/OSMesa/AprilTag simulator and the experiment runner" ON)
option(BACSIM_BUILD_TESTS "Build the GoogleTest suites" ON)
option(BACSIM_BUILD_BENCHMARKS "Build the Google Benchmark programs" ON)
option(BACSIM_BUILD_FUZZ "Build the libFuzzer targets in fuzz/ (clang; see scripts/fuzz.sh)" OFF)
option(BACSIM_PYTHON "Build the Python module bacsim (pybind11; skipped with a warning without it)" ON)

if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()
set(CMAKE_CXX_STANDARD 17)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_POSITION_INDEPENDENT_CODE ON)
list(APPEND CMAKE_MODULE_PATH ${CMAKE_CURRENT_SOURCE_DIR}/cmake)
include(BacsimHelpers)
include(GNUInstallDirs)

find_package(Eigen3 3.3 CONFIG REQUIRED)
find_package(Ceres CONFIG REQUIRED)
find_package(yaml-cpp CONFIG REQUIRED)
find_package(CLI11 CONFIG REQUIRED)

add_subdirectory(core)
add_subdirectory(fusion)
add_subdirectory(data)
add_subdirectory(noise)
add_subdirectory(sim/params)
add_subdirectory(experiments/scenario)
add_subdirectory(experiments/results)
add_subdirectory(pipeline)
if(BACSIM_WITH_SIM)
  find_package(mujoco CONFIG REQUIRED)
  find_package(apriltag CONFIG REQUIRED)
  find_package(PkgConfig REQUIRED)
  pkg_check_modules(OSMESA REQUIRED IMPORTED_TARGET osmesa)
  find_package(PNG REQUIRED)
  add_subdirectory(models)
  add_subdirectory(sim)
  add_subdirectory(experiments)
endif()
add_subdirectory(experiments/cli)
# After the command line: bacsim_with_examples links its bacsim_cli library.
add_subdirectory(examples)
if(BACSIM_PYTHON)
  add_subdirectory(python)
endif()

if(BACSIM_BUILD_TESTS)
  enable_testing()
  find_package(GTest CONFIG REQUIRED)
  include(GoogleTest)
  add_subdirectory(tests)
endif()
if(BACSIM_BUILD_BENCHMARKS)
  find_package(benchmark CONFIG REQUIRED)
  add_subdirectory(bench)
endif()
if(BACSIM_BUILD_FUZZ)
  add_subdirectory(fuzz)
endif()

# Exported package: find_package(bacsim) gives bacsim::core, bacsim::fusion, bacsim::data, bacsim::noise, bacsim::scenario, bacsim::results and bacsim::pipeline.
include(CMakePackageConfigHelpers)
install(EXPORT bacsimTargets NAMESPACE bacsim:: DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bacsim)
configure_package_config_file(cmake/bacsimConfig.cmake.in
  ${CMAKE_CURRENT_BINARY_DIR}/bacsimConfig.cmake
  INSTALL_DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bacsim)
write_basic_package_version_file(${CMAKE_CURRENT_BINARY_DIR}/bacsimConfigVersion.cmake
  COMPATIBILITY SameMinorVersion)
install(FILES ${CMAKE_CURRENT_BINARY_DIR}/bacsimConfig.cmake
  ${CMAKE_CURRENT_BINARY_DIR}/bacsimConfigVersion.cmake
  DESTINATION ${CMAKE_INSTALL_LIBDIR}/cmake/bacsim)
