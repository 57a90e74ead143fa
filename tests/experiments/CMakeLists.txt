bacsim_add_test(test_runner test_runner.cc LIBS bacsim::runner LABELS e2e)
bacsim_add_test(test_calibration_e2e test_calibration_e2e.cc LIBS bacsim::runner LABELS e2e)
bacsim_add_test(test_sweep test_sweep.cc LIBS bacsim::runner LABELS e2e)
add_test(NAME install_relocatable
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_relocatable PROPERTIES LABELS e2e TIMEOUT 300)
bacsim_add_test(test_frame_nees_e2e test_frame_nees_e2e.cc LIBS bacsim::runner bacsim::sim mujoco::mujoco LABELS e2e weighting)
# Stage A's NEES on rendered white calibration tracks of 60 s within 20 % of the dof (issue 21, point 3).
bacsim_add_test(test_stage_a_nees_e2e test_stage_a_nees_e2e.cc LIBS bacsim::runner bacsim::sim mujoco::mujoco LABELS e2e nees slow)
bacsim_add_test(test_imu_count_e2e test_imu_count_e2e.cc LIBS bacsim::runner LABELS e2e)
bacsim_add_test(test_truth_cache test_truth_cache.cc LIBS bacsim::runner)
bacsim_add_test(test_truth_cache_e2e test_truth_cache_e2e.cc LIBS bacsim::runner LABELS e2e)
# An independent reader (Python, written from the EuRoC, TUM and Kalibr format descriptions) loads
# what simulate and calibrate write.
add_test(NAME export_formats_independent_reader
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_export_formats.py $<TARGET_FILE:bacsim>
          ${PROJECT_SOURCE_DIR}/experiments/scenarios ${CMAKE_CURRENT_BINARY_DIR}/export_formats)
set_tests_properties(export_formats_independent_reader PROPERTIES LABELS "e2e" TIMEOUT 600)
bacsim_add_test(test_evaluate_e2e test_evaluate_e2e.cc LIBS bacsim::runner LABELS e2e)
bacsim_add_test(test_evaluate test_evaluate.cc LIBS bacsim::runner)
bacsim_add_test(test_plugins test_plugins.cc LIBS bacsim::runner)
bacsim_add_test(test_compare test_compare.cc LIBS bacsim::runner)
bacsim_add_test(test_sessions_e2e test_sessions_e2e.cc LIBS bacsim::runner LABELS e2e)
# Kalibr's reading rules (restated in kalibr_rules.py) on simulate's Kalibr files, and export-kalibr
# discovered as Kalibr's bag creator discovers a folder.
add_test(NAME kalibr_export
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_kalibr_export.py $<TARGET_FILE:bacsim>
          ${PROJECT_SOURCE_DIR}/experiments/scenarios ${CMAKE_CURRENT_BINARY_DIR}/kalibr_export)
set_tests_properties(kalibr_export PROPERTIES LABELS "e2e;cli" TIMEOUT 300)
# `bacsim simulate` writes the runner's tracks: the IMU samples (gyro and accelerometer) and camera
# references of runner::Worker::Simulate, bit for bit, for a scored and the calibration track.
bacsim_add_test(test_simulate_same_track_e2e test_simulate_same_track_e2e.cc LIBS bacsim::runner LABELS e2e noise)
target_compile_definitions(test_simulate_same_track_e2e PRIVATE BACSIM_EXE="$<TARGET_FILE:bacsim>")
add_dependencies(test_simulate_same_track_e2e bacsim)
