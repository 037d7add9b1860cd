# vcnav_io: DICOM and volume files (ITK with GDCM), raw + JSON sidecar, path and
# transfer-function files, PNG and MetaImage output. No Qt.
#
# Two targets: vcnav_io_formats holds the parsers that need no ITK (JSON files, the raw sidecar,
# atomic output), so that the libFuzzer targets can be built with clang: Debian's ITK 5.2
# headers accept only GCC (itk_compiler_detection.h: "Unsupported compiler").
# vcnav_io is everything else and links vcnav_io_formats publicly.
find_package(nlohmann_json REQUIRED)
set(_formats_srcs
    ${CMAKE_CURRENT_SOURCE_DIR}/src/atomic_file.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/json_files.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/path_json_fast.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/files.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/raw_read.cpp
    ${CMAKE_CURRENT_SOURCE_DIR}/src/dicom_assembly.cpp)
add_library(vcnav_io_formats STATIC ${_formats_srcs})
target_include_directories(vcnav_io_formats PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set_target_properties(vcnav_io_formats PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(vcnav_io_formats PUBLIC vcnav_engine PRIVATE nlohmann_json::nlohmann_json)
vcnav_strict_warnings(vcnav_io_formats)
if(VCNAV_BUILD_FUZZERS OR VCNAV_TSAN)
  return() # the fuzzing and ThreadSanitizer builds (clang) stop here: no ITK
endif()

find_package(ITK REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIOGDCM ITKIOMeta ITKIONRRD ITKIONIFTI
             ITKImageIntensity)
include(${ITK_USE_FILE})
# zlib: the PNG encoder and the checks of compressed volume data (gzip and MetaImage streams).
find_package(ZLIB REQUIRED)
file(GLOB _io_srcs CONFIGURE_DEPENDS ${CMAKE_CURRENT_SOURCE_DIR}/src/*.cpp)
list(REMOVE_ITEM _io_srcs ${_formats_srcs})
add_library(vcnav_io STATIC ${_io_srcs})
target_include_directories(vcnav_io PUBLIC ${CMAKE_CURRENT_SOURCE_DIR}/include)
set_target_properties(vcnav_io PROPERTIES POSITION_INDEPENDENT_CODE ON)
target_link_libraries(vcnav_io PUBLIC vcnav_engine vcnav_io_formats PRIVATE ${ITK_LIBRARIES} ZLIB::ZLIB nlohmann_json::nlohmann_json)
vcnav_strict_warnings(vcnav_io)
# GDCM is used directly for DICOM series discovery and decoding (ITK links the system GDCM).
target_include_directories(vcnav_io SYSTEM PRIVATE ${ITKGDCM_INCLUDE_DIRS} ${GDCM_INCLUDE_DIRS})
target_link_libraries(vcnav_io PRIVATE gdcmMSFF gdcmDSED gdcmCommon gdcmDICT)
