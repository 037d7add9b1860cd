#pragma once
// Procedural scenes for the camera tests: tubes along curves on cubic, anisotropic and
// rectilinear grids, and exact checks of the clearance rule that share no code with the camera.
#include "vcnav/engine/distance_transform.hpp"
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/volume.hpp"

#include <algorithm>
#include <cmath>
#include <functional>
#include <limits>
#include <vector>

namespace vcnav::test {

enum class GridVariant { Cubic, Anisotropic, Rectilinear };

inline const char* variantName(GridVariant v) {
    return v == GridVariant::Cubic ? "cubic" : v == GridVariant::Anisotropic ? "anisotropic" : "rectilinear";
}

// A grid covering the world box [lo, hi] (mm). Anisotropic and rectilinear grids sit far from
// zero (patient origins near -500 mm) and are rotated, so that no code can assume identity.
inline Grid makeGrid(GridVariant v, glm::dvec3 lo, glm::dvec3 hi, double scale = 1.0) {
    if (v == GridVariant::Cubic) {
        const double s = 1.0 * scale;
        const glm::ivec3 n = glm::ivec3(glm::ceil((hi - lo) / s)) + 1;
        return Grid::uniform({n.x, n.y, n.z}, glm::dvec3(s), lo);
    }
    // Rotation about z by 30 degrees; the box is given in the rotated frame's local coordinates
    // offset by the far origin.
    const double a = 0.5235987755982988;
    const glm::dmat3 dir(glm::dvec3(std::cos(a), std::sin(a), 0), glm::dvec3(-std::sin(a), std::cos(a), 0),
                         glm::dvec3(0, 0, 1));
    const glm::dvec3 far(-500.0, -480.0, -520.0);
    const glm::dvec3 origin = far + dir * lo;
    if (v == GridVariant::Anisotropic) {
        const glm::dvec3 s = glm::dvec3(0.7, 0.8, 1.3) * scale;
        const glm::ivec3 n = glm::ivec3(glm::ceil((hi - lo) / s)) + 1;
        return Grid::uniform({n.x, n.y, n.z}, s, origin, dir);
    }
    std::array<std::vector<double>, 3> c;
    const double base[3] = {0.9 * scale, 0.75 * scale, 1.0 * scale};
    for (int ax = 0; ax < 3; ++ax) {
        double x = 0.0;
        int i = 0;
        while (x <= hi[ax] - lo[ax] + base[ax]) {
            c[static_cast<std::size_t>(ax)].push_back(x);
            // Uneven gaps (z like a DICOM series with irregular slice spacing).
            x += ax == 2 ? base[ax] * (i % 3 == 0 ? 1.4 : 0.8) : base[ax] * (i % 5 == 0 ? 1.2 : 1.0);
            ++i;
        }
    }
    return Grid::rectilinear(c, origin, dir);
}

// World position of a grid's "design" point given in the box frame used by makeGrid.
inline glm::dvec3 boxToWorld(GridVariant v, glm::dvec3 p) {
    if (v == GridVariant::Cubic) return p;
    const double a = 0.5235987755982988;
    const glm::dmat3 dir(glm::dvec3(std::cos(a), std::sin(a), 0), glm::dvec3(-std::sin(a), std::cos(a), 0),
                         glm::dvec3(0, 0, 1));
    return glm::dvec3(-500.0, -480.0, -520.0) + dir * p;
}

inline double segmentDistance(glm::dvec3 p, glm::dvec3 a, glm::dvec3 b) {
    const glm::dvec3 e = b - a;
    const double ee = glm::dot(e, e);
    const double t = ee > 0 ? std::clamp(glm::dot(p - a, e) / ee, 0.0, 1.0) : 0.0;
    return glm::length(p - (a + e * t));
}

// Lumen = voxels within radius(i) of the polyline (world points). radius is per segment.
inline Mask tubeLumen(const Grid& g, const std::vector<glm::dvec3>& pts, const std::function<double(std::size_t)>& radius) {
    Mask m(g, 0);
    const auto& d = g.dims();
    for (std::size_t s = 0; s + 1 < pts.size(); ++s) {
        const double r = radius(s);
        const glm::dvec3 la = g.worldToLocal(pts[s]), lb = g.worldToLocal(pts[s + 1]);
        int lo[3], hi[3];
        for (int a = 0; a < 3; ++a) {
            lo[a] = std::max(0, static_cast<int>(std::floor(g.localToIndex(a, std::min(la[a], lb[a]) - r))) - 1);
            hi[a] = std::min(d[static_cast<std::size_t>(a)] - 1,
                             static_cast<int>(std::ceil(g.localToIndex(a, std::max(la[a], lb[a]) + r))) + 1);
        }
        for (int k = lo[2]; k <= hi[2]; ++k)
            for (int j = lo[1]; j <= hi[1]; ++j)
                for (int i = lo[0]; i <= hi[0]; ++i) {
                    const glm::dvec3 l(g.coord(0, i), g.coord(1, j), g.coord(2, k));
                    if (segmentDistance(l, la, lb) <= r) m.at(i, j, k) = 1;
                }
    }
    return m;
}

inline Path polylinePath(const std::vector<glm::dvec3>& pts) {
    Path p;
    for (std::size_t i = 0; i < pts.size(); ++i) {
        PathFrame f;
        f.t = static_cast<double>(i);
        f.pose.eye = pts[i];
        f.pose.forward = i + 1 < pts.size() ? pts[i + 1] - pts[i] : pts[i] - pts[i - 1];
        p.frames.push_back(f);
    }
    return p;
}

// Exact check of the rule at a point: the distance (mm) to the nearest wall (non-lumen) voxel
// centre if it is below `limit`, else `limit` (then nothing is closer than limit). Voxels
// outside the grid do not count. Brute force over the voxels in the box around p.
inline double exactWallDistanceBelow(const Mask& lumen, glm::dvec3 world, double limit) {
    const Grid& g = lumen.grid();
    const glm::dvec3 l = g.worldToLocal(world);
    int lo[3], hi[3];
    for (int a = 0; a < 3; ++a) {
        const int n = g.dim(a);
        lo[a] = std::clamp(static_cast<int>(std::floor(g.localToIndex(a, l[a] - limit))), 0, n - 1);
        hi[a] = std::clamp(static_cast<int>(std::ceil(g.localToIndex(a, l[a] + limit))), 0, n - 1);
    }
    double best2 = limit * limit;
    for (int k = lo[2]; k <= hi[2]; ++k) {
        const double dz = g.coord(2, k) - l.z;
        for (int j = lo[1]; j <= hi[1]; ++j) {
            const double dy = g.coord(1, j) - l.y;
            for (int i = lo[0]; i <= hi[0]; ++i) {
                if (lumen.at(i, j, k)) continue;
                const double dx = g.coord(0, i) - l.x;
                best2 = std::min(best2, dx * dx + dy * dy + dz * dz);
            }
        }
    }
    return std::sqrt(best2);
}

inline FloatField wallEdt(const Mask& lumen) {
    Mask wall(lumen.grid());
    for (std::size_t i = 0; i < lumen.size(); ++i) wall.values()[i] = lumen.values()[i] ? 0 : 1;
    return distanceTransform(wall);
}

// Curves in the box frame (mm).
inline std::vector<glm::dvec3> helixCurve(glm::dvec3 c, double radius, double rise, double turns, int n) {
    std::vector<glm::dvec3> p;
    for (int i = 0; i <= n; ++i) {
        const double th = 2.0 * M_PI * turns * i / n;
        p.push_back(c + glm::dvec3(radius * std::cos(th), radius * std::sin(th), rise * th / (2.0 * M_PI)));
    }
    return p;
}

} // namespace vcnav::test
