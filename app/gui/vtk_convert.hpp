#pragma once
// vcnav volumes as VTK data for the MPR slices and the 3-D overview.
//
// Both views work in the grid's *local* space (mm along the grid axes from the origin,
// DESIGN.md sec. 2): VTK's image actors ignore an image's direction matrix in several code
// paths of VTK 9.1, and local space keeps the slice planes exactly on grid planes. Points
// from the views are turned into world space with Grid::localToWorld.
//
// Rectilinear grids: VTK's image slices need a uniform grid, so a rectilinear axis is
// resampled for display (linear interpolation along that axis) at its smallest gap, capped at
// four times its number of grid lines. A uniform grid is wrapped without a copy: the
// vtkImageData points into the Study's memory, so the caller keeps the Study alive.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/volume.hpp"

#include <vtkSmartPointer.h>

#include <limits>

class vtkImageData;
class vtkPolyData;

namespace vcnav::gui {

[[nodiscard]] vtkSmartPointer<vtkImageData> toDisplayImage(const Volume& volume);

// The lumen surface: the mask box-averaged down so that its largest side has at most
// maxSide voxels, contoured at 0.5 (vtkFlyingEdges3D), points mapped back to local mm
// through the grid's own coordinates (exact for rectilinear axes), normals recomputed.
[[nodiscard]] vtkSmartPointer<vtkPolyData> lumenSurface(const Mask& lumen, int maxSide = 160);

// A path as polylines in local mm: a new line begins wherever two consecutive frames lie more
// than breakAboveMm apart (the centerline's jumps between lumen components, which run through
// tissue; a piece of one frame draws nothing). The default never breaks.
[[nodiscard]] vtkSmartPointer<vtkPolyData> pathPolyline(const Path& path, const Grid& grid,
                                                        double breakAboveMm = std::numeric_limits<double>::infinity());

} // namespace vcnav::gui
