# The Python module's tests (pytest), run against the build tree's module (PYTHONPATH).
set(_bacsim_py_env PYTHONPATH=${BACSIM_PYTHON_DIR} BACSIM_SOURCE_DIR=${PROJECT_SOURCE_DIR} PYTHONDONTWRITEBYTECODE=1)
add_test(NAME python_fusion
  COMMAND ${BACSIM_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_fusion.py)
set_tests_properties(python_fusion PROPERTIES LABELS "python;unit" TIMEOUT 120 ENVIRONMENT "${_bacsim_py_env}")
bacsim_unit_test_needs(_bacsim)
# Recordings read through the formats (data/recording_source.h) from Python.
add_test(NAME python_recordings
  COMMAND ${BACSIM_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_recordings.py
          --basetemp=${CMAKE_CURRENT_BINARY_DIR}/recordings)
set_tests_properties(python_recordings PROPERTIES LABELS "python;unit;formats" TIMEOUT 120 ENVIRONMENT "${_bacsim_py_env}")
if(TARGET bacsim AND BACSIM_WITH_SIM)
  add_test(NAME python_runs
    COMMAND ${BACSIM_PYTHON3} -m pytest -q -p no:cacheprovider ${CMAKE_CURRENT_SOURCE_DIR}/test_runs.py
            --basetemp=${CMAKE_CURRENT_BINARY_DIR}/runs)
  set_tests_properties(python_runs PROPERTIES LABELS "python;e2e" TIMEOUT 600
    ENVIRONMENT "${_bacsim_py_env};BACSIM=$<TARGET_FILE:bacsim>")
endif()
