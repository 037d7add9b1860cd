# vcnav_camera: physically based camera, autopilot, path recording and playback.
# Links only the engine (for grids and distance fields), the standard library, OpenMP and GLM.
vcnav_module(vcnav_camera ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vcnav_camera PUBLIC vcnav_engine)
