# libFuzzer targets for vcnav's own parsers (issue 8). Built only with clang and
# -DVCNAV_BUILD_FUZZERS=ON (the sanitize preset); each runs as a CTest test for a bounded time
# with the corpus committed in tests/fuzz/corpus/<name>/ as its seed inputs.
set(VCNAV_FUZZ_SECONDS 15 CACHE STRING "Seconds each fuzzer runs under CTest")
file(GLOB _fuzzers CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/fuzz_*.cpp)
foreach(_src ${_fuzzers})
  get_filename_component(_name ${_src} NAME_WE)
  string(REGEX REPLACE "^fuzz_" "" _short ${_name})
  add_executable(${_name} ${_src})
  target_link_libraries(${_name} PRIVATE vcnav_io_formats vcnav_engine)
  target_compile_options(${_name} PRIVATE -fsanitize=fuzzer)
  target_link_options(${_name} PRIVATE -fsanitize=fuzzer)
  set(_work ${CMAKE_CURRENT_BINARY_DIR}/corpus-${_short})
  file(MAKE_DIRECTORY ${_work})
  # The first folder receives new inputs; the committed corpus is only read.
  add_test(NAME fuzz.${_short}
           COMMAND ${_name} -max_total_time=${VCNAV_FUZZ_SECONDS} -rss_limit_mb=2048 -timeout=10
                   -print_final_stats=1 ${_work} ${CMAKE_CURRENT_SOURCE_DIR}/corpus/${_short})
  set_tests_properties(fuzz.${_short} PROPERTIES LABELS fuzz TIMEOUT 300)
endforeach()
