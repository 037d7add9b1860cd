# vcnav: the Qt 5.15 desktop application (issue 7). Qt and VTK are found here only: the
# libraries never see them (DESIGN.md sec. 1).
find_package(Qt5 5.15 REQUIRED COMPONENTS Widgets Concurrent Test)
find_package(VTK REQUIRED COMPONENTS
  GUISupportQt RenderingOpenGL2 InteractionStyle RenderingCore RenderingFreeType FiltersCore
  FiltersModeling FiltersSources ImagingCore InteractionWidgets RenderingAnnotation CommonCore
  CommonDataModel)

set(CMAKE_AUTOMOC ON)
set(CMAKE_AUTORCC ON)

# Transitional (remove once every module branch is merged): which library parts are defined in
# this source tree. engine_backend.cpp reports a missing part as a clear error instead of
# failing to link. See the note at its top.
function(_vcnav_have var regex)
  set(found 0)
  file(GLOB _files ${PROJECT_SOURCE_DIR}/engine/src/*.cpp ${PROJECT_SOURCE_DIR}/io/src/*.cpp
                   ${PROJECT_SOURCE_DIR}/camera/src/*.cpp)
  foreach(f ${_files})
    file(STRINGS ${f} _hits REGEX "${regex}")
    if(_hits)
      set(found 1)
    endif()
  endforeach()
  set(${var} ${found} PARENT_SCOPE)
endfunction()
_vcnav_have(VCNAV_HAVE_IO_LOAD "^LoadedVolume loadVolume\\(")
_vcnav_have(VCNAV_HAVE_IO_JSON "^Path readPath\\(")
_vcnav_have(VCNAV_HAVE_IO_PNG "^void writePng\\(")
_vcnav_have(VCNAV_HAVE_PHANTOM "^Phantom makeColonPhantom\\(")
_vcnav_have(VCNAV_HAVE_PREPROCESS "^PreprocessResult preprocess\\(")
_vcnav_have(VCNAV_HAVE_RENDERER "Renderer::render\\(")
_vcnav_have(VCNAV_HAVE_CAMERA "^FlightCamera::FlightCamera\\(")
message(STATUS "vcnav gui: io load ${VCNAV_HAVE_IO_LOAD}, io json ${VCNAV_HAVE_IO_JSON}, io png ${VCNAV_HAVE_IO_PNG}, "
               "phantom ${VCNAV_HAVE_PHANTOM}, preprocess ${VCNAV_HAVE_PREPROCESS}, renderer ${VCNAV_HAVE_RENDERER}, "
               "camera ${VCNAV_HAVE_CAMERA}")

# Everything but main() in a library, so the GUI tests drive the same code.
file(GLOB _gui_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
list(REMOVE_ITEM _gui_srcs ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(vcnav_gui STATIC ${_gui_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/resources/vcnav.qrc)
target_include_directories(vcnav_gui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vcnav_gui PUBLIC vcnav_engine vcnav_camera vcnav_io Qt5::Widgets Qt5::Concurrent
                                       OpenMP::OpenMP_CXX ${VTK_LIBRARIES})
target_compile_definitions(vcnav_gui PRIVATE
  VCNAV_HAVE_IO_LOAD=${VCNAV_HAVE_IO_LOAD} VCNAV_HAVE_IO_JSON=${VCNAV_HAVE_IO_JSON}
  VCNAV_HAVE_IO_PNG=${VCNAV_HAVE_IO_PNG} VCNAV_HAVE_PHANTOM=${VCNAV_HAVE_PHANTOM}
  VCNAV_HAVE_PREPROCESS=${VCNAV_HAVE_PREPROCESS} VCNAV_HAVE_RENDERER=${VCNAV_HAVE_RENDERER}
  VCNAV_HAVE_CAMERA=${VCNAV_HAVE_CAMERA})
vcnav_strict_warnings(vcnav_gui)
# VTK's and Qt's headers are not ours: -Wold-style-cast and friends stay on our code only.
target_compile_options(vcnav_gui PRIVATE -Wno-pedantic)
vtk_module_autoinit(TARGETS vcnav_gui MODULES ${VTK_LIBRARIES})

add_executable(vcnav ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
target_link_libraries(vcnav PRIVATE vcnav_gui)
target_compile_definitions(vcnav PRIVATE VCNAV_VERSION="${PROJECT_VERSION}")
vcnav_strict_warnings(vcnav)
vtk_module_autoinit(TARGETS vcnav MODULES ${VTK_LIBRARIES})

install(TARGETS vcnav RUNTIME DESTINATION bin)
install(FILES resources/vcnav.desktop DESTINATION share/applications)
install(FILES resources/icons/vcnav.svg DESTINATION share/icons/hicolor/scalable/apps)
