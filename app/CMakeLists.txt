# Executables. Only app/ includes Qt or VTK headers (DESIGN.md sec. 1).
file(GLOB _cli_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/cli/*.cpp)
add_executable(vcnav-cli ${_cli_srcs})
target_include_directories(vcnav-cli PRIVATE ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vcnav-cli PRIVATE vcnav_engine vcnav_camera vcnav_io)
vcnav_strict_warnings(vcnav-cli)

# The VTK benchmark peer and the GUI live in their own folders; each adds itself when present.
if(EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/vtkbench/CMakeLists.txt)
  add_subdirectory(vtkbench)
endif()
if(VCNAV_BUILD_GUI AND EXISTS ${CMAKE_CURRENT_SOURCE_DIR}/gui/CMakeLists.txt)
  add_subdirectory(gui)
endif()
install(TARGETS vcnav-cli RUNTIME DESTINATION bin)
