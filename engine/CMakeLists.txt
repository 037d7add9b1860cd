# vcnav_engine: volume grid, transfer function, segmentation, distance field, centerline,
# phantoms, renderer. Links only the C++ standard library, OpenMP and GLM (DESIGN.md sec. 1).
vcnav_module(vcnav_engine ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vcnav_engine PUBLIC glm::glm OpenMP::OpenMP_CXX Threads::Threads)

# The preprocessing kernels (row-wise mask passes, the distance transform's gathers and
# envelopes, the empty mask) are written to be vectorised; RelWithDebInfo's -O2 (GCC 12: the
# "very cheap" vectoriser cost model) leaves most of them scalar. -O3 for these files only, so
# that the development build (where bench_preprocess is built) measures what a release build runs.
if(CMAKE_CXX_COMPILER_ID STREQUAL "GNU" AND CMAKE_BUILD_TYPE STREQUAL "RelWithDebInfo")
  set_source_files_properties(
    ${CMAKE_CURRENT_SOURCE_DIR}/src/segmentation.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/components.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/distance_transform.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/empty_mask.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/centerline.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/preprocess.cpp
    PROPERTIES COMPILE_OPTIONS "-O3")
endif()

# The ray caster's exactness (DFB and LEAP bit-identical to PRC) rests on every mode computing a
# sample's position, cell and HU with the same operations, and the AVX2 approach
# (renderer_simd.cpp) repeats them operation for operation. A build whose flags enable FMA
# (e.g. CXXFLAGS=-march=native) could fuse a multiply and an add in one copy and not the other:
# no contraction in these files. (The default x86-64 target has no FMA: same code either way.)
if(CMAKE_CXX_COMPILER_ID MATCHES "GNU|Clang")
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/renderer.cpp ${CMAKE_CURRENT_SOURCE_DIR}/src/renderer_leap.cpp
               ${CMAKE_CURRENT_SOURCE_DIR}/src/renderer_simd.cpp APPEND PROPERTY COMPILE_OPTIONS "-ffp-contract=off")
  # LEAP's reprojection never takes the square root of a negative number, and no code reads
  # errno after it: without errno the compiler can vectorise the hit mesh's row loops (the
  # results are the same, only the errno side effect goes).
  set_property(SOURCE ${CMAKE_CURRENT_SOURCE_DIR}/src/renderer_leap.cpp APPEND PROPERTY COMPILE_OPTIONS "-fno-math-errno")
endif()
