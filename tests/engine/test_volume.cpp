#include "vcnav/engine/errors.hpp"
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/volume.hpp"

#include <gtest/gtest.h>

using namespace vcnav;

TEST(Grid, CubicMappingRoundTrips) {
    const Grid g = Grid::uniform({10, 20, 30}, glm::dvec3(0.5), glm::dvec3(-500.0, -250.0, 100.0));
    EXPECT_EQ(g.kind(), GridKind::Cubic);
    const glm::dvec3 idx(3.25, 7.5, 29.0);
    const glm::dvec3 w = g.indexToWorld(idx);
    EXPECT_DOUBLE_EQ(w.x, -500.0 + 1.625);
    EXPECT_DOUBLE_EQ(w.y, -250.0 + 3.75);
    EXPECT_DOUBLE_EQ(w.z, 100.0 + 14.5);
    const glm::dvec3 back = g.worldToIndex(w);
    for (int a = 0; a < 3; ++a) EXPECT_NEAR(back[a], idx[a], 1e-12);
}

TEST(Grid, RegularWithDirection) {
    // Axes permuted and flipped: x -> -y, y -> x, z -> z.
    const glm::dmat3 dir(glm::dvec3(0, -1, 0), glm::dvec3(1, 0, 0), glm::dvec3(0, 0, 1));
    const Grid g = Grid::uniform({4, 5, 6}, {0.7, 0.7, 2.0}, {10, 20, 30}, dir);
    EXPECT_EQ(g.kind(), GridKind::Regular);
    const glm::dvec3 w = g.indexToWorld({1, 2, 3});
    EXPECT_NEAR(w.x, 10 + 1.4, 1e-12);
    EXPECT_NEAR(w.y, 20 - 0.7, 1e-12);
    EXPECT_NEAR(w.z, 30 + 6.0, 1e-12);
    const glm::dvec3 i = g.worldToIndex(w);
    EXPECT_NEAR(i.x, 1, 1e-12);
    EXPECT_NEAR(i.y, 2, 1e-12);
    EXPECT_NEAR(i.z, 3, 1e-12);
}

TEST(Grid, RectilinearPerAxisLookup) {
    const Grid g = Grid::rectilinear({std::vector<double>{0, 1, 2}, std::vector<double>{0, 1, 2},
                                      std::vector<double>{5.0, 5.5, 7.0, 12.0}});
    EXPECT_EQ(g.kind(), GridKind::Rectilinear);
    EXPECT_DOUBLE_EQ(g.origin().z, 5.0); // the first coordinate moves into the origin
    EXPECT_DOUBLE_EQ(g.localToIndex(2, 0.25), 0.5);
    EXPECT_DOUBLE_EQ(g.localToIndex(2, 1.25), 1.5);
    EXPECT_DOUBLE_EQ(g.localToIndex(2, 4.5), 2.5);
    EXPECT_DOUBLE_EQ(g.indexToLocal(2, 2.5), 4.5);
    EXPECT_DOUBLE_EQ(g.localToIndex(2, 7.0), 3.0);
    EXPECT_DOUBLE_EQ(g.voxelWidthAt({0, 0, 2.2}), 5.0);
    EXPECT_DOUBLE_EQ(g.voxelWidthAt({0, 0, 0.2}), 1.0);
    for (double x = -1.0; x < 9.0; x += 0.37) EXPECT_NEAR(g.indexToLocal(2, g.localToIndex(2, x)), x, 1e-12);
}

TEST(Grid, RectilinearWithEqualGapsIsUniform) {
    const Grid g = Grid::rectilinear({std::vector<double>{0, 1, 2}, std::vector<double>{0, 1, 2},
                                      std::vector<double>{-3, -1, 1, 3}});
    EXPECT_EQ(g.kind(), GridKind::Regular);
    EXPECT_DOUBLE_EQ(g.spacing(2), 2.0);
}

TEST(Grid, RejectsBadGeometry) {
    EXPECT_THROW(Grid::uniform({0, 1, 1}, glm::dvec3(1.0)), InputError);
    EXPECT_THROW(Grid::uniform({1, 1, 1}, glm::dvec3(0.0)), InputError);
    EXPECT_THROW(Grid::uniform({1, 1, 1}, glm::dvec3(std::nan(""))), InputError);
    EXPECT_THROW(Grid::uniform({1, 1, 1}, glm::dvec3(1.0), glm::dvec3(INFINITY)), InputError);
    EXPECT_THROW(Grid::uniform({1, 1, 1}, glm::dvec3(1.0), glm::dvec3(0.0), glm::dmat3(2.0)), InputError);
    EXPECT_THROW(Grid::rectilinear({std::vector<double>{0, 1}, std::vector<double>{0, 1}, std::vector<double>{0, 0}}),
                 InputError);
}

TEST(Sampling, TrilinearReproducesLinearFunction) {
    const Grid g = Grid::rectilinear({std::vector<double>{0, 1, 3, 4}, std::vector<double>{0, 2, 3},
                                      std::vector<double>{0, 0.5, 5}});
    Volume v(g);
    // HU linear in local coordinates is reproduced exactly by per-cell linear interpolation.
    for (int k = 0; k < 3; ++k)
        for (int j = 0; j < 3; ++j)
            for (int i = 0; i < 4; ++i)
                v.at(i, j, k) = static_cast<std::int16_t>(10 * g.coord(0, i) + 20 * g.coord(1, j) + 2 * g.coord(2, k));
    const glm::dvec3 local(2.0, 2.5, 3.0);
    EXPECT_NEAR(sampleTrilinear(v, g.localToIndex(local)), 10 * 2.0 + 20 * 2.5 + 2 * 3.0, 1e-4);
    EXPECT_NEAR(sampleWorld(v, g.localToWorld(local)), 76.0, 1e-4);
}

TEST(VolumeSize, RefusesAbsurdSizes) {
    EXPECT_THROW(checkVolumeSize({0, 10, 10}, 2), InputError);
    EXPECT_THROW(checkVolumeSize({100000, 10, 10}, 2), InputError);
    EXPECT_THROW(checkVolumeSize({65536, 65536, 65536}, 2), InputError);
    EXPECT_EQ(checkVolumeSize({512, 512, 100}, 2), 512u * 512u * 100u);
}

// The camera's axes from vectors whose length overflows or underflows in double: the same
// axes as from the same directions at ordinary length (found by an audit: a forward of
// (1e300, 1e300, 0) fell back to +z without a word, an up of (1e300, 1e300, 0) to an axis),
// and ordinary vectors keep their exact unit vectors.
TEST(CameraPoseAxes, ExtremeLengthsKeepTheirDirection) {
    auto axes = [](glm::dvec3 f, glm::dvec3 u) {
        CameraPose p;
        p.forward = f;
        p.up = u;
        return p.orthonormalized();
    };
    const CameraPose ref = axes({1, 1, 0}, {0, 0, 1});
    for (const double s : {1e300, 1e200, 1e-160, 1e-300, 5e-324 * 4}) {
        SCOPED_TRACE(s);
        const CameraPose o = axes(glm::dvec3(s, s, 0), glm::dvec3(0, 0, s));
        EXPECT_EQ(o.forward, ref.forward);
        EXPECT_EQ(o.up, ref.up);
    }
    const CameraPose q = axes({0.3, -0.4, 1.2}, {0.1, 2.0, 0.2});
    EXPECT_EQ(q.forward, glm::dvec3(0.3, -0.4, 1.2) / glm::length(glm::dvec3(0.3, -0.4, 1.2)));
    // Up parallel to forward, or zero: a world axis (by design), however long the vectors.
    EXPECT_NEAR(glm::dot(axes({1e300, 0, 0}, {1e300, 0, 0}).up, glm::dvec3(1, 0, 0)), 0.0, 1e-12);
    EXPECT_NEAR(glm::length(axes({0, 0, 1}, {0, 0, 0}).up), 1.0, 1e-12);
}
