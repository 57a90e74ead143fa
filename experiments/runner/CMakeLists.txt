# bacsim::runner - the Monte Carlo runner (stage A, the tracks, sweeps, evaluate).
bacsim_add_library(runner
  SOURCES
    src/parallel_for.cc
    src/run_folder.cc
    src/sim_worker.cc
    src/calibration_stage.cc
    src/track_stage.cc
    src/summarize.cc
    src/truth_cache.cc
    src/method_failures.cc
    src/runner.cc
    src/sweep.cc
    src/evaluate.cc
  PUBLIC_DEPS bacsim::fusion bacsim::data bacsim::results bacsim::scenario bacsim::sim Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
target_include_directories(bacsim_runner PUBLIC
  $<BUILD_INTERFACE:${PROJECT_SOURCE_DIR}/experiments/include>)
target_compile_definitions(bacsim_runner PRIVATE
  BACSIM_VERSION="${PROJECT_VERSION}")
