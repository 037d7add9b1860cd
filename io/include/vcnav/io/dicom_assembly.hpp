#pragma once
// Internal to vcnav_io (namespace detail), public only so that the fuzz target can reach it.
// The DICOM series assembly, separated from file access so that it can be tested and fuzzed on
// header values alone (issue 8): header strings in, slice order and geometry out, or DicomError.
#include <glm/glm.hpp>

#include <cstdint>
#include <string>
#include <vector>

namespace vcnav::io::detail {

// The header fields the reader uses, as the strings GDCM's StringFilter gives ("" = absent).
struct SliceHeader {
    std::string file;
    std::string sopClassUid, modality, studyUid, seriesUid, seriesNumber, seriesDescription, instanceNumber;
    std::string imagePosition, imageOrientation, pixelSpacing, sliceThickness;
    std::string rows, columns, samplesPerPixel, numberOfFrames;
    std::string bitsAllocated, bitsStored, highBit, pixelRepresentation;
    std::string rescaleIntercept, rescaleSlope;
    std::string pixelPadding; // Pixel Padding Value (0028,0120), a stored value (US or SS)
    std::string patientPosition; // Patient Position (0018,5100): HFS, FFS, HFP, FFP, HFDR, ...
    // Where the Pixel Data value lies in the file (-1: not found or encapsulated), checked
    // against the file size because GDCM pads a value that a truncated file cut short.
    std::int64_t pixelValueOffset = -1, pixelValueLength = -1, fileSize = -1;
    bool pixelDataPresent = false;
    std::string transferSyntax;
    bool walked = false; // the header fields above came from vcnav's own walk of the whole file
};

struct AssembledSeries {
    int rows = 0, columns = 0;
    std::vector<std::size_t> order; // slices[order[k]] is slice k (increasing along the normal)
    glm::dvec3 origin{0.0};         // IPP of slice 0
    glm::dmat3 direction{1.0};      // columns: row direction, column direction, normal
    double spacingX = 1.0, spacingY = 1.0;
    std::vector<double> z;          // slice positions along the normal relative to slice 0
    bool uniformZ = true;
    double singleSliceThickness = 1.0;
    std::vector<std::string> notes;
};

// Helpers shared with the reader: trimmed text, DS/IS multi-values ("1.5\\-2\\3", false when any
// is not a finite number), and integer fields checked against a range (DicomError naming h.file).
[[nodiscard]] std::string trim(std::string s);
[[nodiscard]] bool parseNumbers(const std::string& text, std::vector<double>& out);
[[nodiscard]] int parseIntField(const std::string& text, const SliceHeader& h, const char* name, int lo, int hi,
                                int fallback, bool required);
[[nodiscard]] std::vector<double> parseVector(const std::string& text, const SliceHeader& h, const char* name,
                                              std::size_t n);

// Key that groups slices into series (Series Instance UID, or a fallback when it is empty).
[[nodiscard]] std::string groupKey(const SliceHeader& h);
// Throws DicomError naming the problem (duplicates, mixed sizes or orientations, tilt, ...).
[[nodiscard]] AssembledSeries assembleSeries(const std::vector<SliceHeader>& slices);

} // namespace vcnav::io::detail
