# ThreadSanitizer stage (scripts/test.sh, stage 4): the engine's unit tests (the renderer's
# modes on OpenMP threads, the preprocessing's parallel passes) and io's atomic output from
# several threads and a signal (test_atomic_concurrency.cpp), built with clang and
# -fsanitize=thread, run on several OpenMP threads with the Archer tool, through which libomp
# tells ThreadSanitizer about its barriers, reductions and tasks. Only the ITK-free modules:
# Debian's ITK headers accept GCC alone (io/CMakeLists.txt).
find_package(GTest REQUIRED)
include(GoogleTest)

# The Archer of the compiler's own LLVM (clang 14 on Debian 12) first.
string(REGEX MATCH "^[0-9]+" _llvm_major "${CMAKE_CXX_COMPILER_VERSION}")
find_library(VCNAV_ARCHER_LIBRARY NAMES archer libarcher.so
             HINTS /usr/lib/llvm-${_llvm_major}/lib
             PATHS /usr/lib/llvm-14/lib /usr/lib/llvm-15/lib /usr/lib/llvm-16/lib)
if(NOT VCNAV_ARCHER_LIBRARY)
  message(FATAL_ERROR "VCNAV_TSAN: libarcher.so (libomp-dev) not found; without it every OpenMP "
                      "region would be reported as a race")
endif()

set(_support ${CMAKE_CURRENT_SOURCE_DIR}/../support)
add_library(vcnav_tsan_support STATIC ${_support}/support.cpp)
target_include_directories(vcnav_tsan_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(vcnav_tsan_support PUBLIC vcnav_engine GTest::gtest)
# The engine's tests use neither the real CT data nor the CLI; support.cpp needs both names.
target_compile_definitions(vcnav_tsan_support PUBLIC
  VCNAV_SHARED_DATA_DIR="${PROJECT_SOURCE_DIR}/../shared/data" VCNAV_CLI_PATH="")

# The engine's tests, and the io tests that run threads on the ITK-free part of io.
file(GLOB _engine_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/../engine/*.cpp)
set(_io_srcs ${CMAKE_CURRENT_SOURCE_DIR}/../io/test_atomic_concurrency.cpp)
foreach(_t engine io)
  add_executable(test_${_t}_tsan ${_${_t}_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/tsan_defaults.cpp)
  # Archer linked in (nothing references it, hence --no-as-needed): the OpenMP runtime finds its
  # ompt_start_tool at start-up without OMP_TOOL_LIBRARIES.
  target_link_libraries(test_${_t}_tsan PRIVATE vcnav_tsan_support GTest::gtest_main
                        -Wl,--no-as-needed ${VCNAV_ARCHER_LIBRARY} -Wl,--as-needed)
  # DISCOVERY_TIMEOUT is gtest_discover_tests' own keyword: before PROPERTIES, or it ends their
  # list. The environment the tests need they set themselves (tsan_defaults.cpp).
  gtest_discover_tests(test_${_t}_tsan TEST_PREFIX tsan. DISCOVERY_TIMEOUT 120
    PROPERTIES LABELS tsan TIMEOUT 900)
endforeach()
target_link_libraries(test_io_tsan PRIVATE vcnav_io_formats)
