# The real Slurm test (label slurm): starts a single-node Slurm from Debian's packages itself.
add_test(NAME slurm_array_run
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_slurm.sh $<TARGET_FILE:bacsim> ${PROJECT_SOURCE_DIR})
set_tests_properties(slurm_array_run PROPERTIES LABELS "slurm;e2e" TIMEOUT 300 SKIP_RETURN_CODE 77
  RUN_SERIAL TRUE)
