# find_package(bacsim) from an install tree, in a separate CMake project.
# Both tests configure and build whole trees. package_sim_off timed out at 600 s whenever other
# jobs shared the 2 cores (its SIM=OFF tree is a second build of every library and the CLI):
# 648 s with a load average of 10, package_find_bacsim 29 s (2026-12-24, the timeouts below);
# their timeouts are what a cold cache on a loaded 2-core machine needs, and the suite's
# --timeout 600 does not cut them (a test's own TIMEOUT wins).
add_test(NAME package_find_bacsim
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_package.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(package_find_bacsim PROPERTIES TIMEOUT 1200 LABELS "package;e2e")
# The same from a -DBACSIM_WITH_SIM=OFF build and install, on a dataset this build simulates.
if(BACSIM_WITH_SIM)
  add_test(NAME package_sim_off
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_package_sim_off.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(package_sim_off PROPERTIES TIMEOUT 2400 LABELS "package;e2e")
endif()
