# experiments: the Monte Carlo runner (bacsim::runner), with the simulator. The scenario parser
# (experiments/scenario), the statistics, result writers, run folders, summaries and `evaluate`
# (experiments/results) and the `bacsim` command line (experiments/cli) build without it and are
# added by the top-level CMakeLists.
add_subdirectory(runner)
