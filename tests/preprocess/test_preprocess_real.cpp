// Preprocessing on the real CT volumes beside the project (skipped when they are absent).
#include "support/support.hpp"
#include "vcnav/engine/preprocess.hpp"
#include "vcnav/io/volume_io.hpp"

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
    EXPECT_GT(static_cast<double>(inColon) / static_cast<double>(lumenN), 0.6);
    EXPECT_GT(d, 0.2);
    EXPECT_FALSE(r.centerline.frames.empty());
}
