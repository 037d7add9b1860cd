#pragma once
// Run-length connected components (engine-internal). Written here rather than taken from ITK:
// the engine may not link ITK (DESIGN.md sec. 1), and labelling runs of voxels along x instead
// of single voxels needs memory proportional to the number of runs, not an int32 label per
// voxel (that alone would be 2x the size of the CT), and one union per touching pair of runs.
#include "vcnav/engine/volume.hpp"

#include <array>
#include <cstdint>
#include <vector>

namespace vcnav::detail {

// The runs of voxels along x of a set, row by row (row = j + ny * k).
struct RunSet {
    std::array<int, 3> dims{0, 0, 0};
    std::vector<std::size_t> rowStart; // rows + 1 entries: runs of row r are [rowStart[r], rowStart[r+1])
    std::vector<int> x0, x1;           // inclusive x range of each run
    std::vector<int> label;            // component of each run (after labelRuns), 0-based
    int components = 0;
    [[nodiscard]] std::size_t runs() const { return x0.size(); }
    [[nodiscard]] int rowOfRun(std::size_t run) const; // binary search in rowStart
};

// Runs of the voxels v with (m[v] & bits) != 0, within the box [lo, hi] (inclusive; rows and x
// outside it are empty). Parallel over rows.
[[nodiscard]] RunSet extractRuns(const Mask& m, std::uint8_t bits, std::array<int, 3> lo, std::array<int, 3> hi);
[[nodiscard]] RunSet extractRuns(const Mask& m, std::uint8_t bits);

// Connected components of the runs: 6-connectivity (faces) or 26 (faces, edges, corners).
void labelRuns(RunSet& rs, bool connectivity26);

// Per component: voxel count and index bounding box.
struct ComponentBox {
    std::size_t voxels = 0;
    std::array<int, 3> lo{1 << 30, 1 << 30, 1 << 30}, hi{-1, -1, -1};
};
[[nodiscard]] std::vector<ComponentBox> componentBoxes(const RunSet& rs);

// Component of the voxel (i, j, k), or -1 when it is not in the set.
[[nodiscard]] int componentAt(const RunSet& rs, int i, int j, int k);

} // namespace vcnav::detail
