// The clearance field's bounds against brute force, on all three grid kinds.
#include "scenes.hpp"
#include "vcnav/camera/camera.hpp"
#include "vcnav/engine/errors.hpp"

#include <gtest/gtest.h>
#include <random>

using namespace vcnav;
using namespace vcnav::camera;
using vcnav::test::GridVariant;

namespace {

// Random blobby lumen: union of random balls, so that walls have every orientation.
Mask blobLumen(const Grid& g, std::mt19937_64& rng, glm::dvec3 lo, glm::dvec3 hi, GridVariant v) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::vector<glm::dvec3> pts;
    for (int b = 0; b < 6; ++b) pts.push_back(test::boxToWorld(v, lo + (hi - lo) * glm::dvec3{u(rng), u(rng), u(rng)}));
    return test::tubeLumen(g, pts, [&](std::size_t) { return 3.0 + 3.0 * u(rng); });
}

class ClearanceBounds : public ::testing::TestWithParam<GridVariant> {};

TEST_P(ClearanceBounds, LowerBoundBelowExactAndSafeStepKeepsClearance) {
    const GridVariant v = GetParam();
    std::mt19937_64 rng(7);
    const glm::dvec3 lo(0.0), hi(24.0, 22.0, 20.0);
    const Grid g = test::makeGrid(v, lo, hi);
    const Mask lumen = blobLumen(g, rng, lo + 3.0, hi - 3.0, v);
    const ClearanceField field = ClearanceField::fromLumen(lumen);
    const FloatField edt = test::wallEdt(lumen);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    int validPoints = 0;
    for (int trial = 0; trial < 20000; ++trial) {
        const glm::dvec3 p = test::boxToWorld(v, lo + (hi - lo) * glm::dvec3{u(rng), u(rng), u(rng)});
        const ClearanceSample s = field.sample(p);
        const double exact = test::exactWallDistanceBelow(lumen, p, 40.0);
        ASSERT_LE(s.lowerBound, exact + 1e-9) << "trial " << trial;
        ASSERT_NEAR(s.trilinear, sampleTrilinear(edt, g.worldToIndex(p)), 1e-4);
        if (!field.valid(p)) continue;
        ++validPoints;
        // Walk the full safe step in a random direction: every point of it keeps the rule.
        const double step = field.safeStep(p);
        glm::dvec3 dir{u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
        dir = glm::normalize(dir);
        for (int k = 1; k <= 8; ++k) {
            const glm::dvec3 q = p + dir * (step * k / 8.0);
            // What is kept there: the local requirement (rectilinear grids) plus the margin.
            const double kept = field.keptAt(q);
            ASSERT_LE(kept, field.kept() + 1e-12);
            ASSERT_GE(test::exactWallDistanceBelow(lumen, q, kept + 1.0), kept - 1e-9);
            ASSERT_GE(sampleTrilinear(edt, g.worldToIndex(q)), kept - 1e-5);
            ASSERT_TRUE(g.containsIndex(g.worldToIndex(q)));
        }
    }
    EXPECT_GT(validPoints, 200);
}

TEST_P(ClearanceBounds, BoundIsTightAtVoxelCentres) {
    const GridVariant v = GetParam();
    std::mt19937_64 rng(3);
    const glm::dvec3 lo(0.0), hi(20.0, 20.0, 20.0);
    const Grid g = test::makeGrid(v, lo, hi);
    const Mask lumen = blobLumen(g, rng, lo + 3.0, hi - 3.0, v);
    const ClearanceField field = ClearanceField::fromLumen(lumen);
    for (int k = 2; k < g.dim(2) - 2; k += 3)
        for (int j = 2; j < g.dim(1) - 2; j += 3)
            for (int i = 2; i < g.dim(0) - 2; i += 3) {
                const glm::dvec3 p = g.indexToWorld(glm::dvec3(i, j, k));
                const double exact = test::exactWallDistanceBelow(lumen, p, 40.0);
                ASSERT_NEAR(field.sample(p).lowerBound, exact, 1e-4 * (1 + exact));
            }
}

INSTANTIATE_TEST_SUITE_P(Grids, ClearanceBounds,
                         ::testing::Values(GridVariant::Cubic, GridVariant::Anisotropic, GridVariant::Rectilinear),
                         [](const auto& pinfo) { return std::string(test::variantName(pinfo.param)); });

TEST(Clearance, RejectsFieldsThatAreNotDistanceFields) {
    FloatField f(Grid::uniform({8, 8, 8}, glm::dvec3(1.0)), 0.0f);
    f.at(4, 4, 4) = 5.0f; // jumps by 5 mm over a 1 mm gap
    EXPECT_THROW(ClearanceField{f}, InputError);
    FloatField neg(Grid::uniform({8, 8, 8}, glm::dvec3(1.0)), -1.0f);
    EXPECT_THROW(ClearanceField{neg}, InputError);
    FloatField thin(Grid::uniform({8, 8, 1}, glm::dvec3(1.0)), 0.0f);
    EXPECT_THROW(ClearanceField{thin}, InputError);
}

TEST(Clearance, OutsideTheGridIsInvalid) {
    Mask lumen(Grid::uniform({20, 20, 20}, glm::dvec3(1.0)), 1); // all lumen: the box is the wall
    const ClearanceField field = ClearanceField::fromLumen(lumen);
    EXPECT_TRUE(field.valid(glm::dvec3(10, 10, 10)));
    EXPECT_FALSE(field.valid(glm::dvec3(1, 10, 10)));
    EXPECT_FALSE(field.valid(glm::dvec3(-5, 10, 10)));
    EXPECT_FALSE(field.valid(glm::dvec3(NAN, 10, 10)));
    EXPECT_NEAR(field.certified(glm::dvec3(10, 10, 3.5)), 3.5, 1e-9);
}

TEST(Orientation, RoundTripsPoses) {
    std::mt19937_64 rng(5);
    std::normal_distribution<double> n(0.0, 1.0);
    for (int i = 0; i < 1000; ++i) {
        CameraPose p;
        p.forward = {n(rng), n(rng), n(rng)};
        p.up = {n(rng), n(rng), n(rng)};
        const CameraPose o = p.orthonormalized();
        const CameraPose r = poseOf(glm::dvec3(0.0), orientationOf(p));
        ASSERT_LT(glm::length(r.forward - o.forward), 1e-9);
        ASSERT_LT(glm::length(r.up - o.up), 1e-9);
    }
}

} // namespace
