// Preprocessing on the colon phantom (engine/phantom.hpp): the lumen against the phantom's true
// lumen and the centerline against its course and its wall.
#include "vcnav/engine/centerline.hpp"
#include "vcnav/engine/distance_transform.hpp"
#include "vcnav/engine/phantom.hpp"
#include "vcnav/engine/preprocess.hpp"

#include <gtest/gtest.h>

#include <cstdio>

using namespace vcnav;

namespace {

double dice(const Mask& a, const Mask& b) {
    std::size_t both = 0, na = 0, nb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        both += a.values()[i] && b.values()[i];
        na += a.values()[i] != 0;
        nb += b.values()[i] != 0;
    }
    return 2.0 * static_cast<double>(both) / static_cast<double>(na + nb);
}

void checkPhantom(const ColonPhantomOptions& po, double minDice) {
    const Phantom ph = makeColonPhantom(po);
    const PreprocessResult r = preprocess(ph.volume, {});
    const double d = dice(r.lumen, ph.lumen);
    std::printf("colon phantom (scale %.2f%s%s): Dice %.4f, %d component(s), centerline %.0f mm (phantom course %.0f mm), "
                "min clearance %.2f voxel widths\n",
                po.scale, po.anisotropic ? ", anisotropic" : "", po.taggedFluid ? ", tagged fluid" : "", d, r.lumenComponents,
                r.centerlineLengthMm, ph.path.frames.size() * 2.5, r.centerlineMinClearanceVoxels);
    EXPECT_GE(d, minDice);
    ASSERT_GE(r.centerline.frames.size(), 10u);
    // End to end: the ends lie near the phantom's rectum and caecum (the phantom's own flight
    // starts and ends on the course line; ours trims only where the clearance demands).
    const glm::dvec3 a = r.centerline.frames.front().pose.eye, b = r.centerline.frames.back().pose.eye;
    const glm::dvec3 pa = ph.path.frames.front().pose.eye, pb = ph.path.frames.back().pose.eye;
    const double ends = std::min(glm::length(a - pa) + glm::length(b - pb), glm::length(a - pb) + glm::length(b - pa));
    EXPECT_LT(ends, 80.0) << "centerline ends are not at the colon's ends";
    EXPECT_GT(r.centerlineLengthMm, 0.85 * (ph.path.frames.size() - 1) * 2.5);
    // Inside the TRUE lumen, never within two voxel widths of its wall (conservative bound of
    // the exact distance to the true lumen's non-lumen voxels).
    const FloatField truth = distanceToZeros(ph.lumen);
    double worst = 1e9;
    for (const auto& f : r.centerline.frames) {
        const double w = truth.grid().voxelWidthAt(truth.grid().worldToIndex(f.pose.eye));
        worst = std::min(worst, navClearanceAt(truth, f.pose.eye) / w);
    }
    EXPECT_GT(worst, 2.0);
    if (po.taggedFluid) {
        // Cleansed: the fluid in the lumen renders as air.
        std::size_t fluid = 0, cleansed = 0;
        for (std::size_t i = 0; i < ph.volume.size(); ++i)
            if (ph.lumen.values()[i] && ph.volume.values()[i] > 400) {
                ++fluid;
                cleansed += r.renderVolume.values()[i] < -500;
            }
        ASSERT_GT(fluid, 1000u);
        EXPECT_GT(r.fluidVoxels, fluid / 2);
        EXPECT_GT(static_cast<double>(cleansed) / static_cast<double>(fluid), 0.99);
    }
}

} // namespace

TEST(PreprocessPhantom, ColonLumenDiceAndCenterline) {
    ColonPhantomOptions o;
    o.scale = 0.5;
    checkPhantom(o, 0.97);
}

TEST(PreprocessPhantom, ColonAnisotropicWithTaggedFluid) {
    ColonPhantomOptions o;
    o.scale = 0.4;
    o.anisotropic = true;
    o.taggedFluid = true;
    checkPhantom(o, 0.97);
}
