#pragma once
// The visible parts of one trilinear cell (LEAP's sub-cell depth, LeapOptions::subCellDepth).
// A header of its own so that the property it rests on is unit-tested directly
// (tests/engine/test_cell_parts.cpp).
#include <algorithm>
#include <cmath>

namespace vcnav::detail {

// A cell split into parts[a] equal parts per axis (1..4). lo/hi: the smallest and largest part
// index per axis of the parts that may hold a point of opacity > 0; any = false when none may.
struct PartBox {
    int lo[3] = {0, 0, 0}, hi[3] = {-1, -1, -1};
    bool any = false;
};

// corners: the cell's 8 HU values, bit 0 of the index = +x, bit 1 = +y, bit 2 = +z (huAt's
// order). visibleRange(lo, hi): may the transfer function have opacity > 0 somewhere in the
// integer HU range [lo, hi]? (Conservative answers are fine; a wrong "no" is not.)
//
// Why it is exact. Trilinear interpolation is multilinear, so over a part (a box in fraction
// space) its value lies between the smallest and largest of its values at the part's 8
// corners. Those are computed in double (error ~1e-12 HU); the range is widened by 0.01 HU
// and then out to whole HU. A sample's HU as the renderer computes it (float lerps at float
// fractions) lies within about 1e-3 HU of the exact value at its fractions, so a sample whose
// fractions fall in a part left out has opacity exactly 0.
template <class VisibleRange>
PartBox visibleParts(const double corners[8], const int parts[3], int minHU, int maxHU, VisibleRange&& visibleRange) {
    const int px = std::clamp(parts[0], 1, 4), py = std::clamp(parts[1], 1, 4), pz = std::clamp(parts[2], 1, 4);
    const double* c = corners;
    double g[5][5][5];
    for (int z = 0; z <= pz; ++z)
        for (int y = 0; y <= py; ++y)
            for (int x = 0; x <= px; ++x) {
                const double fx = double(x) / px, fy = double(y) / py, fz = double(z) / pz;
                const double x00 = c[0] + fx * (c[1] - c[0]), x10 = c[2] + fx * (c[3] - c[2]);
                const double x01 = c[4] + fx * (c[5] - c[4]), x11 = c[6] + fx * (c[7] - c[6]);
                const double y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
                g[z][y][x] = y0 + fz * (y1 - y0);
            }
    PartBox box;
    box.lo[0] = px;
    box.lo[1] = py;
    box.lo[2] = pz;
    for (int z = 0; z < pz; ++z)
        for (int y = 0; y < py; ++y)
            for (int x = 0; x < px; ++x) {
                double mn = g[z][y][x], mx = mn;
                for (int q = 1; q < 8; ++q) {
                    const double v = g[z + (q >> 2)][y + ((q >> 1) & 1)][x + (q & 1)];
                    mn = std::min(mn, v);
                    mx = std::max(mx, v);
                }
                const int l = static_cast<int>(std::max(double(minHU), std::floor(mn - 0.01)));
                const int h = static_cast<int>(std::min(double(maxHU), std::ceil(mx + 0.01)));
                if (!visibleRange(l, h)) continue;
                const int idx[3] = {x, y, z};
                for (int a = 0; a < 3; ++a) {
                    box.lo[a] = std::min(box.lo[a], idx[a]);
                    box.hi[a] = std::max(box.hi[a], idx[a]);
                }
                box.any = true;
            }
    return box;
}

} // namespace vcnav::detail
