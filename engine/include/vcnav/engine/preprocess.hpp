#pragma once
// Preprocessing (issue 3): lumen segmentation, electronic cleansing, the render and navigation
// distance fields, and the centerline. Each stage reports through Progress and can be cancelled.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/progress.hpp"
#include "vcnav/engine/transfer_function.hpp"
#include "vcnav/engine/volume.hpp"

#include <string>
#include <vector>

namespace vcnav {

struct PreprocessOptions {
    std::vector<glm::dvec3> seedsWorld; // if non-empty: keep the lumen components at these points
    bool cleansing = true;              // electronic cleansing of tagged fluid
    TransferFunction tf = TransferFunction::colonDefault();
};

struct StageTiming {
    std::string stage;
    double seconds = 0.0;
};

struct PreprocessResult {
    Mask lumen;                 // 1 = lumen (air, plus tagged fluid when cleansing)
    Volume renderVolume;        // the volume to render (cleansed, or a copy of the input)
    Mask empty;                 // 1 = voxel the renderer may skip (computeEmptyMask)
    FloatField renderDistance;  // mm to the nearest non-empty voxel, whole grid
    FloatField navDistance;     // mm to the nearest non-lumen voxel (0 outside the lumen box)
    Path centerline;            // end to end through the lumen components, in order
    std::vector<StageTiming> timings;
    std::size_t peakMemoryBytes = 0;
    double lumenVolumeMl = 0.0;
    double centerlineLengthMm = 0.0;
    int lumenComponents = 0;
};

[[nodiscard]] PreprocessResult preprocess(const Volume& ct, const PreprocessOptions& options,
                                          Progress* progress = nullptr);

} // namespace vcnav
