# Example plug-in estimators: bacsim_with_examples is the bacsim command line (the bacsim_cli
# library, experiments/cli) with them compiled in, plus any -DBACSIM_PLUGINS files bacsim has.
if(TARGET bacsim_cli)
  add_executable(bacsim_with_examples ${PROJECT_SOURCE_DIR}/experiments/cli/main.cc best_imu_estimator.cc
    ${BACSIM_PLUGINS})
  target_link_libraries(bacsim_with_examples PRIVATE bacsim_cli)
  bacsim_set_warnings(bacsim_with_examples)
endif()
