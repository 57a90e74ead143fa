# bacsim::runner - the Monte Carlo runner (stage A, the tracks, sweeps) on the simulator. The run
# folder, its summary and `evaluate` are in bacsim::results, which builds without it.
bacsim_add_library(runner
  SOURCES
    src/sim_worker.cc
    src/calibration_stage.cc
    src/track_stage.cc
    src/truth_cache.cc
    src/runner.cc
    src/sweep.cc
  PUBLIC_DEPS bacsim::fusion bacsim::data bacsim::pipeline bacsim::results bacsim::scenario bacsim::sim Eigen3::Eigen
  PRIVATE_DEPS yaml-cpp)
