// Lumen segmentation, cleansing, navigation field and centerline on synthetic scenes: a body
// of soft tissue in air, a curved air-filled tube (the colon) inside it, two lung-like blobs of
// parenchyma at the top, small air bubbles, CT noise.
#include "vcnav/engine/centerline.hpp"
#include "vcnav/engine/distance_transform.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/engine/patient_position.hpp"
#include "vcnav/engine/preprocess.hpp"
#include "vcnav/engine/renderer.hpp"
#include "vcnav/engine/segmentation.hpp"

#include <gtest/gtest.h>

#include <cmath>
#include <random>

using namespace vcnav;

namespace {

struct SynthScene {
    Volume ct;
    Mask tube;  // true lumen (air and fluid)
    Mask fluid; // tagged fluid part of the tube
    Mask lungs;
    glm::dvec3 tubeStart{0.0}, tubeEnd{0.0}; // world points of the tube axis ends
};

// Tube axis: a half-turn arc in the z-x plane (world); tube radius 7 mm.
glm::dvec3 axisPoint(double t, glm::dvec3 c) { return c + glm::dvec3(22.0 * std::cos(M_PI * t), 0.0, -24.0 + 30.0 * t); }

// fluidSide: +1 the pool in the posterior (+y) half of the tube (supine), -1 anterior (prone).
SynthScene makeScene(const Grid& g, bool fluid, std::uint32_t seed = 1, bool secondTube = false, double fluidSide = 1.0) {
    SynthScene s;
    s.ct = Volume(g, -1000);
    s.tube = Mask(g, 0);
    s.fluid = Mask(g, 0);
    s.lungs = Mask(g, 0);
    std::mt19937 rng(seed);
    std::normal_distribution<double> noise(0.0, 20.0);
    const glm::dvec3 ext = g.extent();
    const glm::dvec3 c = g.localToWorld(ext * 0.5);
    std::vector<glm::dvec3> axis;
    for (int i = 0; i <= 200; ++i) axis.push_back(axisPoint(i / 200.0, c));
    s.tubeStart = axis.front();
    s.tubeEnd = axis.back();
    std::vector<glm::dvec3> bubbles;
    for (int b = 0; b < 6; ++b)
        bubbles.push_back(c + glm::dvec3{std::uniform_real_distribution<double>(-20, 20)(rng), 12.0,
                                         std::uniform_real_distribution<double>(-20, 20)(rng)});
    for (int k = 0; k < g.dim(2); ++k)
        for (int j = 0; j < g.dim(1); ++j)
            for (int i = 0; i < g.dim(0); ++i) {
                const glm::dvec3 p = g.indexToWorld(glm::dvec3(i, j, k));
                const glm::dvec3 r = p - c;
                double hu = -1000.0;
                const double ex = r.x / (0.46 * ext.x), ey = r.y / (0.42 * ext.y);
                if (ex * ex + ey * ey < 1.0) hu = 40.0; // body, the whole z range
                bool inTube = false;
                double best = 1e9;
                for (const auto& a : axis) best = std::min(best, glm::length(p - a));
                const double tubeR = 7.0;
                if (best < tubeR && ex * ex + ey * ey < 1.0) inTube = true;
                // A second, separate tube (another colon segment), for the seed test.
                if (secondTube && glm::length(glm::dvec2(r.x, r.y) - glm::dvec2(0.0, -14.0)) < 4.0 && std::abs(r.z) < 10.0)
                    inTube = true;
                if (inTube) {
                    hu = -1000.0;
                    s.tube.at(i, j, k) = 1;
                    if (fluid && fluidSide * r.y > 2.0) { // the lower half of the tube: a pool
                        hu = 500.0;
                        s.fluid.at(i, j, k) = 1;
                    }
                }
                // Lungs: two blobs at the top (superior = +z), parenchyma -860 HU.
                for (double side : {-1.0, 1.0}) {
                    const glm::dvec3 lc = c + glm::dvec3(side * 0.22 * ext.x, 0.0, 0.5 * ext.z);
                    const glm::dvec3 q = (p - lc) / glm::dvec3(0.18 * ext.x, 0.3 * ext.y, 0.25 * ext.z);
                    if (glm::dot(q, q) < 1.0 && hu > -500) {
                        hu = -860.0;
                        s.lungs.at(i, j, k) = 1;
                    }
                }
                for (const auto& b : bubbles)
                    if (glm::length(p - b) < 1.2) hu = -1000.0;
                s.ct.at(i, j, k) = static_cast<std::int16_t>(std::lround(hu + noise(rng)));
            }
    return s;
}

double dice(const Mask& a, const Mask& b) {
    std::size_t both = 0, na = 0, nb = 0;
    for (std::size_t i = 0; i < a.size(); ++i) {
        both += a.values()[i] && b.values()[i];
        na += a.values()[i] != 0;
        nb += b.values()[i] != 0;
    }
    return 2.0 * static_cast<double>(both) / static_cast<double>(na + nb);
}

std::size_t overlap(const Mask& a, const Mask& b) {
    std::size_t n = 0;
    for (std::size_t i = 0; i < a.size(); ++i) n += a.values()[i] && b.values()[i];
    return n;
}

const Grid kGrid = Grid::uniform({72, 64, 70}, glm::dvec3(1.0), glm::dvec3(-36, -32, -35));

} // namespace

TEST(Segmentation, KeepsTheTubeAndDiscardsLungsBubblesAndOutside) {
    const SynthScene s = makeScene(kGrid, false);
    const Segmentation seg = segmentLumen(s.ct, {});
    ASSERT_EQ(seg.components.size(), 1u);
    EXPECT_EQ(seg.components[0].reason, "air");
    EXPECT_GT(dice(seg.lumen, s.tube), 0.95);
    EXPECT_EQ(overlap(seg.lumen, s.lungs), 0u);
    EXPECT_EQ(seg.lumen.at(0, 0, 0), 0); // outside air
}

// Air between the patient's back and the table: closed off in every axial slice (the body lies
// on the table on both sides of it), so inside the body by the slice rule, but along the outside.
struct BackScene {
    Volume ct;
    Mask loop, pocket;
};
// A body (semi-axes 38 x 30 mm, front skin at y = -30) flat on a table top at y = 24..28, a 3 mm
// gap under the back (|x| < 14), and, when loopRadius > 0, a bowel loop along z of that radius
// centred at y = loopY.
BackScene backScene(double loopRadius, double loopY) {
    const Grid g = Grid::uniform({90, 70, 40}, glm::dvec3(1.0), glm::dvec3(-45, -35, -20));
    BackScene s{Volume(g, -1000), Mask(g, 0), Mask(g, 0)};
    std::mt19937 rng(5);
    std::normal_distribution<double> noise(0.0, 20.0);
    for (int k = 0; k < g.dim(2); ++k)
        for (int j = 0; j < g.dim(1); ++j)
            for (int i = 0; i < g.dim(0); ++i) {
                const glm::dvec3 p = g.indexToWorld(glm::dvec3(i, j, k));
                double hu = -1000.0;
                const double ex = p.x / 38.0, ey = p.y / 30.0;
                const bool body = ex * ex + ey * ey < 1.0 && p.y < 24.0; // flat back on the table
                if (body) hu = 40.0;
                if (p.y >= 24.0 && p.y < 28.0 && std::abs(p.x) < 40.0) hu = 100.0; // the table top
                if (body && p.y >= 21.0 && std::abs(p.x) < 14.0) {
                    hu = -1000.0;
                    s.pocket.at(i, j, k) = 1;
                }
                if (loopRadius > 0.0 && glm::length(glm::dvec2(p.x, p.y - loopY)) < loopRadius && std::abs(p.z) < 17.0) {
                    hu = -1000.0;
                    s.loop.at(i, j, k) = 1;
                }
                s.ct.at(i, j, k) = static_cast<std::int16_t>(std::lround(hu + noise(rng)));
            }
    return s;
}

// The automatic rule leaves the pocket out; a bowel loop 6 mm under the front skin (its near
// edge within 10 mm of the outside, about a fifth of it) stays, and a seed keeps the pocket.
TEST(Segmentation, LeavesOutAirBetweenTheBackAndTheTable) {
    const BackScene s = backScene(7.0, -17.0);
    const Segmentation seg = segmentLumen(s.ct, {});
    ASSERT_EQ(seg.components.size(), 1u);
    EXPECT_GT(dice(seg.lumen, s.loop), 0.9);
    EXPECT_EQ(overlap(seg.lumen, s.pocket), 0u);
    ASSERT_EQ(seg.notes.size(), 1u);
    EXPECT_NE(seg.notes[0].find("1 air pocket(s) beside the body left out"), std::string::npos) << seg.notes[0];
    // Without the rule the pocket is kept as a second component (so the rule, not another test,
    // left it out); a seed in it keeps it too.
    SegmentationOptions off;
    off.besideBodyMaxFraction = 1.0;
    EXPECT_EQ(segmentLumen(s.ct, off).components.size(), 2u);
    SegmentationOptions seeded;
    seeded.seedsWorld = {glm::dvec3(0.0, 22.5, 0.0)};
    const Segmentation kept = segmentLumen(s.ct, seeded);
    ASSERT_EQ(kept.components.size(), 1u);
    EXPECT_GT(dice(kept.lumen, s.pocket), 0.8) << kept.components[0].volumeMl << " ml kept";
}

// With nothing else in the body the pocket is still left out: the airway rule (the largest
// region of dark interior air, for a chest CT) does not take it back.
TEST(Segmentation, APocketAloneIsNotTakenForAnAirway) {
    const BackScene s = backScene(0.0, 0.0);
    const Segmentation seg = segmentLumen(s.ct, {});
    EXPECT_EQ(seg.components.size(), 0u);
    EXPECT_EQ(overlap(seg.lumen, s.pocket), 0u);
}

// A narrow loop (10 mm across) 4 mm under the skin of a thin abdominal wall: 60-70% of its
// voxels lie within 10 mm of the outside (measured: dropped at a bound of 0.6, kept at 0.7),
// under the 0.75 that marks a pocket; kept.
TEST(Segmentation, KeepsANarrowLoopUnderAThinAbdominalWall) {
    const BackScene s = backScene(5.0, -21.0);
    const Segmentation seg = segmentLumen(s.ct, {});
    ASSERT_EQ(seg.components.size(), 1u);
    EXPECT_GT(dice(seg.lumen, s.loop), 0.85);
}

TEST(Segmentation, SeedsSelectComponents) {
    const SynthScene s = makeScene(kGrid, false, 2, true);
    // Automatic: both tubes.
    const Segmentation all = segmentLumen(s.ct, {});
    EXPECT_EQ(all.components.size(), 2u);
    // A seed in the small tube at the centre keeps only that one.
    SegmentationOptions o;
    o.seedsWorld = {kGrid.localToWorld(kGrid.extent() * 0.5) + glm::dvec3(0.5, -13.7, 1.0)};
    const Segmentation one = segmentLumen(s.ct, o);
    ASSERT_EQ(one.components.size(), 1u);
    EXPECT_EQ(one.components[0].reason, "seed 1");
    EXPECT_LT(one.components[0].volumeMl, 2.0); // the small tube: about 1 ml, the arc about 12 ml
    // A seed far from any air is an input error.
    o.seedsWorld = {glm::dvec3(30.0, 0.0, -30.0) + kGrid.origin() + glm::dvec3(0, 32, 0)};
    EXPECT_THROW((void)segmentLumen(s.ct, o), InputError);
}

TEST(Segmentation, CleansingAddsFluidAndRevealsTheWall) {
    const SynthScene s = makeScene(kGrid, true, 3);
    Volume cleansed = s.ct;
    const Segmentation seg = segmentLumen(s.ct, {}, &cleansed);
    ASSERT_GE(seg.components.size(), 1u);
    EXPECT_GT(seg.fluidVoxels, 1000u);
    EXPECT_GT(dice(seg.lumen, s.tube), 0.93);
    // Cleansed: every fluid voxel is air-like now, the tissue under the pool is kept, and the
    // default transfer function sees the wall under the pool (non-empty voxels next to fluid).
    std::size_t fluidLeft = 0, wallSeen = 0, wallTotal = 0;
    const Mask empty = computeEmptyMask(cleansed, TransferFunction::colonDefault());
    for (int k = 1; k + 1 < kGrid.dim(2); ++k)
        for (int j = 1; j + 1 < kGrid.dim(1); ++j)
            for (int i = 1; i + 1 < kGrid.dim(0); ++i) {
                if (s.fluid.at(i, j, k) && s.fluid.at(i + 1, j, k) && s.fluid.at(i - 1, j, k) && s.fluid.at(i, j + 1, k) &&
                    s.fluid.at(i, j - 1, k) && cleansed.at(i, j, k) > -500)
                    ++fluidLeft;
                // Wall voxel: tissue, just posterior of the pool.
                if (!s.tube.at(i, j, k) && s.fluid.at(i, j - 1, k) && s.fluid.at(i, j - 2, k)) {
                    ++wallTotal;
                    wallSeen += empty.at(i, j, k) == 0 && cleansed.at(i, j + 2, k) > -300;
                }
            }
    EXPECT_EQ(fluidLeft, 0u);
    ASSERT_GT(wallTotal, 50u);
    EXPECT_GT(static_cast<double>(wallSeen) / static_cast<double>(wallTotal), 0.95);

    // --no-cleansing: only the air half.
    SegmentationOptions off;
    off.cleansing = false;
    const Segmentation air = segmentLumen(s.ct, off);
    EXPECT_EQ(overlap(air.lumen, s.fluid), 0u);
}

// A prone patient: the pool lies anterior (-y), the air above it posterior. With up = +y (DICOM
// HFP) it is cleansed as the supine pool is; taken as supine, no air lies "above" it and it stays
// tissue (the lumen then ends at the fluid level).
TEST(Segmentation, CleansingOfAProneScanFollowsGravity) {
    const SynthScene s = makeScene(kGrid, true, 3, false, -1.0);
    SegmentationOptions prone;
    prone.upWorld = *upFromPatientPosition("HFP");
    Volume cleansed = s.ct;
    const Segmentation seg = segmentLumen(s.ct, prone, &cleansed);
    ASSERT_GE(seg.components.size(), 1u);
    EXPECT_GT(seg.fluidVoxels, 1000u);
    EXPECT_GT(dice(seg.lumen, s.tube), 0.93);
    std::size_t fluidLeft = 0, fluidTotal = 0;
    for (std::size_t i = 0; i < cleansed.size(); ++i)
        if (s.fluid.values()[i]) {
            ++fluidTotal;
            fluidLeft += cleansed.values()[i] > -500;
        }
    ASSERT_GT(fluidTotal, 1000u);
    EXPECT_LT(static_cast<double>(fluidLeft) / static_cast<double>(fluidTotal), 0.2); // the pool's rim: partial volume
    const Segmentation supine = segmentLumen(s.ct, {});
    EXPECT_EQ(supine.fluidVoxels, 0u);
    EXPECT_LT(overlap(supine.lumen, s.fluid), fluidTotal / 10);
}

TEST(PatientPosition, CodesWordsAndUnknowns) {
    EXPECT_EQ(*upFromPatientPosition("HFS"), glm::dvec3(0, -1, 0));
    EXPECT_EQ(*upFromPatientPosition(" ffs "), glm::dvec3(0, -1, 0));
    EXPECT_EQ(*upFromPatientPosition("HFP"), glm::dvec3(0, 1, 0));
    EXPECT_EQ(*upFromPatientPosition("Prone"), glm::dvec3(0, 1, 0));
    EXPECT_EQ(*upFromPatientPosition("HFDR"), glm::dvec3(1, 0, 0)); // lying on the right: the left is up
    EXPECT_EQ(*upFromPatientPosition("decubitus-left"), glm::dvec3(-1, 0, 0));
    EXPECT_FALSE(upFromPatientPosition(""));
    EXPECT_EQ(*upFromPatientPosition("LFP"), glm::dvec3(0, 1, 0)); // left side first, prone
    EXPECT_EQ(*upFromPatientPosition("PFDL"), glm::dvec3(-1, 0, 0));
    EXPECT_FALSE(upFromPatientPosition("upright"));
    EXPECT_FALSE(upFromPatientPosition("HFSX"));
    EXPECT_EQ(patientPositionCode("hfp"), "HFP");
    EXPECT_EQ(patientPositionCode("nonsense"), "");
    EXPECT_EQ(describePatientPosition("FFDL"), "feet first, lying on the left side");
    EXPECT_EQ(dicomPatientPosition("prone"), "HFP");
    EXPECT_EQ(dicomPatientPosition("ffp"), "FFP");
    EXPECT_EQ(dicomPatientPosition("sideways"), "");
}

TEST(Preprocess, NavFieldInBoxEqualsFullGridField) {
    const SynthScene s = makeScene(kGrid, false);
    const PreprocessResult r = preprocess(s.ct, {});
    const FloatField full = distanceToZeros(r.lumen);
    const auto& nd = r.navDistance.dims();
    ASSERT_FALSE(r.navDistance.empty());
    EXPECT_LT(r.navDistance.size(), full.size());
    for (int k = 0; k < kGrid.dim(2); ++k)
        for (int j = 0; j < kGrid.dim(1); ++j)
            for (int i = 0; i < kGrid.dim(0); ++i) {
                const int bi = i - r.navOffset[0], bj = j - r.navOffset[1], bk = k - r.navOffset[2];
                const bool inBox = bi >= 0 && bj >= 0 && bk >= 0 && bi < nd[0] && bj < nd[1] && bk < nd[2];
                if (inBox) ASSERT_EQ(r.navDistance.at(bi, bj, bk), full.at(i, j, k));
                else ASSERT_EQ(full.at(i, j, k), 0.0f);
            }
    // The sub-grid maps to the same world points.
    const glm::dvec3 w = kGrid.indexToWorld(glm::dvec3(r.navOffset[0] + 2, r.navOffset[1] + 3, r.navOffset[2] + 1));
    const glm::dvec3 bi = r.navDistance.grid().worldToIndex(w);
    EXPECT_NEAR(bi.x, 2.0, 1e-9);
    EXPECT_NEAR(bi.y, 3.0, 1e-9);
    EXPECT_NEAR(bi.z, 1.0, 1e-9);
    // The render field is the distance to the non-empty voxels of the empty mask.
    EXPECT_EQ(r.renderDistance.values(), distanceToZeros(r.empty).values());
}

TEST(Centerline, SpansTheTubeAndKeepsTwoVoxelWidthsFromTheWall) {
    const SynthScene s = makeScene(kGrid, false);
    const PreprocessResult r = preprocess(s.ct, {});
    const Path& p = r.centerline;
    ASSERT_GT(p.frames.size(), 20u);
    // End to end: the ends are near the two tube ends (within the tube radius plus the
    // clearance that the trimmed ends keep).
    const glm::dvec3 a = p.frames.front().pose.eye, b = p.frames.back().pose.eye;
    const double dStart = std::min(glm::length(a - s.tubeStart), glm::length(a - s.tubeEnd));
    const double dEnd = std::min(glm::length(b - s.tubeStart), glm::length(b - s.tubeEnd));
    EXPECT_LT(dStart, 10.0);
    EXPECT_LT(dEnd, 10.0);
    EXPECT_GT(glm::length(a - b), 30.0);
    EXPECT_GT(r.centerlineLengthMm, 60.0);
    // Clearance, brute force against every non-lumen voxel near the path.
    const Grid& g = r.lumen.grid();
    double worst = 1e9;
    for (const auto& f : p.frames) {
        const glm::dvec3 idx = g.worldToIndex(f.pose.eye);
        double best = 1e9;
        for (int k = std::max(0, int(idx.z) - 12); k <= std::min(g.dim(2) - 1, int(idx.z) + 12); ++k)
            for (int j = std::max(0, int(idx.y) - 12); j <= std::min(g.dim(1) - 1, int(idx.y) + 12); ++j)
                for (int i = std::max(0, int(idx.x) - 12); i <= std::min(g.dim(0) - 1, int(idx.x) + 12); ++i)
                    if (!r.lumen.at(i, j, k)) best = std::min(best, glm::length(g.indexToWorld(glm::dvec3(i, j, k)) - f.pose.eye));
        worst = std::min(worst, best / g.voxelWidthAt(idx));
    }
    EXPECT_GT(worst, 2.0);
    // Frames: unit forward along the motion, up orthogonal, no flips, t increasing.
    for (std::size_t i = 1; i < p.frames.size(); ++i) {
        const auto& f0 = p.frames[i - 1];
        const auto& f1 = p.frames[i];
        EXPECT_GT(f1.t, f0.t);
        EXPECT_GT(glm::dot(f1.pose.up, f0.pose.up), 0.9);
        EXPECT_NEAR(glm::dot(f1.pose.up, f1.pose.forward), 0.0, 1e-9);
        EXPECT_GT(glm::dot(f1.pose.forward, glm::normalize(f1.pose.eye - f0.pose.eye)), 0.5);
    }
}

TEST(Preprocess, SameEmptySetDetectsTransferFunctionChanges) {
    TransferFunction a = TransferFunction::colonDefault();
    TransferFunction b = a;
    for (auto& c : b.color) c.second = glm::dvec3(0.1, 0.2, 0.3); // colour only
    EXPECT_TRUE(sameEmptySet(a, b));
    TransferFunction c = a;
    c.opacity[1].first -= 50.0; // the zero-opacity range shrinks
    EXPECT_FALSE(sameEmptySet(a, c));
    // updateTransferFunction recomputes only in the second case.
    const SynthScene s = makeScene(Grid::uniform({40, 36, 30}, glm::dvec3(1.5), glm::dvec3(-30, -27, -22)), false);
    PreprocessResult r = preprocess(s.ct, {});
    EXPECT_FALSE(updateTransferFunction(r, a, b));
    EXPECT_TRUE(updateTransferFunction(r, a, c));
    EXPECT_EQ(r.empty.values(), computeEmptyMask(r.renderVolume, c).values());
}

// What vcnav-cli preprocess asks for: no empty mask, the navigation field released. Everything
// else is as with the defaults, and the empty mask read back from the render field is exact.
TEST(Preprocess, LeanResultKeepsTheRestAndTheEmptyMaskIsReadBackExactly) {
    const SynthScene s = makeScene(kGrid, true);
    const PreprocessResult full = preprocess(s.ct, {});
    PreprocessOptions o;
    o.keepEmptyMask = false;
    o.keepNavigationField = false;
    const PreprocessResult lean = preprocess(s.ct, o);
    EXPECT_TRUE(lean.empty.empty());
    EXPECT_TRUE(lean.navDistance.empty());
    EXPECT_EQ(lean.navOffset, full.navOffset);
    EXPECT_EQ(lean.navDims, full.navDistance.dims());
    EXPECT_EQ(lean.lumen.values(), full.lumen.values());
    EXPECT_EQ(lean.renderVolume.values(), full.renderVolume.values());
    EXPECT_EQ(lean.renderDistance.values(), full.renderDistance.values());
    ASSERT_EQ(lean.centerline.frames.size(), full.centerline.frames.size());
    EXPECT_EQ(lean.centerlineLengthMm, full.centerlineLengthMm);
    const Mask empty = computeEmptyMask(lean.renderVolume, TransferFunction::colonDefault());
    EXPECT_EQ(emptyMaskFromRenderDistance(lean.renderDistance).values(), empty.values());
    EXPECT_EQ(full.empty.values(), empty.values());
    // The render field without the preprocess: the same values.
    EXPECT_EQ(computeRenderDistance(lean.renderVolume, TransferFunction::colonDefault()).values(),
              lean.renderDistance.values());
}
