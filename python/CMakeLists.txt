# The Python module `bacsim`: the extension _bacsim (pybind11, bindings of fusion/ and
# results/) and the pure-Python package beside it (python/bacsim/). Both land in
# <build>/python/bacsim/, so PYTHONPATH=<build>/python imports the build tree's; installed to
# BACSIM_PYTHON_INSTALL_DIR/bacsim (Debian's dist-packages under the prefix).
execute_process(COMMAND ${BACSIM_PYTHON3} -c "import sysconfig; print(sysconfig.get_paths()['include'])"
  OUTPUT_VARIABLE _bacsim_py_include OUTPUT_STRIP_TRAILING_WHITESPACE RESULT_VARIABLE _bacsim_py_rc ERROR_QUIET)
if(NOT _bacsim_py_rc EQUAL 0 OR NOT EXISTS "${_bacsim_py_include}/Python.h")
  message(WARNING "BACSIM_PYTHON: no Python.h for ${BACSIM_PYTHON3} (install python3-dev): the Python module is not built")
  return()
endif()
set(PYTHON_EXECUTABLE ${BACSIM_PYTHON3} CACHE FILEPATH "python3 the module is built for")
find_package(pybind11 2.6 CONFIG QUIET)
if(NOT pybind11_FOUND)
  message(WARNING "BACSIM_PYTHON: pybind11 not found (install pybind11-dev): the Python module is not built")
  return()
endif()

pybind11_add_module(_bacsim src/module.cc src/fusion_bindings.cc src/online_bac_bindings.cc src/results_bindings.cc src/data_bindings.cc)
target_link_libraries(_bacsim PRIVATE bacsim::pipeline bacsim::results bacsim::data bacsim::fusion)
target_compile_definitions(_bacsim PRIVATE BACSIM_VERSION="${PROJECT_VERSION}")
set(BACSIM_PYTHON_DIR ${PROJECT_BINARY_DIR}/python CACHE INTERNAL "PYTHONPATH of the build tree's module")
set_target_properties(_bacsim PROPERTIES LIBRARY_OUTPUT_DIRECTORY ${BACSIM_PYTHON_DIR}/bacsim)
bacsim_set_warnings(_bacsim)
file(GLOB _bacsim_py_files CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/bacsim/*.py)
foreach(f ${_bacsim_py_files})
  get_filename_component(name ${f} NAME)
  configure_file(${f} ${BACSIM_PYTHON_DIR}/bacsim/${name} COPYONLY)
endforeach()

set(BACSIM_PYTHON_INSTALL_DIR lib/python3/dist-packages CACHE PATH
  "where the module is installed, relative to the prefix (Debian's dist-packages)")
install(TARGETS _bacsim LIBRARY DESTINATION ${BACSIM_PYTHON_INSTALL_DIR}/bacsim)
install(FILES ${_bacsim_py_files} DESTINATION ${BACSIM_PYTHON_INSTALL_DIR}/bacsim)
