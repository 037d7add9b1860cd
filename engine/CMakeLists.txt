# vcnav_engine: volume grid, transfer function, segmentation, distance field, centerline,
# phantoms, renderer. Links only the C++ standard library, OpenMP and GLM (DESIGN.md sec. 1).
vcnav_module(vcnav_engine ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vcnav_engine PUBLIC glm::glm OpenMP::OpenMP_CXX Threads::Threads)
