# bacsim::pipeline - the paper's protocol, once, for every front end (the CLI's run, sweep,
# calibrate, fuse, evaluate and sessions, the Python module, the runner): stage A with its one
# noise-density precedence, covariance policy and check (stage_a.h), stages B and C on a track and
# its scores (fuse.h, fuse_dataset.h), the clocks of a recording and its evaluation in windows
# (evaluate.h), a collection of sessions pooled (sessions.h), and the streaming fusion of a
# recording (online_fuse.h). Builds without the simulator: the runner adds the simulated tracks.
bacsim_add_library(pipeline
  SOURCES
    src/stage_a.cc
    src/fuse.cc
    src/fuse_dataset.cc
    src/evaluate.cc
    src/evaluate_files.cc
    src/recording_sync.cc
    src/sessions.cc
    src/online_fuse.cc
    src/online_check.cc
  PUBLIC_DEPS bacsim::core bacsim::data bacsim::fusion bacsim::results bacsim::scenario
  PRIVATE_DEPS bacsim::noise yaml-cpp)
target_compile_definitions(bacsim_pipeline PRIVATE BACSIM_VERSION="${PROJECT_VERSION}")
install(TARGETS bacsim_pipeline EXPORT bacsimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
