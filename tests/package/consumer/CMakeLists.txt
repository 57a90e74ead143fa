# A separate project using an installed bacsim: find_package(bacsim) -> bacsim::fusion, bacsim::data, bacsim::pipeline.
cmake_minimum_required(VERSION 3.18)
project(bacsim_consumer LANGUAGES CXX)
set(CMAKE_CXX_STANDARD 17)
find_package(bacsim CONFIG REQUIRED)
add_executable(consumer main.cc)
target_link_libraries(consumer PRIVATE bacsim::fusion)
add_executable(fuse_dataset fuse_dataset.cc)
target_link_libraries(fuse_dataset PRIVATE bacsim::pipeline bacsim::data bacsim::fusion)
