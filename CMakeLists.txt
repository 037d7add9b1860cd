cmake_minimum_required(VERSION 3.22)
# ITK's CMake config runs a C compile check for HDF5, so C is enabled as well as CXX.
project(vcnav VERSION 0.1.0 LANGUAGES C CXX)

set(CMAKE_CXX_STANDARD 20)
set(CMAKE_CXX_STANDARD_REQUIRED ON)
set(CMAKE_CXX_EXTENSIONS OFF)
set(CMAKE_EXPORT_COMPILE_COMMANDS ON)
if(NOT CMAKE_BUILD_TYPE AND NOT CMAKE_CONFIGURATION_TYPES)
  set(CMAKE_BUILD_TYPE Release CACHE STRING "Build type" FORCE)
endif()

option(VCNAV_BUILD_TESTS "Build the unit and integration tests" ON)
option(VCNAV_BUILD_GUI "Build the Qt desktop application" ON)
option(VCNAV_BUILD_BENCHMARKS "Build the Google Benchmark programs (opt-in)" OFF)
option(VCNAV_BUILD_FUZZERS "Build the libFuzzer targets (needs clang)" OFF)
option(VCNAV_WERROR "Treat warnings as errors on vcnav's own targets" ON)
option(VCNAV_SANITIZE "Build with address and undefined-behaviour sanitizers" OFF)
option(VCNAV_TSAN "Build the ITK-free modules and their tests with ThreadSanitizer (needs clang)" OFF)

find_program(CCACHE_PROGRAM ccache)
if(CCACHE_PROGRAM)
  set(CMAKE_CXX_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
  set(CMAKE_C_COMPILER_LAUNCHER ${CCACHE_PROGRAM})
endif()

include(cmake/VcnavTargets.cmake)

find_package(OpenMP REQUIRED COMPONENTS CXX)
find_package(glm REQUIRED)
find_package(Threads REQUIRED)

if(VCNAV_SANITIZE)
  add_compile_options(-fsanitize=address,undefined -fno-omit-frame-pointer -fno-sanitize-recover=undefined)
  add_link_options(-fsanitize=address,undefined)
  # The renderer checks every value it reuses instead of computing it again against a fresh
  # computation, bit for bit: the sample the AVX2 approach hands the scalar march
  # (checkApproachStop), the AVX2 approach's cell in every step (against locate()) and the
  # gradient's kept corner differences (gradientAt).
  add_compile_definitions(VCNAV_CHECK_REUSED_VALUES)
endif()
if(VCNAV_TSAN)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    # Clang's OpenMP runtime reports its barriers and tasks to ThreadSanitizer (through the
    # Archer tool); GCC's libgomp does not, and every parallel loop would read as a race.
    message(FATAL_ERROR "VCNAV_TSAN needs clang (libomp with Archer): configure with CXX=clang++")
  endif()
  if(VCNAV_SANITIZE OR VCNAV_BUILD_FUZZERS)
    message(FATAL_ERROR "VCNAV_TSAN cannot be combined with VCNAV_SANITIZE or VCNAV_BUILD_FUZZERS")
  endif()
  add_compile_options(-fsanitize=thread -fno-omit-frame-pointer)
  add_link_options(-fsanitize=thread)
endif()
if(VCNAV_BUILD_FUZZERS)
  if(NOT CMAKE_CXX_COMPILER_ID STREQUAL "Clang")
    message(FATAL_ERROR "VCNAV_BUILD_FUZZERS needs clang (libFuzzer): configure with CXX=clang++")
  endif()
  # Coverage instrumentation for everything the fuzzers link; the fuzzer targets add the driver.
  add_compile_options(-fsanitize=fuzzer-no-link)
endif()

add_subdirectory(engine)
add_subdirectory(camera)
add_subdirectory(io)
if(VCNAV_BUILD_FUZZERS)
  # The fuzzing build (clang) holds only the ITK-free parsers and their fuzz targets.
  enable_testing()
  add_subdirectory(tests/fuzz)
  return()
endif()
if(VCNAV_TSAN)
  # The ThreadSanitizer build (clang) holds the ITK-free modules and their threaded tests.
  enable_testing()
  add_subdirectory(tests/tsan)
  return()
endif()
add_subdirectory(app)

if(VCNAV_BUILD_TESTS)
  enable_testing()
  add_subdirectory(tests)
endif()
