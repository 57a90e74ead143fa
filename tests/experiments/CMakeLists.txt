bacsim_add_test(test_runner test_runner.cc LIBS bacsim::runner LABELS e2e)
bacsim_add_test(test_calibration_e2e test_calibration_e2e.cc LIBS bacsim::runner LABELS e2e)
bacsim_add_test(test_sweep test_sweep.cc LIBS bacsim::runner LABELS e2e)
bacsim_add_test(test_run_folder test_run_folder.cc LIBS bacsim::runner)
add_test(NAME install_relocatable
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_install.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(install_relocatable PROPERTIES LABELS e2e TIMEOUT 300)
