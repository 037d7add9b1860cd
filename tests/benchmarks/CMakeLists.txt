# Opt-in benchmark programs (-DVCNAV_BUILD_BENCHMARKS=ON). ITK may be linked here (it is the
# peer some benchmarks compare against), never in engine.
find_package(ITK REQUIRED COMPONENTS ITKCommon ITKDistanceMap)
include(${ITK_USE_FILE})

# Exact EDT against ITK's SignedMaurerDistanceMapImageFilter on the same input, same run.
add_executable(bench_distance_transform bench_distance_transform.cpp)
target_link_libraries(bench_distance_transform PRIVATE vcnav_engine ${ITK_LIBRARIES})
vcnav_strict_warnings(bench_distance_transform)
