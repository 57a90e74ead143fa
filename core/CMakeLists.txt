# bacsim::core - the bottom room: SO(3), the one number formatter, text and atomic files (hashing),
# the one JSON writer and reader, the one CSV reader, the one bounded parallel-for, the one median
# and quantile. Nothing in it knows IMUs. Needs Eigen and nlohmann-json (json.h exposes
# nlohmann::ordered_json, so both are public dependencies).
bacsim_add_library(core
  SOURCES
    src/so3.cc
    src/number_text.cc
    src/text_io.cc
    src/json.cc
    src/csv.cc
    src/parallel_for.cc
    src/quantile.cc
  PUBLIC_DEPS Eigen3::Eigen nlohmann_json::nlohmann_json)
install(TARGETS bacsim_core EXPORT bacsimTargets
  ARCHIVE DESTINATION ${CMAKE_INSTALL_LIBDIR} LIBRARY DESTINATION ${CMAKE_INSTALL_LIBDIR})
install(DIRECTORY include/ DESTINATION ${CMAKE_INSTALL_INCLUDEDIR})
