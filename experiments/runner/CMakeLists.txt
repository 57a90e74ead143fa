# bacsim::runner - stage C, stages B + C on one track (fuse), the Monte Carlo runner.
bacsim_add_library(runner
  SOURCES
    src/stage_c.cc
    src/fuse.cc
    src/method_failures.cc
    src/compare.cc
    src/runner.cc
    src/sweep.cc
  PUBLIC_DEPS bacsim::fusion bacsim::results bacsim::scenario bacsim::sim Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
target_include_directories(bacsim_runner PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/experiments/include>)
target_compile_definitions(bacsim_runner PRIVATE
  BACSIM_VERSION="${PROJECT_VERSION}"
  BACSIM_PYTHON3="${BACSIM_PYTHON3}"
  BACSIM_REPORT_SCRIPT="${BACSIM_REPORT_SCRIPT}"
  BACSIM_SWEEP_REPORT_SCRIPT="${PROJECT_SOURCE_DIR}/experiments/report/make_sweep_report.py")
