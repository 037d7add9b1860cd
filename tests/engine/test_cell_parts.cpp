// The visible parts of a cell (LEAP's sub-cell depth): every point of the cell whose HU, as
// the renderer computes it, has opacity > 0 lies in the box of the parts visibleParts keeps.
#include "vcnav/engine/cell_parts.hpp"
#include "vcnav/engine/transfer_function.hpp"

#include <gtest/gtest.h>

#include <random>

using vcnav::TransferFunction;
using vcnav::detail::PartBox;
using vcnav::detail::visibleParts;

namespace {

// huAt's arithmetic: float lerps at float fractions (renderer_impl.hpp).
float huAtFractions(const double c[8], float fx, float fy, float fz) {
    const float c000 = float(c[0]), c100 = float(c[1]), c010 = float(c[2]), c110 = float(c[3]);
    const float c001 = float(c[4]), c101 = float(c[5]), c011 = float(c[6]), c111 = float(c[7]);
    const float x00 = c000 + fx * (c100 - c000), x10 = c010 + fx * (c110 - c010);
    const float x01 = c001 + fx * (c101 - c001), x11 = c011 + fx * (c111 - c011);
    const float y0 = x00 + fy * (x10 - x00), y1 = x01 + fy * (x11 - x01);
    return y0 + fz * (y1 - y0);
}

} // namespace

TEST(CellParts, EveryVisiblePointLiesInTheKeptParts) {
    const TransferFunction tf = TransferFunction::colonDefault();
    const int minHU = -1200, maxHU = 1200;
    auto visible = [&](int lo, int hi) { return tf.anyOpacityIn(double(lo), double(hi)); };
    std::mt19937 rng(7);
    std::uniform_int_distribution<int> part(1, 4), air(-1100, -900), tissue(-200, 400), pick(0, 3);
    std::uniform_real_distribution<float> frac(0.0f, 1.0f);
    std::size_t visiblePoints = 0, narrowed = 0;
    for (int cell = 0; cell < 4000; ++cell) {
        // Wall cells: each corner air or tissue, so the surface crosses most cells somewhere.
        double c[8];
        for (double& v : c) v = pick(rng) == 0 ? tissue(rng) : air(rng);
        const int parts[3] = {part(rng), part(rng), part(rng)};
        const PartBox box = visibleParts(c, parts, minHU, maxHU, visible);
        bool anyVisible = false;
        for (int q = 0; q < 400; ++q) {
            const float f[3] = {frac(rng), frac(rng), frac(rng)};
            if (!(tf.opacityAt(double(huAtFractions(c, f[0], f[1], f[2]))) > 0.0)) continue;
            anyVisible = true;
            ++visiblePoints;
            ASSERT_TRUE(box.any) << "cell " << cell;
            for (int a = 0; a < 3; ++a) {
                // The part holding fraction f: [i/p, (i+1)/p]. A point on a boundary between two
                // parts belongs to both, so the test asks for the closed interval.
                const float lo = float(box.lo[a]) / float(parts[a]), hi = float(box.hi[a] + 1) / float(parts[a]);
                ASSERT_GE(f[a], lo) << "cell " << cell << " axis " << a;
                ASSERT_LE(f[a], hi) << "cell " << cell << " axis " << a;
            }
        }
        if (anyVisible && box.any)
            for (int a = 0; a < 3; ++a) narrowed += (box.lo[a] > 0 || box.hi[a] + 1 < parts[a]) ? 1 : 0;
    }
    EXPECT_GT(visiblePoints, 10000u);
    EXPECT_GT(narrowed, 200u) << "the parts must actually narrow the box of many wall cells";
}

TEST(CellParts, ConstantCellsAndOnePart) {
    const TransferFunction tf = TransferFunction::colonDefault();
    auto visible = [&](int lo, int hi) { return tf.anyOpacityIn(double(lo), double(hi)); };
    const int parts[3] = {3, 2, 4};
    double airCell[8], tissueCell[8];
    for (int q = 0; q < 8; ++q) {
        airCell[q] = -1000.0;
        tissueCell[q] = 100.0;
    }
    EXPECT_FALSE(visibleParts(airCell, parts, -1200, 1200, visible).any);
    const PartBox full = visibleParts(tissueCell, parts, -1200, 1200, visible);
    ASSERT_TRUE(full.any);
    for (int a = 0; a < 3; ++a) {
        EXPECT_EQ(full.lo[a], 0);
        EXPECT_EQ(full.hi[a], parts[a] - 1);
    }
    // One corner of tissue (+x+y+z), the rest air: HU = -1100 + 1200 fx fy fz, visible (above
    // -750) only where fx fy fz > 0.29, so no part with a fraction below 0.25 on any axis.
    double corner[8];
    for (int q = 0; q < 8; ++q) corner[q] = q == 7 ? 100.0 : -1100.0;
    const int four[3] = {4, 4, 4};
    const PartBox c = visibleParts(corner, four, -1200, 1200, visible);
    ASSERT_TRUE(c.any);
    for (int a = 0; a < 3; ++a) {
        EXPECT_GT(c.lo[a], 0);
        EXPECT_EQ(c.hi[a], 3);
    }
}
