#pragma once
// The JSON sidecar of raw voxel files (format in io/src/raw_read.cpp). Parsed on its own so that
// the parser can be fuzzed and so that callers can check a sidecar before reading the data.
#include <array>
#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <string_view>

namespace vcnav::io {

struct RawSidecar {
    std::array<int, 3> dims{0, 0, 0};     // checked by vcnav::checkVolumeSize
    glm::dvec3 spacing{1.0};              // finite, > 0
    glm::dvec3 origin{0.0};
    glm::dmat3 direction{1.0};            // columns are the axis directions (not yet checked for orthonormality)
    std::string type;                     // int8 uint8 int16 uint16 int32 uint32 float32 float64
    std::size_t bytesPerVoxel = 2;
    bool bigEndian = false;
    std::uint64_t headerBytes = 0;
    double slope = 1.0, intercept = 0.0;
    // header_bytes + voxels * bytesPerVoxel (overflow-checked): what the data file must hold.
    std::uint64_t expectedFileBytes = 0;
};

// Throws JsonError or FormatError (message prefixed with `where`) for any invalid field.
[[nodiscard]] RawSidecar parseRawSidecar(std::string_view json, const std::string& where = "raw sidecar: ");

} // namespace vcnav::io
