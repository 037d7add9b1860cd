#pragma once
// Exact Euclidean distance transform on cubic, regular and rectilinear grids.
//
// Separable lower-envelope method (Saito-Toriwaki's idea as formulated by Felzenszwalb and
// Huttenlocher): one 1-D pass per axis over squared distances, each pass exact for arbitrary
// (strictly increasing) grid-line coordinates, so all three grid kinds share one code path.
// Lines are processed in parallel with OpenMP.
#include "vcnav/engine/progress.hpp"
#include "vcnav/engine/volume.hpp"

#include <cstdint>
#include <functional>

namespace vcnav {

// Distance in mm from each voxel centre to the nearest voxel whose mask value is non-zero
// ("feature" voxels have distance 0). If the mask has no feature voxel, every value is +inf.
// Values are rounded toward zero (never above the exact distance): a renderer that jumps by
// them never jumps too far. Throws Cancelled if progress says so between passes.
[[nodiscard]] FloatField distanceTransform(const Mask& feature, Progress* progress = nullptr);

// Same, but squared distances in mm^2 (rounded toward zero). Exact for integer coordinates
// while the squared distance stays below 2^24.
[[nodiscard]] FloatField squaredDistanceTransform(const Mask& feature, Progress* progress = nullptr);

// Distance in mm from each voxel to the nearest voxel whose mask value is 0: the render field
// from the empty mask (nearest non-empty voxel) and the navigation field from the lumen mask
// (nearest non-lumen voxel), without building the complement mask.
[[nodiscard]] FloatField distanceToZeros(const Mask& mask, Progress* progress = nullptr);

// distanceToZeros of the mask on grid that fillMask writes (grid.voxelCount() bytes, x fastest,
// every byte) into the memory it is handed, with no buffer of its own for the mask: the mask is
// built in the last quarter of the result's float buffer and the first pass consumes it before
// overwriting it. Same values as distanceToZeros; the peak memory is one float field instead of
// a float field plus a mask (the render field of a whole CT: 4 instead of 5 bytes per voxel).
[[nodiscard]] FloatField distanceToZerosBuiltInPlace(const Grid& grid,
                                                     const std::function<void(std::uint8_t* mask)>& fillMask,
                                                     Progress* progress = nullptr);

} // namespace vcnav
