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
    // What the result keeps. The defaults keep everything. A caller that needs less saves memory
    // (vcnav-cli preprocess sets both false: with them, the peak stays under 4x the int16 CT):
    //  keepEmptyMask = false: result.empty stays empty (0 voxels); the mask is still computed,
    //    inside the render field's buffer, and equals emptyMaskFromRenderDistance(renderDistance).
    //  keepNavigationField = false: result.navDistance is released after the centerline (before
    //    the render field, so it is not live at the peak); navOffset and navDims still give its box.
    bool keepEmptyMask = true;
    bool keepNavigationField = true;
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
    Mask empty;                 // 1 = voxel the renderer may skip (computeEmptyMask); none if !keepEmptyMask
    FloatField renderDistance;  // mm to the nearest non-empty voxel, whole grid
    // mm to the nearest non-lumen voxel, computed and stored only in the lumen's bounding box
    // grown by one voxel: navDistance has its own grid, the sub-grid of the CT grid whose voxel
    // (0,0,0) is CT voxel navOffset (same spacings/coordinates, origin moved), so sample it in
    // world space through navDistance.grid(). Outside the box the distance is 0, and the box's
    // outer layer is non-lumen (0), so clamped sampling outside the box also gives 0: the field
    // equals the full-grid field everywhere (centerline.hpp navClearanceAt gives a conservative
    // clearance at a world point).
    // None (0 voxels) if !keepNavigationField.
    FloatField navDistance;
    std::array<int, 3> navOffset{0, 0, 0};
    std::array<int, 3> navDims{0, 0, 0}; // navDistance's dims (also when it was not kept)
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

// The empty mask from the render field: a voxel is empty exactly when its render distance is
// > 0. Exact, not a threshold: a non-empty voxel is its own nearest non-empty voxel (distance
// exactly 0), and an empty voxel's nearest non-empty voxel is at least the smallest grid gap
// away, a positive distance that the EDT's round-toward-zero keeps positive for any gap above
// ~1e-22 mm (or +inf when the volume has no non-empty voxel).
[[nodiscard]] Mask emptyMaskFromRenderDistance(const FloatField& renderDistance);

[[nodiscard]] PreprocessResult preprocess(const Volume& ct, const PreprocessOptions& options,
                                          Progress* progress = nullptr);
// Same, taking the CT by value: it becomes renderVolume (cleansed in place), which saves a copy
// of the volume (the CLI moves the loaded volume in).
[[nodiscard]] PreprocessResult preprocess(Volume&& ct, const PreprocessOptions& options, Progress* progress = nullptr);

// What the segmentation says when it finds no lumen component at all (whyNoCenterline's first
// case; the GUI refuses such a study with it: there is nowhere to fly).
inline constexpr const char* kNoLumenFound = "no lumen found (no bowel-like air inside the body)";

// Why a result has no centerline (empty frames), as one line for the user: no lumen at all, a
// lumen everywhere narrower than the camera's clearance, or a lumen that gave none.
[[nodiscard]] std::string whyNoCenterline(const PreprocessResult& r);

// "Compute only what the scene needs": the empty mask, hence the render field, depends on the
// transfer function only through its zero-opacity set. True when a and b have the same
// zero-opacity set over [minHu, maxHu] (exact: the same test as computeEmptyMask).
[[nodiscard]] bool sameEmptySet(const TransferFunction& a, const TransferFunction& b, int minHu = -32768,
                                int maxHu = 32767);
// Switches result to a new transfer function: recomputes renderDistance (and empty, when the
// result holds one) only when the zero-opacity set over the volume's HU range changed. Returns
// true when it recomputed.
bool updateTransferFunction(PreprocessResult& result, const TransferFunction& oldTf, const TransferFunction& newTf,
                            Progress* progress = nullptr);

} // namespace vcnav
