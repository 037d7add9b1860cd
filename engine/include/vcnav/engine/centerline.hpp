#pragma once
// Centerline of the lumen (issue 3): per component, the two ends are the farthest pair by
// geodesic distance inside the lumen (double sweep), the path between them is the shortest
// path with a cost that grows near the wall (1 / (eps + d)^2, d the navigation field), then
// smoothed and projected back wherever smoothing would bring it within the clearance of the
// wall. Components are chained in the given order.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/progress.hpp"
#include "vcnav/engine/volume.hpp"

#include <array>
#include <string>
#include <vector>

namespace vcnav {

// Consecutive points of a centerline farther apart than this many voxel widths
// (Grid::maxVoxelWidth) are the jump from one lumen component to the next (computeCenterline
// samples a component's path every sampleMm, 1 mm by default), not a stretch of lumen: the
// autopilot's track ends a run there (camera/src/centerline_track.cpp) and the overview draws
// no line across it (app/gui/vtk_convert.cpp).
inline constexpr double kCenterlineJumpVoxels = 3.0;

struct CenterlineOptions {
    double speedMmPerS = 10.0;     // nominal speed: frame times t = arc length / speed
    double sampleMm = 1.0;         // spacing of the frames along the path
    double smoothMm = 6.0;         // Gaussian smoothing sigma along the path (arc length)
    double clearanceVoxels = 2.0;  // the path keeps strictly more than this many voxel widths
    double fovDeg = 90.0;
};

struct CenterlineResult {
    Path path;
    double lengthMm = 0.0;              // arc length inside the components (jumps between them not counted)
    double minClearanceVoxels = 0.0;    // smallest (conservative) wall distance / local voxel width on the path
    int components = 0;                 // components the path runs through
    std::vector<std::string> notes;
};

// lumen: the lumen mask on the CT grid. nav: the navigation field (mm to the nearest non-lumen
// voxel) on a sub-grid whose voxel (0,0,0) is CT voxel navOffset. componentVoxels: one voxel
// of each lumen component to run through, in order. Throws Cancelled.
[[nodiscard]] CenterlineResult computeCenterline(const Mask& lumen, const FloatField& nav, std::array<int, 3> navOffset,
                                                 const std::vector<std::array<int, 3>>& componentVoxels,
                                                 const CenterlineOptions& options = {}, Progress* progress = nullptr);

// Conservative clearance at a world point: a lower bound of the distance (mm) to the nearest
// non-lumen voxel, from the navigation field at the 8 surrounding voxels (the distance is
// 1-Lipschitz: d(p) >= d(c) - |p - c| for every corner c). 0 outside the field.
[[nodiscard]] double navClearanceAt(const FloatField& nav, glm::dvec3 world);

} // namespace vcnav
