# The VTK benchmark peer (DESIGN.md sec. 6, `vcnav-cli bench --modes vtk`): VTK's CPU ray caster
# vtkFixedPointVolumeRayCastMapper on the same volume, camera, transfer function, step, image
# size and thread count as vcnav's renderer. Only app/ sees VTK (DESIGN.md sec. 1); the public
# header vtk_peer.hpp includes no VTK header, VTK is linked PRIVATE.
#
# Debian 12's VTK 9.1 is built for X only (no EGL, no OSMesa: vtkRenderingOpenGLConfigure.h), so
# even an offscreen render window needs an X display; headless machines run bench under
# `xvfb-run -a` (Mesa llvmpipe). The ray casting itself is on the CPU; GL only shows the image.
find_package(VTK COMPONENTS CommonCore CommonDataModel CommonExecutionModel RenderingCore
             RenderingVolume RenderingVolumeOpenGL2 RenderingOpenGL2 QUIET)
find_package(X11 QUIET)
if(NOT VTK_FOUND OR NOT X11_FOUND)
  message(STATUS "vcnav: VTK or X11 not found - `vcnav-cli bench --modes vtk` is unavailable")
  return()
endif()

add_library(vcnav_vtkbench STATIC vtk_peer.cpp vtk_peer.hpp)
target_include_directories(vcnav_vtkbench PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/..)
target_link_libraries(vcnav_vtkbench PUBLIC vcnav_engine PRIVATE ${VTK_LIBRARIES} X11::X11)
vcnav_strict_warnings(vcnav_vtkbench)
# VTK 9's object factories (the OpenGL2 render window, the volume mapper's GL helper) register
# through autoinit definitions on the target that includes the headers.
vtk_module_autoinit(TARGETS vcnav_vtkbench MODULES ${VTK_LIBRARIES})

target_link_libraries(vcnav-cli PRIVATE vcnav_vtkbench)
target_compile_definitions(vcnav-cli PRIVATE VCNAV_HAVE_VTKBENCH=1)
