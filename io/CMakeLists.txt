# vcnav_io: DICOM and volume files (ITK with GDCM), raw + JSON sidecar, path and
# transfer-function files, PNG and MetaImage output. No Qt.
find_package(ITK REQUIRED COMPONENTS ITKCommon ITKIOImageBase ITKIOGDCM ITKIOMeta ITKIONRRD ITKIONIFTI
             ITKIOPNG ITKImageIntensity ITKDistanceMap ITKThresholding ITKLabelMap ITKConnectedComponents
             ITKBinaryMathematicalMorphology ITKMathematicalMorphology)
include(${ITK_USE_FILE})
find_package(nlohmann_json REQUIRED)
vcnav_module(vcnav_io ${CMAKE_CURRENT_SOURCE_DIR})
target_link_libraries(vcnav_io PUBLIC vcnav_engine PRIVATE ${ITK_LIBRARIES} nlohmann_json::nlohmann_json)
# GDCM is used directly for DICOM series discovery and decoding (ITK links the system GDCM).
target_include_directories(vcnav_io SYSTEM PRIVATE ${ITKGDCM_INCLUDE_DIRS} ${GDCM_INCLUDE_DIRS})
target_link_libraries(vcnav_io PRIVATE gdcmMSFF gdcmDSED gdcmCommon gdcmDICT)
