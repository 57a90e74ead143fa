# bacsim::results - statistics (Wilcoxon signed-rank, bootstrap CIs, Holm), the result files of an
# experiment (per-track CSV, summary JSON), the paired comparison of two runs (compare.h), the run
# folder (run_folder.h, method_failures.h) and its summary from the tracks it holds
# (summarize.h), a sweep's grid and tables (sweep_grid.h), sequential looks and power.
# Builds without the simulator; the protocol that produces these files is bacsim::pipeline's.
bacsim_add_library(results
  SOURCES
    src/stats.cc
    src/summary.cc
    src/stage_b_fit.cc
    src/results_io.cc
    src/compare.cc
    src/method_failures.cc
    src/run_folder.cc
    src/summarize.cc
    src/sequential.cc
    src/power.cc
    src/sweep_grid.cc
  PUBLIC_DEPS bacsim::core bacsim::data bacsim::fusion bacsim::scenario
  PRIVATE_DEPS bacsim::noise yaml-cpp)
install(TARGETS bacsim_results EXPORT bacsimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
target_compile_definitions(bacsim_results PRIVATE
  BACSIM_VERSION="${PROJECT_VERSION}")

# The report generator needs Debian's python3 with numpy and matplotlib; a python3 first on PATH
# (pyenv, venv) may lack them, so take the first candidate that imports both.
if(NOT BACSIM_PYTHON3)
  find_program(_bacsim_path_python3 python3)
  foreach(candidate /usr/bin/python3 ${_bacsim_path_python3})
    if(EXISTS ${candidate})
      execute_process(COMMAND ${candidate} -c "import numpy, matplotlib"
        RESULT_VARIABLE _bacsim_py_rc OUTPUT_QUIET ERROR_QUIET)
      if(_bacsim_py_rc EQUAL 0)
        set(BACSIM_PYTHON3 ${candidate} CACHE FILEPATH "python3 with numpy and matplotlib (reports)")
        break()
      endif()
    endif()
  endforeach()
  if(NOT BACSIM_PYTHON3)
    message(WARNING "No python3 with numpy and matplotlib found: reports cannot be drawn "
                    "(install python3-numpy python3-matplotlib)")
    set(BACSIM_PYTHON3 python3 CACHE FILEPATH "python3 with numpy and matplotlib (reports)")
  endif()
endif()
set(BACSIM_REPORT_SCRIPT ${PROJECT_SOURCE_DIR}/experiments/report/make_report.py
    CACHE INTERNAL "The report generator")
