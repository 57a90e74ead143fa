# find_package(bacsim) from an install tree, in a separate CMake project.
add_test(NAME package_find_bacsim
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_package.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(package_find_bacsim PROPERTIES TIMEOUT 300 LABELS "e2e")
# The same from a -DBACSIM_WITH_SIM=OFF build and install, on a dataset this build simulates.
if(BACSIM_WITH_SIM)
  add_test(NAME package_sim_off
    COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_package_sim_off.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
  set_tests_properties(package_sim_off PROPERTIES TIMEOUT 600 LABELS "package;e2e")
endif()
