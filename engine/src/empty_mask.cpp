#include "empty_mask.hpp"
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
    Mask empty(volume.grid(), 1);
    detail::computeEmptyMaskInto(volume, tf, empty.data());
    return empty;
}

void detail::computeEmptyMaskInto(const Volume& volume, const TransferFunction& tf, std::uint8_t* out) {
    const Grid& g = volume.grid();
    const auto& d = g.dims();
    const int nx = d[0], ny = d[1], nz = d[2];
    if (volume.empty()) return;
    const std::size_t unx = static_cast<std::size_t>(nx), uny = static_cast<std::size_t>(ny);
    // Row (j, k) of the mask, x fastest like the volume.
    auto maskRow = [&](int j, int k) { return out + unx * (static_cast<std::size_t>(j) + uny * static_cast<std::size_t>(k)); };
    {
        const long n = static_cast<long>(volume.size());
#pragma omp parallel for schedule(static)
        for (long i = 0; i < n; ++i) out[i] = 1;
    }

    // Visibility per HU interval is answered by a table over int16 so the hot loop is a lookup:
    // visibleFrom[lo - minHU] = smallest hi >= lo for which [lo, hi] is visible.
    std::int16_t minHU = 32767, maxHU = -32768;
    {
        const std::int16_t* v = volume.data();
        const long n = static_cast<long>(volume.size());
#pragma omp parallel for schedule(static) reduction(min : minHU) reduction(max : maxHU)
        for (long i = 0; i < n; ++i) {
            minHU = std::min(minHU, v[i]);
            maxHU = std::max(maxHU, v[i]);
        }
    }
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
    // Row-wise (vectorisable) instead of per cell: for a row of cells (j, k) the 8-corner
    // min/max is the min/max over the four voxel rows (j|j+1, k|k+1) and then over i|i+1; a
    // voxel of those rows is non-empty when the cell before or after it on x is visible.
    const int cx = std::max(1, nx - 1), cy = std::max(1, ny - 1), cz = std::max(1, nz - 1);
    // Each thread takes whole z-slabs of cells; slabs k and k+1 share voxel rows, so even and
    // odd slabs go in two rounds and no two threads write the same row at once.
    for (int parity = 0; parity < 2; ++parity) {
#pragma omp parallel
        {
            std::vector<std::int16_t> colMin(static_cast<std::size_t>(nx)), colMax(static_cast<std::size_t>(nx));
            std::vector<std::uint8_t> vis(static_cast<std::size_t>(nx) + 1), mark(static_cast<std::size_t>(nx));
#pragma omp for schedule(dynamic, 1)
            for (int k = parity; k < cz; k += 2) {
                // A grid with one voxel on an axis has degenerate cells on it (the voxel itself).
                const int k1 = std::min(k + 1, nz - 1);
                for (int j = 0; j < cy; ++j) {
                    const int j1 = std::min(j + 1, ny - 1);
                    const std::int16_t* r00 = &volume.at(0, j, k);
                    const std::int16_t* r10 = &volume.at(0, j1, k);
                    const std::int16_t* r01 = &volume.at(0, j, k1);
                    const std::int16_t* r11 = &volume.at(0, j1, k1);
                    for (int i = 0; i < nx; ++i) {
                        colMin[static_cast<std::size_t>(i)] = std::min(std::min(r00[i], r10[i]), std::min(r01[i], r11[i]));
                        colMax[static_cast<std::size_t>(i)] = std::max(std::max(r00[i], r10[i]), std::max(r01[i], r11[i]));
                    }
                    bool any = false;
                    for (int i = 0; i < cx; ++i) {
                        const int i1 = std::min(i + 1, nx - 1);
                        const int lo = std::min(colMin[static_cast<std::size_t>(i)], colMin[static_cast<std::size_t>(i1)]);
                        const int hi = std::max(colMax[static_cast<std::size_t>(i)], colMax[static_cast<std::size_t>(i1)]);
                        const bool v = visibleFrom[static_cast<std::size_t>(lo - minHU)] <= hi;
                        vis[static_cast<std::size_t>(i)] = v ? 1 : 0;
                        any |= v;
                    }
                    if (!any) continue;
                    // Voxel i is a corner of cells i - 1 and i (those that exist).
                    for (int i = 0; i < nx; ++i)
                        mark[static_cast<std::size_t>(i)] = static_cast<std::uint8_t>(
                            (i < cx && vis[static_cast<std::size_t>(i)]) || (i >= 1 && i - 1 < cx && vis[static_cast<std::size_t>(i - 1)]));
                    std::uint8_t* rows[4] = {maskRow(j, k), maskRow(j1, k), maskRow(j, k1), maskRow(j1, k1)};
                    for (std::uint8_t* row : rows)
                        for (int i = 0; i < nx; ++i)
                            row[i] = static_cast<std::uint8_t>(row[i] & (mark[static_cast<std::size_t>(i)] ^ 1u));
                }
            }
        }
    }
}

FloatField computeRenderDistance(const Volume& volume, const TransferFunction& tf, Progress* progress) {
    // Distance to the nearest non-empty voxel = to the nearest 0 of the empty mask, built inside
    // the field's own buffer (no mask buffer beside the field).
    return distanceToZerosBuiltInPlace(
        volume.grid(), [&](std::uint8_t* mask) { detail::computeEmptyMaskInto(volume, tf, mask); }, progress);
}

} // namespace vcnav
