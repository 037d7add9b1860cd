# GUI tests (QtTest), labelled gui. They run under the virtual display that scripts/test.sh
# starts (xvfb-run; VTK's OpenGL2 then uses Mesa llvmpipe). Without a display they fall back
# to Qt's offscreen platform, where the tests that need an OpenGL context skip with a reason.
# Each test function is its own CTest test with a 60 s timeout.
find_package(Qt5 5.15 REQUIRED COMPONENTS Test)

add_library(vcnav_gui_test_support STATIC test_backend.cpp test_backend.hpp)
target_link_libraries(vcnav_gui_test_support PUBLIC vcnav_gui Qt5::Test)
vcnav_strict_warnings(vcnav_gui_test_support)

function(vcnav_gui_test name)
  add_executable(${name} ${name}.cpp)
  target_link_libraries(${name} PRIVATE vcnav_gui_test_support)
  set_target_properties(${name} PROPERTIES AUTOMOC ON)
  vcnav_strict_warnings(${name})
  target_compile_options(${name} PRIVATE -Wno-pedantic)
  foreach(fn ${ARGN})
    add_test(NAME gui.${name}.${fn} COMMAND ${name} ${fn})
    set_tests_properties(gui.${name}.${fn} PROPERTIES LABELS gui TIMEOUT 60
      ENVIRONMENT "VCNAV_GUI_EXE=$<TARGET_FILE:vcnav>;VCNAV_SHARED_DATA=${VCNAV_SHARED_DATA_DIR}")
  endforeach()
endfunction()

vcnav_gui_test(test_gui_controller
  commandLine frameRate cacheRoundTrip cacheEntryFailingChecksIsRebuilt cacheEntryOfSeveralSeriesFailingChecksIsRebuilt
  mesaShaderCacheOffOnLowDisk openGood openBadFile openStudyWithoutLumen preprocessCancel autopilotStartStop continueInNextSegment
  recordAndPlayBack pathFilesOffTheGuiThread viewScreenshot tfPresetBuildsOffTheGuiThread eventLoopRespondsWhileRendering)
vcnav_gui_test(test_gui_window
  badFileShowsMessageBoxAndAppKeepsWorking endoOnlyHidesSideViews flyAndExport mprClickMovesCamera
  overviewFramesTheLumen centerlineBreaksAtComponentJumps)

# The application itself, scripted, on a coarse colon phantom written by vcnav-cli.
add_test(NAME gui.vcnav_scripted COMMAND bash ${CMAKE_CURRENT_SOURCE_DIR}/scripted_run.sh)
set_tests_properties(gui.vcnav_scripted PROPERTIES LABELS gui TIMEOUT 120 SKIP_RETURN_CODE 77
  ENVIRONMENT "VCNAV_GUI_EXE=$<TARGET_FILE:vcnav>;VCNAV_CLI=$<TARGET_FILE:vcnav-cli>")
