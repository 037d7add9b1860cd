#pragma once
// Reading and writing volumes (DESIGN.md sec. 5). Every failure is a typed exception from
// vcnav/io/errors.hpp with a message that names the file and the problem.
#include "vcnav/engine/volume.hpp"

#include <filesystem>
#include <optional>
#include <string>
#include <vector>

namespace vcnav::io {

struct SeriesInfo {
    std::string uid;         // Series Instance UID ("" when the files carry none)
    std::string description; // Series Description
    std::string modality;    // CT, MR, ...
    int slices = 0;
    std::string patientPosition; // Patient Position (0018,5100): HFS, HFP, ... ("" absent)
};

struct LoadOptions {
    std::optional<std::string> seriesUid; // --series: pick this series from a DICOM folder
};

struct LoadedVolume {
    Volume volume;                  // HU, int16, on its grid (world = LPS mm)
    std::string source;             // the path that was read
    std::string format;             // "dicom", "mha", "nrrd", "nifti", "raw"
    std::optional<SeriesInfo> series;      // the DICOM series chosen
    std::vector<SeriesInfo> otherSeries;   // the other series found in the folder
    std::vector<std::string> notes;        // e.g. "gantry tilt of 12 deg resampled"
    // DICOM Patient Position (0018,5100) of the series, e.g. "HFS" or "HFP"; "" when the file
    // has none (NIfTI, MetaImage, NRRD, raw). Gives SegmentationOptions::upWorld.
    std::string patientPosition;
};

// A DICOM folder, .mha/.mhd, .nrrd/.nhdr, .nii/.nii.gz, or raw data with a JSON sidecar
// (X.raw + X.raw.json or X.json). Values are HU in int16 (rescale slope/intercept applied).
[[nodiscard]] LoadedVolume loadVolume(const std::filesystem::path& path, const LoadOptions& options = {});

// MetaImage (.mha, one file) writers, atomic (temporary file and rename). MetaImage has no
// rectilinear grid: a rectilinear axis is written with its mean spacing in ElementSpacing and
// its exact coordinates in an extra header field that loadVolume reads back (volume_io.cpp).
void writeMha(const std::filesystem::path& path, const Volume& volume);
void writeMha(const std::filesystem::path& path, const Mask& mask);
void writeMha(const std::filesystem::path& path, const FloatField& field);
// A 2-D float32 image (depth maps: DESIGN.md sec. 5), pixel (0,0) top-left, row-major.
void writeMha2D(const std::filesystem::path& path, const std::vector<float>& pixels, int width, int height);

// Writes a volume as a DICOM CT series (one file per slice, CT Image Storage, int16 with
// rescale intercept 0 / slope 1) into folder `dir`, which must not exist or be empty: the slices
// go to a fresh folder beside it that is renamed to `dir` at the end, so that a failure (a full
// disk) leaves no partial series.
// patientPosition: a code or word upFromPatientPosition takes, written as its DICOM code; ""
// writes none; anything else is a FileError before anything is written.
void writeDicomSeries(const std::filesystem::path& dir, const Volume& volume, const std::string& seriesDescription,
                      const std::string& patientPosition = "");

// 8-bit RGBA PNG, row-major, top row first. Atomic.
void writePng(const std::filesystem::path& path, const std::vector<std::uint8_t>& rgba, int width, int height);

} // namespace vcnav::io
