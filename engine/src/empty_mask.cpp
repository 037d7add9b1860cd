#include "vcnav/engine/renderer.hpp"

#include "vcnav/engine/distance_transform.hpp"

#include <algorithm>
#include <vector>

namespace vcnav {

// Which voxels may the renderer skip?
//
// A sample inside a cell is a trilinear blend of the cell's 8 corner values, so its HU lies in
// [min corner, max corner]. A cell is *visible* when the transfer function has opacity > 0
// somewhere in that interval (TransferFunction::anyOpacityIn, exact for piecewise linear
// opacity); every sample in an invisible cell has opacity exactly 0. A voxel is *empty* when
// none of the (up to 8) cells it is a corner of is visible. Hence every corner of a visible
// cell is non-empty, and every visible sample lies inside a cell whose 8 corners are all
// non-empty voxels: the render distance field (distance to the nearest non-empty voxel) bounds
// the distance to any visible sample (the DFB margin derivation in the renderer builds on this).
Mask computeEmptyMask(const Volume& volume, const TransferFunction& tf) {
    const Grid& g = volume.grid();
    const auto& d = g.dims();
    const int nx = d[0], ny = d[1], nz = d[2];
    Mask empty(g, 1);

    // Visibility per HU interval is answered by a table over int16 so the hot loop is a lookup:
    // visibleFrom[lo - minHU] = smallest hi >= lo for which [lo, hi] is visible.
    std::int16_t minHU = 32767, maxHU = -32768;
    for (std::int16_t v : volume.values()) {
        minHU = std::min(minHU, v);
        maxHU = std::max(maxHU, v);
    }
    if (volume.empty()) return empty;
    const int range = maxHU - minHU + 1;
    std::vector<int> visibleFrom(static_cast<std::size_t>(range));
    {
        // Opacity at integer HU and inside (h, h+1): visible(lo, hi) is monotone in hi, so the
        // first visible hi for each lo is found by a backward sweep.
        int next = 1 << 30; // first integer h >= lo that starts a visible stretch
        for (int h = maxHU; h >= minHU; --h) {
            if (tf.anyOpacityIn(h, h)) next = h;
            else if (h < maxHU && tf.anyOpacityIn(h, h + 1)) next = h + 1; // visible strictly inside
            visibleFrom[static_cast<std::size_t>(h - minHU)] = next;
        }
    }
    auto cellVisible = [&](int i, int j, int k) {
        // Cells are indexed by their lowest corner; a grid with one voxel on an axis has
        // degenerate cells on it (the voxel itself).
        const int i1 = std::min(i + 1, nx - 1), j1 = std::min(j + 1, ny - 1), k1 = std::min(k + 1, nz - 1);
        const std::int16_t c[8] = {volume.at(i, j, k),  volume.at(i1, j, k),  volume.at(i, j1, k),
                                   volume.at(i1, j1, k), volume.at(i, j, k1),  volume.at(i1, j, k1),
                                   volume.at(i, j1, k1), volume.at(i1, j1, k1)};
        const auto [lo, hi] = std::minmax_element(c, c + 8);
        return visibleFrom[static_cast<std::size_t>(*lo - minHU)] <= *hi;
    };
    const int cx = std::max(1, nx - 1), cy = std::max(1, ny - 1), cz = std::max(1, nz - 1);
    // Each thread writes whole z-slabs of cells; corners shared between slabs k and k+1 are
    // written with the same value 0, so the race is benign only in theory: avoid it by doing
    // even and odd slabs in two rounds.
    for (int parity = 0; parity < 2; ++parity) {
#pragma omp parallel for schedule(dynamic, 1)
        for (int k = parity; k < cz; k += 2) {
            for (int j = 0; j < cy; ++j)
                for (int i = 0; i < cx; ++i) {
                    if (!cellVisible(i, j, k)) continue;
                    const int i1 = std::min(i + 1, nx - 1), j1 = std::min(j + 1, ny - 1),
                              k1 = std::min(k + 1, nz - 1);
                    empty.at(i, j, k) = empty.at(i1, j, k) = empty.at(i, j1, k) = empty.at(i1, j1, k) = 0;
                    empty.at(i, j, k1) = empty.at(i1, j, k1) = empty.at(i, j1, k1) = empty.at(i1, j1, k1) = 0;
                }
        }
    }
    return empty;
}

FloatField computeRenderDistance(const Volume& volume, const TransferFunction& tf) {
    const Mask empty = computeEmptyMask(volume, tf);
    Mask feature(empty.grid(), 0);
    auto& f = feature.values();
    const auto& e = empty.values();
    for (std::size_t i = 0; i < e.size(); ++i) f[i] = e[i] ? 0 : 1;
    return distanceTransform(feature);
}

} // namespace vcnav
