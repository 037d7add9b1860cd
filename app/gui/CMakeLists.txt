# vcnav: the Qt 5.15 desktop application (issue 7). Qt and VTK are found here only: the
# libraries never see them (DESIGN.md sec. 1).
find_package(Qt5 5.15 REQUIRED COMPONENTS Widgets Concurrent Test)
find_package(VTK REQUIRED COMPONENTS
  GUISupportQt RenderingOpenGL2 InteractionStyle RenderingCore RenderingFreeType FiltersCore
  FiltersModeling FiltersSources ImagingCore InteractionWidgets RenderingAnnotation CommonCore
  CommonDataModel)

set(CMAKE_AUTOMOC ON)
set(CMAKE_AUTORCC ON)

# Everything but main() in a library, so the GUI tests drive the same code.
file(GLOB _gui_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/*.cpp ${CMAKE_CURRENT_SOURCE_DIR}/*.hpp)
list(REMOVE_ITEM _gui_srcs ${CMAKE_CURRENT_SOURCE_DIR}/main.cpp)
add_library(vcnav_gui STATIC ${_gui_srcs} ${CMAKE_CURRENT_SOURCE_DIR}/resources/vcnav.qrc)
target_include_directories(vcnav_gui PUBLIC ${CMAKE_CURRENT_SOURCE_DIR})
find_package(ZLIB REQUIRED) # the study cache's CRC-32
target_link_libraries(vcnav_gui PUBLIC vcnav_engine vcnav_camera vcnav_io Qt5::Widgets Qt5::Concurrent
                                       OpenMP::OpenMP_CXX ${VTK_LIBRARIES} PRIVATE ZLIB::ZLIB)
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
