#pragma once
// Internals of vcnav_io shared between its source files (not installed, not a contract).
#include "vcnav/io/volume_io.hpp"

#include <array>
#include <cstdint>
#include <filesystem>
#include <streambuf>
#include <string>

namespace vcnav::io::detail {

// Name of the extra MetaImage header field that carries the exact coordinates of a rectilinear
// axis (MetaImage itself only knows uniform spacing): "VcnavCoordinatesX = c0 c1 ...".
inline const char* rectilinearFieldName(int axis) {
    static const char* names[3] = {"VcnavCoordinatesX", "VcnavCoordinatesY", "VcnavCoordinatesZ"};
    return names[axis];
}

// Readers behind loadVolume (one per family of formats).
LoadedVolume loadItkVolume(const std::filesystem::path& path, const std::string& format);
LoadedVolume loadRawVolume(const std::filesystem::path& data, const std::filesystem::path& sidecar);
LoadedVolume loadDicomFolder(const std::filesystem::path& dir, const LoadOptions& options);
// A single slice file: the series it belongs to, read from its folder.
LoadedVolume loadDicomFile(const std::filesystem::path& file, const LoadOptions& options);
bool isDicomFile(const std::filesystem::path& file); // DICM magic after the preamble
bool hasDicomExtension(const std::filesystem::path& file); // .dcm, .dicom, .ima (any case)

// Lower-case file extension including the dot, ".nii.gz" recognised as one.
std::string lowerExtension(const std::filesystem::path& path);

// Size of a regular file, FileError (naming the file) when it cannot be read.
std::uintmax_t fileSizeOrThrow(const std::filesystem::path& path);

// Third-party readers (MetaIO, niftilib, GDCM) print their own diagnostics to stderr; the CLI
// promises one line per error, so those are silenced while they run and our exception carries
// the message instead. Process-wide (it redirects fd 2), so only around short reader calls.
class StderrSilencer {
public:
    StderrSilencer();
    ~StderrSilencer();
    StderrSilencer(const StderrSilencer&) = delete;
    StderrSilencer& operator=(const StderrSilencer&) = delete;

private:
    int saved_ = -1;
    std::streambuf* savedCerr_ = nullptr;
};

// Checks made before ITK reads a file (volume_checks.cpp), FormatError naming the file and the
// field: a NIfTI file's header (sizes, datatype, voxel size, vox_offset, the orientation fields
// ITK reads), its length, every float voxel finite, and a .nii.gz's whole gzip stream
// (truncation, CRC); a compressed MetaImage data stream from `offset` in `dataFile` inflating
// without error to exactly `need` bytes.
void checkNifti(const std::filesystem::path& path);
// A NRRD header's geometry fields (spacings, space directions, space origin)
// hold no NaN or infinity: ITK's reader takes a NaN spacing for 1 mm without a word.
void checkNrrdGeometry(const std::filesystem::path& path);
void checkCompressedMeta(const std::filesystem::path& dataFile, std::uint64_t offset, std::uint64_t need);

// "12.5" style number formatting with round-trip precision.
std::string formatDouble(double v);

} // namespace vcnav::io::detail
