# Opt-in benchmark programs (-DVCNAV_BUILD_BENCHMARKS=ON). ITK may be linked here (it is the
# peer some benchmarks compare against), never in engine.
find_package(ITK REQUIRED COMPONENTS ITKCommon ITKDistanceMap)
include(${ITK_USE_FILE})

# Exact EDT against ITK's SignedMaurerDistanceMapImageFilter on the same input, same run.
add_executable(bench_distance_transform bench_distance_transform.cpp)
target_link_libraries(bench_distance_transform PRIVATE vcnav_engine ${ITK_LIBRARIES})
vcnav_strict_warnings(bench_distance_transform)

# Whole preprocess (segmentation, cleansing, both distance fields, centerline) on a synthetic
# CT colonography of a chosen size; prints the stage timings and the peak memory.
add_executable(bench_preprocess bench_preprocess.cpp)
target_link_libraries(bench_preprocess PRIVATE vcnav_engine)
vcnav_strict_warnings(bench_preprocess)

# The GUI's recovery copy of a recording (rewritten every second): the whole path serialised
# each time against PathText's incremental text (Google Benchmark).
find_package(benchmark REQUIRED)
add_executable(bench_recovery_copy bench_recovery_copy.cpp)
target_link_libraries(bench_recovery_copy PRIVATE vcnav_io benchmark::benchmark)
vcnav_strict_warnings(bench_recovery_copy)
