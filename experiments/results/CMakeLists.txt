# bacsim::results - statistics (Wilcoxon signed-rank, bootstrap CIs, Holm), the result files of an
# experiment (per-track CSV, summary JSON), a fused track's scores (fuse.h), the paired
# comparison of two runs (compare.h), the run folder (run_folder.h, method_failures.h) and its
# summary from the tracks it holds (summarize.h), a sweep's grid and tables (sweep_grid.h), the
# paper's protocol on a recording (evaluate.h) and on a
# collection of sessions of recordings, pooled (sessions.h).
# Builds without the simulator: the runner (bacsim::runner) writes run and sweep folders through
# it, `bacsim summarize` (run and sweep folders) and `bacsim evaluate` need nothing else.
bacsim_add_library(results
  SOURCES
    src/stats.cc
    src/summary.cc
    src/results_io.cc
    src/fuse.cc
    src/compare.cc
    src/method_failures.cc
    src/run_folder.cc
    src/summarize.cc
    src/sequential.cc
    src/power.cc
    src/evaluate.cc
    src/evaluate_files.cc
    src/recording_sync.cc
    src/sessions.cc
    src/sweep_grid.cc
    src/online_fuse.cc
  PUBLIC_DEPS bacsim::core bacsim::data bacsim::fusion bacsim::scenario
  PRIVATE_DEPS bacsim::noise yaml-cpp)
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
