# The `bacsim` command line: one file per subcommand, all work in the libraries. The dataset
# subcommands (calibrate, fuse, sync, compare), `evaluate` (a real recording), `sessions` (a
# collection of them, pooled), `summarize` (a run or sweep folder) and `power` (a run folder) need data + fusion +
# results only and build without the simulator; the
# simulating ones (run, simulate, sweep, noise) come with BACSIM_WITH_SIM. Nothing the first set
# links loads MuJoCo, OSMesa or AprilTag.
set(BACSIM_CLI_COMMANDS calibrate fuse sync compare evaluate sessions summarize power export_kalibr)
set(BACSIM_CLI_LIBS bacsim::pipeline bacsim::results bacsim::data bacsim::fusion bacsim::scenario CLI11::CLI11)
if(BACSIM_WITH_SIM)
  list(APPEND BACSIM_CLI_COMMANDS run noise simulate sweep)
  list(APPEND BACSIM_CLI_LIBS bacsim::runner bacsim::sim)
endif()
# bacsim_cli: every subcommand and the shared option code, an object library so that each
# subcommand's self-registration (commands.h, RegisterSubcommand) is linked into every program
# that links it: bacsim and bacsim_with_examples (examples/). main.cc is each program's own.
set(BACSIM_CLI_SOURCES commands.cc programs.cc run_output.cc usage.cc fuse_online.cc)
foreach(cmd ${BACSIM_CLI_COMMANDS})
  list(APPEND BACSIM_CLI_SOURCES cmd_${cmd}.cc)
endforeach()
add_library(bacsim_cli OBJECT ${BACSIM_CLI_SOURCES})
target_include_directories(bacsim_cli PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(bacsim_cli PUBLIC ${BACSIM_CLI_LIBS})
target_compile_definitions(bacsim_cli PUBLIC BACSIM_VERSION="${PROJECT_VERSION}" BACSIM_PYTHON3="${BACSIM_PYTHON3}")
if(BACSIM_WITH_SIM)
  target_compile_definitions(bacsim_cli PRIVATE BACSIM_CLI_WITH_SIM)
endif()
bacsim_set_warnings(bacsim_cli)
add_executable(bacsim main.cc)
set_target_properties(bacsim PROPERTIES RUNTIME_OUTPUT_DIRECTORY ${PROJECT_BINARY_DIR}/experiments)
target_link_libraries(bacsim PRIVATE bacsim_cli)
# Plug-in estimators (fusion/include/bacsim/fusion/estimator_registry.h): -DBACSIM_PLUGINS=a.cc;b.cc
set(BACSIM_PLUGINS "" CACHE STRING "C++ files of plug-in estimators compiled into bacsim")
target_sources(bacsim PRIVATE ${BACSIM_PLUGINS})
bacsim_set_warnings(bacsim)

# The data the command line and the libraries find relative to the executable (data/data_dir.h):
# the shipped scenarios and the report scripts in <prefix>/share/bacsim, copied at configure time
# to <build>/share/bacsim for the build tree's programs (a changed or added file re-runs the
# configuration), as models/ is.
file(GLOB _bacsim_data_files CONFIGURE_DEPENDS RELATIVE ${PROJECT_SOURCE_DIR}/experiments
  ${PROJECT_SOURCE_DIR}/experiments/scenarios/*.yaml ${PROJECT_SOURCE_DIR}/experiments/scenarios/*.md
  ${PROJECT_SOURCE_DIR}/experiments/report/*.py)
foreach(f ${_bacsim_data_files})
  configure_file(${PROJECT_SOURCE_DIR}/experiments/${f} ${PROJECT_BINARY_DIR}/share/bacsim/${f} COPYONLY)
endforeach()
install(TARGETS bacsim RUNTIME DESTINATION ${CMAKE_INSTALL_BINDIR})
install(DIRECTORY ${PROJECT_SOURCE_DIR}/experiments/scenarios ${PROJECT_SOURCE_DIR}/experiments/report
  DESTINATION ${CMAKE_INSTALL_DATADIR}/bacsim PATTERN "__pycache__" EXCLUDE)
