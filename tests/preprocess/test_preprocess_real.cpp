// Preprocessing on the real CT volumes beside the project (skipped when they are absent).
#include "support/support.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/engine/preprocess.hpp"
#include "vcnav/io/volume_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>

#include <cmath>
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
    return na + nb ? 2.0 * static_cast<double>(both) / static_cast<double>(na + nb) : 0.0;
}
} // namespace

TEST(PreprocessReal, AbdomenBowelGasFound) {
    const auto ct = test::sharedData("abdomen-ct-totalseg/example_ct.nii.gz");
    const auto seg = test::sharedData("abdomen-ct-totalseg/example_seg_colon_5de6e4d.nii.gz");
    if (!ct || !seg) GTEST_SKIP() << "abdomen-ct-totalseg not in ../shared/data";
    io::LoadedVolume v = io::loadVolume(*ct);
    io::LoadedVolume ref = io::loadVolume(*seg);
    ASSERT_EQ(v.volume.dims(), ref.volume.dims());
    const PreprocessResult r = preprocess(std::move(v.volume), {});
    Mask colon(r.lumen.grid(), 0);
    for (std::size_t i = 0; i < colon.size(); ++i) colon.values()[i] = ref.volume.values()[i] > 0 ? 1 : 0;
    std::size_t inColon = 0, lumenN = 0;
    for (std::size_t i = 0; i < colon.size(); ++i) {
        lumenN += r.lumen.values()[i];
        inColon += r.lumen.values()[i] && colon.values()[i];
    }
    const double d = dice(r.lumen, colon);
    std::printf("abdomen: %d components, lumen %.1f ml, %.0f%% of it inside the reference colon, Dice %.3f "
                "(the reference is the organ: air, content and wall)\n",
                r.lumenComponents, r.lumenVolumeMl, 100.0 * static_cast<double>(inColon) / static_cast<double>(std::max<std::size_t>(1, lumenN)), d);
    for (const auto& c : r.components)
        std::printf("  %s %.1f ml mean %.0f HU\n", c.reason.c_str(), c.volumeMl, c.meanAirHu);
    ASSERT_GE(r.lumenComponents, 1);
    // Bowel gas found: most of what is kept lies in the colon, and the agreement is modest.
    // 95% at 2026-12-24 (89% before the air pockets under the back were left out: six of the
    // 15 components, 23 ml, SegmentationOptions::besideBodyMm; the rest is small-bowel gas).
    EXPECT_GT(static_cast<double>(inColon) / static_cast<double>(lumenN), 0.92);
    EXPECT_TRUE(std::any_of(r.notes.begin(), r.notes.end(), [](const std::string& n) {
        return n.find("6 air pocket(s) beside the body left out") != std::string::npos;
    }));
    EXPECT_GT(d, 0.2);
    EXPECT_FALSE(r.centerline.frames.empty());
}

namespace {
// DICOM reading lands with the io issue; until then the chest series cannot be loaded here.
bool loadOrSkip(const std::filesystem::path& p, io::LoadedVolume& out, std::string& why) {
    try {
        out = io::loadVolume(p);
        return true;
    } catch (const InputError& e) {
        why = e.what();
        return false;
    }
}
} // namespace

TEST(PreprocessReal, ChestTracheaFoundAutomaticallyAndBySeed) {
    const auto dir = test::sharedData("chest-ct-lungfcp");
    if (!dir) GTEST_SKIP() << "chest-ct-lungfcp not in ../shared/data";
    io::LoadedVolume v;
    std::string why;
    if (!loadOrSkip(*dir, v, why)) {
        if (why.find("not implemented") != std::string::npos) GTEST_SKIP() << "cannot load the DICOM series yet: " << why;
        FAIL() << why;
    }
    const Volume ct = v.volume;
    const Grid& g = ct.grid();
    const PreprocessResult r = preprocess(ct, {});
    // The lungs are discarded (large, parenchyma-dark), the trachea is the air-filled tube kept.
    ASSERT_EQ(r.lumenComponents, 1);
    const LumenComponent& c = r.components[0];
    std::printf("chest: %s %.1f ml, mean %.0f HU, centerline %.1f mm, z extent %.0f mm\n", c.reason.c_str(), c.volumeMl,
                c.meanAirHu, r.centerlineLengthMm, (c.hi[2] - c.lo[2]) * g.spacing(2));
    EXPECT_GT(c.volumeMl, 5.0);
    EXPECT_LT(c.volumeMl, 150.0);
    // Near the midline of the body, long along z, tube-thin in x.
    const glm::dvec3 centre = g.localToWorld(g.extent() * 0.5);
    EXPECT_LT(std::abs(c.centroidWorld.x - centre.x), 40.0);
    EXPECT_GT((c.hi[2] - c.lo[2]) * g.spacing(2), 50.0);
    EXPECT_LT((c.hi[0] - c.lo[0]) * g.spacing(0), 60.0);
    EXPECT_GT(r.centerlineLengthMm, 50.0);
    EXPECT_GE(r.centerlineMinClearanceVoxels, 2.0);
    // A seed on that centerline selects the same tube.
    ASSERT_FALSE(r.centerline.frames.empty());
    SegmentationOptions o;
    o.seedsWorld = {r.centerline.frames[r.centerline.frames.size() / 2].pose.eye};
    const Segmentation s = segmentLumen(ct, o);
    ASSERT_EQ(s.components.size(), 1u);
    EXPECT_EQ(s.components[0].reason, "seed 1");
    EXPECT_GT(dice(s.lumen, r.lumen), 0.95);
}
