# libFuzzer targets (clang only; scripts/fuzz.sh configures them with -DBACSIM_BUILD_FUZZ=ON and
# the libraries built with -fsanitize=fuzzer-no-link,address,undefined). Each target feeds
# arbitrary bytes to one reader; the seed corpus is fuzz/corpus/<target>/.
foreach(target scenario calib_yaml text)
  add_executable(fuzz_${target} fuzz_${target}.cc)
  target_link_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  target_compile_options(fuzz_${target} PRIVATE -fsanitize=fuzzer)
  bacsim_set_warnings(fuzz_${target})
endforeach()
target_link_libraries(fuzz_scenario PRIVATE bacsim::scenario)
target_link_libraries(fuzz_calib_yaml PRIVATE bacsim::data)
target_link_libraries(fuzz_text PRIVATE bacsim::results bacsim::data)
