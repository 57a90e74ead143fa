# The `bacsim` command line: one file per subcommand, all work in the libraries. The dataset
# subcommands (calibrate, fuse, sync, compare), `evaluate` (a real recording) and `summarize` (a
# run or sweep folder) need data + fusion + results only and build without the simulator; the
# simulating ones (run, simulate, sweep, noise) come with BACSIM_WITH_SIM. Nothing the first set
# links loads MuJoCo, OSMesa or AprilTag.
set(BACSIM_CLI_COMMANDS calibrate fuse sync compare evaluate summarize)
set(BACSIM_CLI_LIBS bacsim::results bacsim::data bacsim::fusion bacsim::scenario CLI11::CLI11)
if(BACSIM_WITH_SIM)
  list(APPEND BACSIM_CLI_COMMANDS run noise simulate sweep)
  list(APPEND BACSIM_CLI_LIBS bacsim::runner bacsim::sim)
endif()
set(BACSIM_CLI_SOURCES main.cc commands.cc programs.cc run_output.cc)
foreach(cmd ${BACSIM_CLI_COMMANDS})
  list(APPEND BACSIM_CLI_SOURCES cmd_${cmd}.cc)
  string(TOUPPER ${cmd} CMD)
  list(APPEND BACSIM_CLI_DEFS BACSIM_HAVE_CMD_${CMD})
endforeach()
add_executable(bacsim ${BACSIM_CLI_SOURCES})
set_target_properties(bacsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/experiments)
target_link_libraries(bacsim PRIVATE ${BACSIM_CLI_LIBS})
target_compile_definitions(bacsim PRIVATE BACSIM_VERSION="${PROJECT_VERSION}" BACSIM_PYTHON3="${BACSIM_PYTHON3}"
  ${BACSIM_CLI_DEFS})
# Plug-in estimators (fusion/include/bacsim/fusion/estimator_registry.h): -DBACSIM_PLUGINS=a.cc;b.cc
set(BACSIM_PLUGINS "" CACHE STRING "C++ files of plug-in estimators compiled into bacsim")
target_sources(bacsim PRIVATE ${BACSIM_PLUGINS})
bacsim_set_warnings(bacsim)

# The data the command line finds relative to itself (programs.h, DataDir): the shipped scenarios
# and the report scripts in <prefix>/share/bacsim, copied to <build>/share/bacsim for the build
# tree's experiments/bacsim.
set(BACSIM_DATA_SOURCES ${PROJECT_SOURCE_DIR}/experiments/scenarios ${PROJECT_SOURCE_DIR}/experiments/report)
add_custom_target(bacsim_share ALL
  COMMAND ${CMAKE_COMMAND} -E make_directory ${PROJECT_BINARY_DIR}/share/bacsim
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${PROJECT_SOURCE_DIR}/experiments/scenarios
          ${PROJECT_BINARY_DIR}/share/bacsim/scenarios
  COMMAND ${CMAKE_COMMAND} -E copy_directory ${PROJECT_SOURCE_DIR}/experiments/report
          ${PROJECT_BINARY_DIR}/share/bacsim/report
  COMMENT "bacsim data (scenarios, report scripts) into share/bacsim")
add_dependencies(bacsim bacsim_share)
install(TARGETS bacsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/experiments/scenarios ${PROJECT_SOURCE_DIR}/experiments/report
  DESTINATION ${CMAKE_INSTALL_DATADIR}/bacsim PATTERN "__pycache__" EXCLUDE)
