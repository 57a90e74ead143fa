# Warnings per target, never through global flags.
function(bacsim_set_warnings target)
  target_compile_options(${target} PRIVATE -Wall -Wextra -Wpedantic -Wno-unused-parameter)
  if(CMAKE_BUILD_TYPE STREQUAL "Debug")
    target_compile_definitions(${target} PRIVATE EIGEN_INITIALIZE_MATRICES_BY_NAN)
  endif()
endfunction()

# A library of one folder: bacsim_<name> with alias bacsim::<name>, headers in include/.
function(bacsim_add_library name)
  cmake_parse_arguments(ARG "" "" "SOURCES;PUBLIC_DEPS;PRIVATE_DEPS" ${ARGN})
  add_library(bacsim_${name} ${ARG_SOURCES})
  add_library(bacsim::${name} ALIAS bacsim_${name})
  set_target_properties(bacsim_${name} PROPERTIES EXPORT_NAME ${name})
  target_include_directories(bacsim_${name} PUBLIC
    $<BUILD_INTERFACE:${CMAKE_CURRENT_SOURCE_DIR}/include>
    $<INSTALL_INTERFACE:${CMAKE_INSTALL_INCLUDEDIR}>)
  target_link_libraries(bacsim_${name} PUBLIC ${ARG_PUBLIC_DEPS} PRIVATE ${ARG_PRIVATE_DEPS})
  bacsim_set_warnings(bacsim_${name})
endfunction()

# bacsim_add_test(name src... LIBS lib... [LABELS label...]): one GoogleTest binary, its tests
# registered in CTest with the labels given (default `unit`: fast, no rendering, no long runs).
# Labels in use: unit, e2e (whole pipelines, real MuJoCo/OSMesa/AprilTag/Ceres), slow.
function(bacsim_add_test name)
  cmake_parse_arguments(ARG "" "" "LIBS;LABELS" ${ARGN})
  if(NOT ARG_LABELS)
    set(ARG_LABELS unit)
  endif()
  add_executable(${name} ${ARG_UNPARSED_ARGUMENTS})
  target_link_libraries(${name} PRIVATE ${ARG_LIBS} GTest::gtest_main GTest::gmock)
  target_compile_definitions(${name} PRIVATE BACSIM_SOURCE_DIR="${PROJECT_SOURCE_DIR}")
  # The helpers every suite may share: #include "common/....h" (tests/common/).
  target_include_directories(${name} PRIVATE ${PROJECT_SOURCE_DIR}/tests)
  bacsim_set_warnings(${name})
  # gtest_discover_tests splits a list of labels into separate properties: it gets the first, and
  # with several a script included after the discovered tests sets them all (<name>_TESTS lists them).
  list(GET ARG_LABELS 0 first_label)
  gtest_discover_tests(${name} DISCOVERY_TIMEOUT 60 PROPERTIES TIMEOUT 300 LABELS "${first_label}")
  list(LENGTH ARG_LABELS n_labels)
  if(n_labels GREATER 1)
    set(script "${CMAKE_CURRENT_BINARY_DIR}/${name}_labels.cmake")
    file(WRITE "${script}" "foreach(t IN LISTS ${name}_TESTS)\n  set_tests_properties(\"\${t}\" PROPERTIES LABELS \"${ARG_LABELS}\")\nendforeach()\n")
    set_property(DIRECTORY APPEND PROPERTY TEST_INCLUDE_FILES "${script}")
  endif()
  if(unit IN_LIST ARG_LABELS)
    bacsim_unit_test_needs(${name})
  endif()
endfunction()

# `cmake --build B --target unit_tests` builds what `ctest -L unit` runs (scripts/sanitize.sh).
function(bacsim_unit_test_needs)
  if(NOT TARGET unit_tests)
    add_custom_target(unit_tests)
  endif()
  add_dependencies(unit_tests ${ARGN})
endfunction()
