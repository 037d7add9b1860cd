#pragma once
// Preprocessing (issue 3): lumen segmentation, electronic cleansing, the render and navigation
// distance fields, and the centerline. Each stage reports through Progress and can be cancelled.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/progress.hpp"
#include "vcnav/engine/segmentation.hpp"
#include "vcnav/engine/transfer_function.hpp"
#include "vcnav/engine/volume.hpp"

#include <array>
#include <string>
#include <vector>

namespace vcnav {

struct PreprocessOptions {
    std::vector<glm::dvec3> seedsWorld; // if non-empty: keep the lumen components at these points
    bool cleansing = true;              // electronic cleansing of tagged fluid
    TransferFunction tf = TransferFunction::colonDefault();
    // Thresholds and rules of the segmentation; seedsWorld and cleansing above take precedence.
    SegmentationOptions segmentation;
    double centerlineSpeedMmPerS = 10.0; // nominal speed of the centerline path (t = s / speed)
};

struct StageTiming {
    std::string stage;
    double seconds = 0.0;    // wall time
    double cpuSeconds = 0.0; // CPU time of the process (all threads, user + system) in the stage
    // Peak resident set of the process (getrusage ru_maxrss) when the stage ended: the stage
    // whose value first exceeds the previous one's set a new peak, and what it held then shows.
    std::size_t peakMemoryBytesAfter = 0;
};

struct PreprocessResult {
    Mask lumen;                 // 1 = lumen (air, plus tagged fluid when cleansing)
    Volume renderVolume;        // the volume to render (cleansed, or a copy of the input)
    Mask empty;                 // 1 = voxel the renderer may skip (computeEmptyMask)
    FloatField renderDistance;  // mm to the nearest non-empty voxel, whole grid
    // mm to the nearest non-lumen voxel, computed and stored only in the lumen's bounding box
    // grown by one voxel: navDistance has its own grid, the sub-grid of the CT grid whose voxel
    // (0,0,0) is CT voxel navOffset (same spacings/coordinates, origin moved), so sample it in
    // world space through navDistance.grid(). Outside the box the distance is 0, and the box's
    // outer layer is non-lumen (0), so clamped sampling outside the box also gives 0: the field
    // equals the full-grid field everywhere (centerline.hpp navClearanceAt gives a conservative
    // clearance at a world point).
    FloatField navDistance;
    std::array<int, 3> navOffset{0, 0, 0};
    Path centerline;            // end to end through the lumen components, in order
    std::vector<StageTiming> timings;
    std::size_t peakMemoryBytes = 0;
    double lumenVolumeMl = 0.0;
    double centerlineLengthMm = 0.0;
    int lumenComponents = 0;
    std::vector<LumenComponent> components; // in centerline order
    std::size_t fluidVoxels = 0;            // tagged fluid voxels cleansed
    double centerlineMinClearanceVoxels = 0.0;
    std::vector<std::string> notes;         // what the stages noticed (airway rule, narrow parts)
};

[[nodiscard]] PreprocessResult preprocess(const Volume& ct, const PreprocessOptions& options,
                                          Progress* progress = nullptr);
// Same, taking the CT by value: it becomes renderVolume (cleansed in place), which saves a copy
// of the volume (the CLI moves the loaded volume in).
[[nodiscard]] PreprocessResult preprocess(Volume&& ct, const PreprocessOptions& options, Progress* progress = nullptr);

// "Compute only what the scene needs": the empty mask, hence the render field, depends on the
// transfer function only through its zero-opacity set. True when a and b have the same
// zero-opacity set over [minHu, maxHu] (exact: the same test as computeEmptyMask).
[[nodiscard]] bool sameEmptySet(const TransferFunction& a, const TransferFunction& b, int minHu = -32768,
                                int maxHu = 32767);
// Switches result to a new transfer function: recomputes empty and renderDistance only when the
// zero-opacity set over the volume's HU range changed. Returns true when it recomputed.
bool updateTransferFunction(PreprocessResult& result, const TransferFunction& oldTf, const TransferFunction& newTf,
                            Progress* progress = nullptr);

} // namespace vcnav
