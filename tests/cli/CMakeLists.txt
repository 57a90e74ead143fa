# The bacsim CLI on bad input (exit status, message, nothing written); fast, so `unit`.
add_test(NAME cli_bad_input
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_cli_errors.py $<TARGET_FILE:bacsim>)
set_tests_properties(cli_bad_input PROPERTIES LABELS "unit;cli" TIMEOUT 600)
bacsim_unit_test_needs(bacsim)
