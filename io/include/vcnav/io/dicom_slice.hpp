#pragma once
// One DICOM slice file written from an explicit description of its header fields, for
// writeDicomSeries and for tests that need series with particular properties (unsigned storage,
// odd bits stored, missing fields or pixel data, tilt, duplicates: issue 8's hostile corpus).
// Not a general DICOM writer: a CT-like single-frame grey image, Explicit VR Little Endian.
#include <array>
#include <cstdint>
#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vcnav::io {

struct DicomSliceSpec {
    std::string sopClassUid = "1.2.840.10008.5.1.4.1.1.2"; // CT Image Storage
    std::string sopInstanceUid;                            // "" -> generated
    std::string studyUid = "1.2.826.0.1.3680043.8.498.1";
    std::optional<std::string> seriesUid;                  // nullopt -> element absent
    std::string frameOfReferenceUid = "1.2.826.0.1.3680043.8.498.2";
    std::string modality = "CT";
    std::string seriesDescription;
    int seriesNumber = 1;
    int instanceNumber = 1;
    std::optional<std::array<double, 3>> imagePosition;    // (0020,0032) mm, LPS
    std::optional<std::array<double, 6>> imageOrientation; // (0020,0037) row then column cosines
    int rows = 0, columns = 0;
    std::optional<std::array<double, 2>> pixelSpacing;     // (0028,0030): between rows, between columns
    std::optional<double> sliceThickness;
    std::optional<std::string> patientPosition;            // (0018,5100): HFS, HFP, ...
    int bitsAllocated = 16, bitsStored = 16, highBit = 15, pixelRepresentation = 1; // 1 = signed
    std::optional<double> rescaleSlope, rescaleIntercept;
    std::optional<int> pixelPaddingValue; // (0028,0120), its 16 bits written as US
    // Stored pixel values, rows*columns*bitsAllocated/8 bytes, little-endian; nullopt -> no
    // Pixel Data element at all.
    std::optional<std::vector<std::uint8_t>> pixelData;
};

// Writes the slice (atomically). Throws FileError on failure.
void writeDicomSlice(const std::filesystem::path& file, const DicomSliceSpec& spec);

// A fresh DICOM UID (GDCM's generator).
[[nodiscard]] std::string newDicomUid();

} // namespace vcnav::io
