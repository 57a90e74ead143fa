# The regression suite: `ctest -L regression` runs the golden scenarios and compares their
# summaries with the stored ones (check_golden.py says what must match and how to refresh).
if(TARGET bacsim)
  add_test(NAME regression_golden
           COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_golden.py --bacsim $<TARGET_FILE:bacsim>)
  set_tests_properties(regression_golden PROPERTIES LABELS regression TIMEOUT 1200)
endif()
if(TARGET bacsim_with_examples)
  add_test(NAME e2e_compare_and_plugin
           COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_compare_and_plugin.py
                   $<TARGET_FILE:bacsim_with_examples>)
  set_tests_properties(e2e_compare_and_plugin PROPERTIES LABELS e2e TIMEOUT 1800)
endif()
if(TARGET bacsim)
  # Online BAC through the streaming interface equals batch BAC end to end (replay criterion); the
  # literature's baselines are in every run's outputs (docs/baselines.md).
  add_test(NAME golden_bac_online_equals_bac
           COMMAND ${BACSIM_PYTHON3} ${CMAKE_CURRENT_SOURCE_DIR}/check_bac_online.py $<TARGET_FILE:bacsim>
                   ${CMAKE_CURRENT_SOURCE_DIR})
  set_tests_properties(golden_bac_online_equals_bac PROPERTIES LABELS "e2e;baselines" TIMEOUT 600)
endif()
