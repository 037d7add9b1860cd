#include "vcnav/engine/distance_transform.hpp"

#include <algorithm>
#include <cmath>
#include <gtest/gtest.h>
#include <random>
#include <vector>

using namespace vcnav;

namespace {
// Brute force: squared distance in local mm to the nearest feature voxel.
double bruteSquared(const Mask& m, int i, int j, int k) {
    const Grid& g = m.grid();
    double best = INFINITY;
    for (int z = 0; z < g.dim(2); ++z)
        for (int y = 0; y < g.dim(1); ++y)
            for (int x = 0; x < g.dim(0); ++x) {
                if (!m.at(x, y, z)) continue;
                const double dx = g.coord(0, x) - g.coord(0, i), dy = g.coord(1, y) - g.coord(1, j),
                             dz = g.coord(2, z) - g.coord(2, k);
                best = std::min(best, dx * dx + dy * dy + dz * dz);
            }
    return best;
}

void expectExact(const Mask& m) {
    const FloatField sq = squaredDistanceTransform(m);
    const FloatField d = distanceTransform(m);
    const Grid& g = m.grid();
    for (int k = 0; k < g.dim(2); ++k)
        for (int j = 0; j < g.dim(1); ++j)
            for (int i = 0; i < g.dim(0); ++i) {
                const double b = bruteSquared(m, i, j, k);
                ASSERT_EQ(static_cast<double>(sq.at(i, j, k)), b) << i << "," << j << "," << k;
                if (std::isinf(b)) {
                    ASSERT_TRUE(std::isinf(d.at(i, j, k)));
                    continue;
                }
                ASSERT_LE(static_cast<double>(d.at(i, j, k)), std::sqrt(b));
                ASSERT_NEAR(static_cast<double>(d.at(i, j, k)), std::sqrt(b), 1e-5 * (1 + std::sqrt(b)));
            }
}
} // namespace

TEST(DistanceTransform, ExactOnRandomMasksWithIntegerSpacings) {
    std::mt19937 rng(7);
    for (int trial = 0; trial < 20; ++trial) {
        std::uniform_int_distribution<int> dim(1, 12), sp(1, 3);
        const std::array<int, 3> dims{dim(rng), dim(rng), dim(rng)};
        const glm::dvec3 spacing{sp(rng), sp(rng), sp(rng)};
        const Grid g = Grid::uniform(dims, spacing);
        Mask m(g);
        std::bernoulli_distribution on(trial % 2 ? 0.02 : 0.2);
        for (auto& v : m.values()) v = on(rng) ? 1 : 0;
        expectExact(m);
    }
}

TEST(DistanceTransform, ExactOnRectilinearIntegerCoordinates) {
    std::mt19937 rng(11);
    for (int trial = 0; trial < 10; ++trial) {
        std::array<std::vector<double>, 3> c;
        for (auto& axis : c) {
            const int n = std::uniform_int_distribution<int>(2, 10)(rng);
            double x = 0;
            for (int i = 0; i < n; ++i) {
                axis.push_back(x);
                x += std::uniform_int_distribution<int>(1, 5)(rng);
            }
        }
        Mask m(Grid::rectilinear(c));
        std::bernoulli_distribution on(0.05);
        for (auto& v : m.values()) v = on(rng) ? 1 : 0;
        expectExact(m);
    }
}

// Wider than one x block of the strided passes (16 lines), with a ragged last block, and lines
// that are all feature, all background, or feature and background only.
TEST(DistanceTransform, ExactAcrossLineBlocks) {
    std::mt19937 rng(3);
    for (int trial = 0; trial < 6; ++trial) {
        std::uniform_int_distribution<int> dim(17, 37), sp(1, 2);
        const std::array<int, 3> dims{dim(rng), dim(rng) / 2, dim(rng) / 3};
        const glm::dvec3 spacing{sp(rng), sp(rng), sp(rng)};
        const Grid g = Grid::uniform(dims, spacing);
        Mask m(g);
        std::bernoulli_distribution on(trial % 3 == 0 ? 0.001 : trial % 3 == 1 ? 0.01 : 0.5);
        for (auto& v : m.values()) v = on(rng) ? 1 : 0;
        for (int k = 0; k < g.dim(2); ++k) m.at(3, 2, k) = 1; // one all-feature z line
        expectExact(m);
    }
}

TEST(DistanceTransform, NoFeatureGivesInfinity) {
    Mask m(Grid::uniform({4, 4, 4}, glm::dvec3(1.0)));
    const FloatField d = distanceTransform(m);
    for (float v : d.values()) EXPECT_TRUE(std::isinf(v));
}

// The render field's variant that builds the mask inside its own output buffer: the same values
// as distanceToZeros, bit for bit, on grids with one row, one voxel per row, one voxel, many
// rounds of the tail copy (a tall grid with short rows), rectilinear axes and all-zero/all-one masks.
TEST(DistanceTransform, BuiltInPlaceEqualsDistanceToZeros) {
    std::mt19937 rng(11);
    std::vector<Grid> grids = {Grid::uniform({1, 1, 1}, glm::dvec3(1.0)), Grid::uniform({1, 7, 5}, glm::dvec3(0.7, 1.1, 2.0)),
                               Grid::uniform({9, 1, 1}, glm::dvec3(0.5)), Grid::uniform({3, 900, 1300}, glm::dvec3(1.0)),
                               Grid::uniform({37, 23, 19}, glm::dvec3(0.7, 0.7, 1.25)),
                               Grid::rectilinear({std::vector<double>{0, 1, 3, 4.5, 8}, std::vector<double>{0, 2, 3, 7},
                                                  std::vector<double>{0, 0.5, 2, 2.25, 6, 9}})};
    for (const Grid& g : grids)
        for (double p : {0.0, 0.05, 0.5, 0.95, 1.0}) {
            Mask m(g);
            std::bernoulli_distribution on(p);
            for (auto& v : m.values()) v = on(rng) ? 1 : 0;
            const FloatField want = distanceToZeros(m);
            const FloatField got = distanceToZerosBuiltInPlace(
                g, [&](std::uint8_t* mask) { std::copy(m.values().begin(), m.values().end(), mask); });
            ASSERT_EQ(got.grid().dims(), g.dims());
            ASSERT_EQ(got.values(), want.values()) << g.dim(0) << "x" << g.dim(1) << "x" << g.dim(2) << " p " << p;
        }
}
