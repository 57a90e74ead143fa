# find_package(bacsim) from an install tree, in a separate CMake project.
add_test(NAME package_find_bacsim
  COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/test_package.sh ${PROJECT_BINARY_DIR} ${PROJECT_SOURCE_DIR})
set_tests_properties(package_find_bacsim PROPERTIES TIMEOUT 300 LABELS "e2e")
