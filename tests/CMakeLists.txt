find_package(GTest REQUIRED)
include(GoogleTest)

set(VCNAV_SHARED_DATA_DIR "${PROJECT_SOURCE_DIR}/../shared/data" CACHE PATH
    "Real CT data beside the project (tests that need it skip when absent)")

# tests/support: helpers shared by the unit tests (temporary folders, small generated scenes).
file(GLOB _support_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/support/*.cpp)
add_library(vcnav_test_support STATIC ${_support_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/support/support.hpp)
target_include_directories(vcnav_test_support PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vcnav_test_support PUBLIC vcnav_engine GTest::gtest)
target_compile_definitions(vcnav_test_support PUBLIC
  VCNAV_SHARED_DATA_DIR="${VCNAV_SHARED_DATA_DIR}"
  VCNAV_CLI_PATH="$<TARGET_FILE:vcnav-cli>")

# One GoogleTest executable per module: tests/<module>/*.cpp -> test_<module>.
function(vcnav_unit_tests module)
  file(GLOB _srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/${module}/*.cpp)
  if(NOT _srcs)
    return()
  endif()
  add_executable(test_${module} ${_srcs})
  target_link_libraries(test_${module} PRIVATE vcnav_test_support GTest::gtest_main ${ARGN})
  vcnav_strict_warnings(test_${module})
  add_dependencies(test_${module} vcnav-cli)
  gtest_discover_tests(test_${module} PROPERTIES LABELS unit TIMEOUT 600 DISCOVERY_TIMEOUT 120)
endfunction()

vcnav_unit_tests(engine vcnav_engine)
vcnav_unit_tests(camera vcnav_camera vcnav_io)
# tests/io write gzip and zlib streams of their own and decode the PNG encoder's files with
# libpng, a decoder independent of it.
find_package(ZLIB REQUIRED)
find_package(PNG REQUIRED)
vcnav_unit_tests(io vcnav_io ZLIB::ZLIB PNG::PNG)
vcnav_unit_tests(preprocess vcnav_io) # preprocessing on real CT (needs io to load it) and on the phantoms

# CLI integration tests: tests/cli/*.sh, each run with VCNAV_CLI and VCNAV_SHARED_DATA set.
file(GLOB _cli_tests CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.sh)
foreach(_t ${_cli_tests})
  get_filename_component(_name ${_t} NAME_WE)
  add_test(NAME cli.${_name} COMMAND bash ${_t})
  set_tests_properties(cli.${_name} PROPERTIES LABELS integration TIMEOUT 900
    ENVIRONMENT "VCNAV_CLI=$<TARGET_FILE:vcnav-cli>;VCNAV_SHARED_DATA=${VCNAV_SHARED_DATA_DIR};VCNAV_SOURCE_DIR=${PROJECT_SOURCE_DIR}")
  if(_name STREQUAL "leap_stress")
    # Two 60-frame PRC-against-LEAP flights (about 40 s in Release): the sanitizer stage skips
    # it (-LE slow); the engine code it runs is the sanitizer stage's engine and bench tests'.
    set_property(TEST cli.${_name} APPEND PROPERTY LABELS slow)
  endif()
  if(VCNAV_SANITIZE)
    # Scripts that repeat a check under several options run one option set there (leap_real_ct).
    set_property(TEST cli.${_name} APPEND PROPERTY ENVIRONMENT "VCNAV_SANITIZED=1")
  endif()
  if(VCNAV_SANITIZE AND _name STREQUAL "bench")
    # The vtk mode loads Mesa's GL driver under Xvfb, which leaks in a module that is unloaded
    # before LeakSanitizer reports (no name to suppress); address and UB checks stay on.
    set_property(TEST cli.${_name} APPEND PROPERTY ENVIRONMENT "ASAN_OPTIONS=detect_leaks=0:abort_on_error=1")
  endif()
endforeach()

if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/gui/CMakeLists.txt AND TARGET vcnav)
  add_subdirectory(gui)
endif()
if(VCNAV_BUILD_BENCHMARKS AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/benchmarks/CMakeLists.txt)
  add_subdirectory(benchmarks)
endif()

# tests/itkref: engine results checked against ITK's reference filters. ITK is linked here only
# (engine may not link it, DESIGN.md sec. 1).
find_package(ITK QUIET COMPONENTS ITKCommon ITKDistanceMap)
if(ITK_FOUND)
  include(${ITK_USE_FILE})
  vcnav_unit_tests(itkref vcnav_engine ${ITK_LIBRARIES})
  if(VCNAV_SANITIZE AND TARGET test_itkref)
    # ITK 5.2's own ConstNeighborhoodIterator (inside the Maurer filter) forms a pointer below a
    # null buffer; UBSan flags that in ITK's header, not in vcnav code.
    target_compile_options(test_itkref PRIVATE -fno-sanitize=pointer-overflow)
  endif()
endif()

# The install rules (README: "To install after a build"), into a temporary prefix.
add_test(NAME install COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/install/check_install.sh)
set(_with_gui 0)
if(TARGET vcnav)
  set(_with_gui 1)
endif()
set_tests_properties(install PROPERTIES LABELS integration TIMEOUT 300
  ENVIRONMENT "VCNAV_BUILD_DIR=${CMAKE_BINARY_DIR};VCNAV_WITH_GUI=${_with_gui};VCNAV_CMAKE=${CMAKE_COMMAND}")
