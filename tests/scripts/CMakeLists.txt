# scripts/function_lengths.py (no function over 80 lines) on its fixture; needs only python3.
add_test(NAME function_lengths
  COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/test_function_lengths.py)
set_tests_properties(function_lengths PROPERTIES LABELS "unit;scripts" TIMEOUT 60)
