# experiments: the Monte Carlo runner (bacsim::runner), with the simulator. The scenario parser
# (scenario/), the statistics and result files (results/), the protocol (pipeline/) and the
# `bacsim` command line (experiments/cli) build without it and are added by the top-level
# CMakeLists.
add_subdirectory(runner)
