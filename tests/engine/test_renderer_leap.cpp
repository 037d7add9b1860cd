// LEAP (issue 5): equality with PRC under conservative options, degenerate cases, frame cuts,
// the measured error of the paper's approximations, and new-incoming-object detection.
#include "renderer_test_util.hpp"
#include "vcnav/engine/phantom.hpp"

#include <cstdio>
#include <cstring>
#include <string>
#include <gtest/gtest.h>

using namespace vcnav;
using namespace vcnav::test;

namespace {

struct Diff {
    std::size_t wrongPixels = 0, missedFirstHits = 0, pixels = 0;
};
// DESIGN.md sec. 6: wrong = any RGB channel off by more than 1/255; missed = first hit more
// than one step beyond PRC's (or none where PRC has one).
Diff compare(const Frame& ref, const Frame& f, double step) {
    Diff d;
    d.pixels = ref.depth.size();
    for (std::size_t i = 0; i < d.pixels; ++i) {
        bool wrong = false;
        for (int c = 0; c < 3; ++c)
            wrong = wrong || std::abs(int(ref.rgba[4 * i + c]) - int(f.rgba[4 * i + c])) > 1;
        d.wrongPixels += wrong;
        if (ref.depth[i] >= 0 && (f.depth[i] < 0 || f.depth[i] > ref.depth[i] + step * 1.0001)) ++d.missedFirstHits;
    }
    return d;
}

bool sameFrame(const Frame& a, const Frame& b) {
    return a.rgba == b.rgba && a.cells == b.cells &&
           std::memcmp(a.depth.data(), b.depth.data(), a.depth.size() * sizeof(float)) == 0;
}

RenderSettings leapSettings(bool conservative, int threads = 1) {
    RenderSettings s;
    s.mode = RenderMode::LEAP;
    s.stepMm = 0.5;
    s.threads = threads;
    s.tileSize = 8;
    if (conservative) {
        s.leap.paperDepth = false;
        s.leap.useEpsilon = false;
        s.leap.footprintMarginPx = 1.0;
    } else { // the paper's approximations
        s.leap.paperDepth = true;
        s.leap.useEpsilon = true;
        s.leap.footprintMarginPx = 0.0;
        s.leap.tightFootprint = false; // the paper's 4*s2 square
    }
    return s;
}
RenderSettings prcSettings(double step = 0.5) {
    RenderSettings s;
    s.mode = RenderMode::PRC;
    s.stepMm = step;
    s.threads = 2;
    return s;
}

ViewParams viewAt(const CameraPose& p, int w = 48, int h = 48, double fov = 90.0) {
    ViewParams v;
    v.pose = p;
    v.width = w;
    v.height = h;
    v.fovDeg = fov;
    return v;
}

// The pose turned about its up vector by `a` radians (a jerky flight's swing).
CameraPose turned(CameraPose p, double a) {
    const glm::dvec3 side = glm::normalize(glm::cross(p.forward, p.up));
    p.forward = std::cos(a) * glm::normalize(p.forward) + std::sin(a) * side;
    return p;
}

// A jerky flight along the tube: frame f at z0 + dz * f, turned by -deg and +deg degrees
// alternately, at WxH. perFrame(f, s) may change the settings before frame f. LEAP must equal
// PRC (at the frame's step) on every frame and fall back to DFB on frame 0 only. Returns the
// cells reprojected over the flight.
template <class PerFrame>
std::uint64_t expectJerkyFlightEqualsPrc(const Scene& scene, const TubeSpec& t, RenderSettings s, int frames, double z0,
                                         double dz, double deg, int W, int H, PerFrame&& perFrame, const char* what) {
    Renderer r(scene), prc(scene);
    std::uint64_t reprojected = 0;
    for (int f = 0; f < frames; ++f) {
        perFrame(f, s);
        const CameraPose p = turned(tubePose(t, scene.volume->grid(), z0 + dz * f), (f % 2 ? deg : -deg) * M_PI / 180.0);
        const ViewParams v = viewAt(p, W, H);
        Frame ref, out;
        prc.render(v, prcSettings(s.stepMm), ref);
        r.render(v, s, out);
        EXPECT_EQ(out.stats.leapFellBack, f == 0) << what << " frame " << f;
        EXPECT_TRUE(sameFrame(ref, out)) << what << " frame " << f << " step " << s.stepMm;
        reprojected += out.stats.reprojectedCells;
    }
    return reprojected;
}

TubeSpec tubeOf(Kind kind) {
    TubeSpec t;
    if (kind == Kind::Regular) {
        t.spacing = {0.7, 0.7, 1.0};
        t.dims = {64, 64, 90};
    }
    return t;
}

// The default tube on another grid (thick slices).
TubeSpec tubeWith(std::array<int, 3> dims, glm::dvec3 spacing) {
    TubeSpec t;
    t.dims = dims;
    t.spacing = spacing;
    return t;
}

// Rectilinear variant of a tube: uneven slice gaps in z.
std::unique_ptr<Volume> rectilinearTube(const TubeSpec& t) {
    std::array<std::vector<double>, 3> c;
    for (int a = 0; a < 2; ++a)
        for (int i = 0; i < t.dims[static_cast<std::size_t>(a)]; ++i) c[static_cast<std::size_t>(a)].push_back(i * t.spacing[a]);
    double z = 0.0;
    for (int k = 0; k < t.dims[2]; ++k) {
        c[2].push_back(z);
        z += (k % 3 == 0) ? 1.5 : 0.75;
    }
    const auto cube = tubeVolume(t);
    auto v = std::make_unique<Volume>(Grid::rectilinear(c, cube->grid().origin()), std::int16_t{0});
    for (int k = 0; k < t.dims[2]; ++k)
        for (int j = 0; j < t.dims[1]; ++j)
            for (int i = 0; i < t.dims[0]; ++i) {
                const glm::dvec3 p(c[0][static_cast<std::size_t>(i)], c[1][static_cast<std::size_t>(j)], c[2][static_cast<std::size_t>(k)]);
                v->at(i, j, k) = static_cast<std::int16_t>(std::lround(sampleTrilinear(*cube, cube->grid().localToIndex(p))));
            }
    return v;
}

} // namespace

TEST(Leap, ConservativeEqualsPrcOnSmoothFlights) {
    for (Kind kind : {Kind::Cubic, Kind::Regular, Kind::Rectilinear}) {
        const TubeSpec t = tubeOf(kind);
        TestScene ts = makeScene(kind == Kind::Rectilinear ? rectilinearTube(t) : tubeVolume(t),
                                 TransferFunction::colonDefault());
        const Grid& g = ts.volume->grid();
        // square, circle, exact cell depth, tight footprint, square one ray at a time (no AVX2
        // phase), the hole check on (its rejected cells cast from the volume entry: about 60 on
        // these flights; the cases where dropping them misses first hits are the chest CT's,
        // tests/cli/leap_real_ct.sh, and the floating phantom's, tests/cli/leap_hole_check.sh),
        // the start depths from the previous frame's hit points (hitMesh)
        for (int variant = 0; variant < 7; ++variant) {
            const bool square = variant != 1;
            Renderer leap(ts.scene()), prc(ts.scene());
            RenderSettings s = leapSettings(true);
            s.simd = variant != 4;
            s.leap.square = square;
            s.leap.exactCellDepth = variant == 2;
            s.leap.tightFootprint = variant == 3;
            s.leap.holeCheck = variant == 5;
            s.leap.hitMesh = variant == 6;
            std::uint64_t leapSamples = 0, prcSamples = 0, reprojected = 0;
            for (int f = 0; f < 10; ++f) {
                const ViewParams v = viewAt(tubePose(t, g, 10.0 + 0.8 * f));
                Frame a, b;
                prc.render(v, prcSettings(), a);
                leap.render(v, s, b);
                EXPECT_EQ(b.stats.leapFellBack, f == 0);
                EXPECT_TRUE(sameFrame(a, b)) << toString(g.kind()) << " variant " << variant << " frame " << f
                                             << " wrong " << compare(a, b, 0.5).wrongPixels;
                if (getenv("LEAPDBG") && !sameFrame(a, b))
                    for (std::size_t i = 0; i < a.depth.size(); ++i)
                        if (a.depth[i] != b.depth[i] || a.cells[i] != b.cells[i] ||
                            std::memcmp(&a.rgba[4 * i], &b.rgba[4 * i], 4))
                            std::printf("  px %zu,%zu prc %.3f leap %.3f cells %lld %lld rgba %d/%d\n", i % 48, i / 48,
                                        a.depth[i], b.depth[i], static_cast<long long>(a.cells[i]), static_cast<long long>(b.cells[i]),
                                        a.rgba[4 * i], b.rgba[4 * i]);
                if (f > 0) {
                    leapSamples += b.stats.samples;
                    prcSamples += a.stats.samples;
                    reprojected += b.stats.reprojectedCells;
                }
            }
            EXPECT_GT(reprojected, 1000u);
            EXPECT_LT(leapSamples, prcSamples * 35 / 100); // it leaps
        }
    }
}

// Three frames 20, 21 and 22 mm along the tube at WxH, rendered with `base` by three renderers
// on 1, 2 and 3 threads: the same images, depths, cells and statistics.
void expectSameForThreadCounts(const TestScene& ts, const TubeSpec& t, const Grid& g, RenderSettings base, int W, int H,
                               const char* what) {
    Renderer one(ts.scene()), two(ts.scene()), three(ts.scene());
    RenderSettings s[3] = {base, base, base};
    for (int i = 0; i < 3; ++i) s[i].threads = i + 1;
    for (int f = 0; f < 3; ++f) {
        const ViewParams v = viewAt(tubePose(t, g, 20.0 + 1.0 * f), W, H);
        Frame a, b, c;
        one.render(v, s[0], a);
        two.render(v, s[1], b);
        three.render(v, s[2], c);
        EXPECT_TRUE(sameFrame(a, b)) << what << " frame " << f;
        EXPECT_TRUE(sameFrame(a, c)) << what << " frame " << f;
        EXPECT_EQ(a.stats.samples, b.stats.samples) << what;
        EXPECT_EQ(a.stats.samples, c.stats.samples) << what;
        EXPECT_EQ(a.stats.holePixels, c.stats.holePixels) << what;
        EXPECT_EQ(a.stats.reprojectedCells, b.stats.reprojectedCells) << what;
        EXPECT_EQ(a.stats.reprojectedCells, c.stats.reprojectedCells) << what;
        if (f > 0) {
            EXPECT_GT(a.stats.reprojectedCells, 0u) << what;
        }
    }
}

TEST(Leap, SameImageForAnyThreadCount) {
    const TubeSpec t;
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const Grid& g = ts.volume->grid();
    Renderer one(ts.scene()), two(ts.scene());
    for (int f = 0; f < 4; ++f) {
        const ViewParams v = viewAt(tubePose(t, g, 20.0 + 1.0 * f), 192, 160); // enough cells for 2 reprojection threads
        Frame a, b;
        one.render(v, leapSettings(false, 1), a);
        two.render(v, leapSettings(false, 2), b);
        EXPECT_TRUE(sameFrame(a, b)) << f;
        EXPECT_EQ(a.stats.samples, b.stats.samples);
        EXPECT_EQ(a.stats.newObjectPixels, b.stats.newObjectPixels);
        EXPECT_EQ(a.stats.holePixels, b.stats.holePixels);
    }
    // From 65536 pixels the threads take bands of pixels and claim their cells in a shared
    // bitmap (atomically); with the hole check each pixel's cell is then looked up in the list.
    RenderSettings paper = leapSettings(false);
    expectSameForThreadCounts(ts, t, g, paper, 256, 256, "cells");
    paper.leap.holeCheck = true;
    expectSameForThreadCounts(ts, t, g, paper, 256, 256, "cells, hole check");
}

// A window resized or zoomed during a flight: the previous frame's cell buffer (and depth map,
// for the hit mesh) has another size and focal length than the frame being rendered. The
// reprojection reads the previous frame's pixels with the previous camera and writes the new
// frame's with the new one. A frame with a larger focal length (a finer sampling than the
// previous frame's) falls back to DFB: without that rule frame 7 below (f 28 -> 167 pixels) had
// wrong pixels in every cell variant, conservative options included. LEAP must equal PRC on
// every frame, on 1 and 2 threads, and reproject every frame whose f did not grow.
TEST(Leap, ImageSizeAndFieldOfViewChangeBetweenFrames) {
    const TubeSpec t;
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const Grid& g = ts.volume->grid();
    struct Size { int w, h; double fov; };
    // 256x256 (65536 pixels) at frames 0 and 7, so that the next frame's unique cells are split
    // among threads. Reprojected: 1 (coarser), 3 (wider at the same f), 5, 8 (one column fewer:
    // the pixel centres shift by half a pixel) and 9.
    const Size sizes[] = {{256, 256, 90.0}, {40, 30, 90.0},  {97, 61, 90.0},   {121, 61, 90.0}, {121, 61, 60.0},
                          {1, 1, 60.0},     {33, 80, 110.0}, {256, 256, 75.0}, {255, 256, 75.0}, {48, 48, 90.0}};
    auto focal = [](const Size& z) { return 0.5 * z.h / std::tan(0.5 * z.fov * M_PI / 180.0); };
    for (int variant = 0; variant < 4; ++variant)
        for (int threads : {1, 2}) {
            Renderer r(ts.scene()), prc(ts.scene());
            RenderSettings s = variant == 0 ? leapSettings(true, threads) : RenderSettings{};
            s.mode = RenderMode::LEAP;
            s.threads = threads;
            s.leap.holeCheck = variant == 2;
            s.leap.hitMesh = variant == 3;
            // The coarse frames here (40x30 at 90 degrees: 3.8 degrees per centre pixel) would
            // fall back by fallbackPixelDeg; this test is about reprojecting across sizes.
            s.leap.fallbackPixelDeg = 180.0;
            for (int f = 0; f < 10; ++f) {
                const Size& z = sizes[f];
                const ViewParams v = viewAt(tubePose(t, g, 20.0 + 0.6 * f), z.w, z.h, z.fov);
                Frame ref, out;
                prc.render(v, prcSettings(s.stepMm), ref);
                r.render(v, s, out);
                ASSERT_EQ(out.width, z.w);
                ASSERT_EQ(out.height, z.h);
                const bool finer = f > 0 && focal(z) > focal(sizes[f - 1]) * (1.0 + 1e-6);
                EXPECT_EQ(out.stats.leapFellBack, f == 0 || finer) << "variant " << variant << " frame " << f;
                EXPECT_TRUE(sameFrame(ref, out)) << "variant " << variant << " threads " << threads << " frame " << f
                                                 << " (" << z.w << "x" << z.h << ", fov " << z.fov << ")";
            }
        }
}

// The sample spacing changed between frames (RenderSettings::stepMm is the caller's, frame by
// frame): the conservative depth's margin of one step stands for the previous frame's spacing (a
// recorded first hit lies up to one of its steps beyond where that ray met the surface), so the
// margin is the larger of the two frames' steps. Every frame after the first is reprojected,
// and LEAP must equal PRC at the frame's own step. With the current frame's step as the margin,
// frame 5 (a 0.1 mm step after 3 mm) had wrong pixels, conservative options
// included.
TEST(Leap, StepChangeBetweenFrames) {
    const TubeSpec t;
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const double steps[] = {2.0, 0.1, 2.5, 0.1, 3.0, 0.1, 2.0, 0.15};
    for (int variant = 0; variant < 3; ++variant) {
        RenderSettings s = variant == 0 ? leapSettings(true) : RenderSettings{};
        s.mode = RenderMode::LEAP;
        s.threads = 1;
        s.leap.hitMesh = variant == 2;
        const std::string what = "variant " + std::to_string(variant);
        expectJerkyFlightEqualsPrc(ts.scene(), t, s, 8, 20.0, 0.6, 8.0, 128, 128,
                                   [&](int f, RenderSettings& sf) { sf.stepMm = steps[f]; }, what.c_str());
    }
}

// An oblique volume (a direction matrix that is not the identity, as DICOM series of tilted
// gantries and resampled studies have): LEAP reprojects in the volume's own frame, and must
// equal PRC on a jerky flight with conservative options and with the defaults (1 and 2 threads).
TEST(Leap, ObliqueVolumeEqualsPrc) {
    const TubeSpec t;
    const auto straight = tubeVolume(t);
    std::mt19937 rng(11);
    const Grid& g0 = straight->grid();
    TestScene ts;
    ts.volume = std::make_unique<Volume>(Grid::uniform(t.dims, t.spacing, g0.origin(), randomRotation(rng)), std::int16_t{0});
    for (int k = 0; k < t.dims[2]; ++k)
        for (int j = 0; j < t.dims[1]; ++j)
            for (int i = 0; i < t.dims[0]; ++i) ts.volume->at(i, j, k) = straight->at(i, j, k);
    ts.tf = TransferFunction::colonDefault();
    ts.distance = std::make_unique<FloatField>(computeRenderDistance(*ts.volume, ts.tf));
    for (int variant = 0; variant < 3; ++variant) {
        RenderSettings s = variant == 0 ? leapSettings(true) : RenderSettings{};
        s.mode = RenderMode::LEAP;
        s.threads = variant == 2 ? 2 : 1;
        const std::string what = "variant " + std::to_string(variant);
        const std::uint64_t reprojected =
            expectJerkyFlightEqualsPrc(ts.scene(), t, s, 10, 15.0, 0.7, 6.0, 96, 80, [](int, RenderSettings&) {}, what.c_str());
        EXPECT_GT(reprojected, 1000u) << what;
    }
}

TEST(Leap, FrameCutsAndCoherenceRule) {
    const TubeSpec t;
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const Grid& g = ts.volume->grid();
    Renderer r(ts.scene()), prc(ts.scene());
    Frame f, ref;
    RenderSettings s = leapSettings(true);
    r.render(viewAt(tubePose(t, g, 10.0)), s, f);
    EXPECT_TRUE(f.stats.leapFellBack); // first frame
    r.render(viewAt(tubePose(t, g, 10.5)), s, f);
    EXPECT_FALSE(f.stats.leapFellBack);
    r.resetHistory();
    r.render(viewAt(tubePose(t, g, 11.0)), s, f);
    EXPECT_TRUE(f.stats.leapFellBack); // a cut
    // A jump along the path beyond the translation threshold.
    const double z1 = 11.0 + s.leap.fallbackTranslationMm + 1.0;
    r.render(viewAt(tubePose(t, g, z1)), s, f);
    EXPECT_TRUE(f.stats.leapFellBack);
    // The parallax rule: a move of more than fallbackClearance times the eye's clearance falls
    // back. The rule's clearance is the field's bound at the eye, between D - h and D, with D
    // the field at the grid point nearest the eye and h a cell's half-diagonal (0.87 mm here).
    const auto clearanceAt = [&](double z) {
        const glm::dvec3 idx = g.worldToIndex(tubePose(t, g, z).eye);
        return static_cast<double>(ts.distance->at(static_cast<int>(std::lround(idx.x)), static_cast<int>(std::lround(idx.y)),
                                                   static_cast<int>(std::lround(idx.z))));
    };
    const double frac = s.leap.fallbackClearance;
    ASSERT_GT(clearanceAt(z1), 5.0);
    double z = z1 + 0.8 * frac * (clearanceAt(z1) - 1.0); // (the clearance is nearly constant along the tube)
    r.render(viewAt(tubePose(t, g, z)), s, f);
    EXPECT_FALSE(f.stats.leapFellBack) << "moved " << z - z1 << " mm at a clearance of about " << clearanceAt(z1);
    const double zBefore = z;
    z += 1.3 * frac * clearanceAt(z);
    r.render(viewAt(tubePose(t, g, z)), s, f);
    EXPECT_TRUE(f.stats.leapFellBack) << "moved " << z - zBefore << " mm at a clearance of about " << clearanceAt(zBefore);
    prc.render(viewAt(tubePose(t, g, z)), prcSettings(), ref);
    EXPECT_TRUE(sameFrame(ref, f));
    {   // The same moves with the rule off: reprojected.
        Renderer r2(ts.scene());
        RenderSettings s2 = s;
        s2.leap.fallbackClearance = 0.0;
        r2.render(viewAt(tubePose(t, g, zBefore)), s2, f);
        r2.render(viewAt(tubePose(t, g, z)), s2, f);
        EXPECT_FALSE(f.stats.leapFellBack);
    }
    // A turn beyond the angle threshold.
    CameraPose p = tubePose(t, g, z + 0.5);
    r.render(viewAt(p), s, f);
    EXPECT_FALSE(f.stats.leapFellBack);
    p = turned(p, (s.leap.fallbackAngleDeg + 5.0) * M_PI / 180.0);
    r.render(viewAt(p), s, f);
    EXPECT_TRUE(f.stats.leapFellBack);
    prc.render(viewAt(p), prcSettings(), ref);
    EXPECT_TRUE(sameFrame(ref, f));
}

// Turning on the spot (no parallax): cells leave the view at the border and end up behind the
// eye; with the coherence rule switched off LEAP must still match PRC with conservative options.
TEST(Leap, BorderAndBehindTheEyeCells) {
    const TubeSpec t;
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const Grid& g = ts.volume->grid();
    for (double fov : {60.0, 90.0, 150.0})
      for (bool mesh : {false, true}) {
        Renderer r(ts.scene()), prc(ts.scene());
        RenderSettings s = leapSettings(true);
        s.leap.fallbackAngleDeg = 180.0;
        s.leap.hitMesh = mesh;
        const CameraPose base = tubePose(t, g, 40.0);
        const glm::dvec3 side = glm::normalize(glm::cross(base.forward, base.up));
        for (double deg : {0.0, 8.0, 20.0, 45.0, 100.0, 170.0}) {
            CameraPose p = base;
            const double a = deg * M_PI / 180.0;
            p.forward = std::cos(a) * glm::normalize(base.forward) + std::sin(a) * side;
            const ViewParams v = viewAt(p, 40, 40, fov);
            Frame ref, f;
            prc.render(v, prcSettings(), ref);
            r.render(v, s, f);
            EXPECT_TRUE(sameFrame(ref, f)) << "fov " << fov << " mesh " << mesh << " turn " << deg << " wrong "
                                           << compare(ref, f, 0.5).wrongPixels;
            if (getenv("LEAPDBG") && !sameFrame(ref, f))
                for (std::size_t i = 0; i < f.depth.size(); ++i)
                    if (ref.depth[i] != f.depth[i])
                        std::printf("  px %zu,%zu prc %.3f leap %.3f\n", i % 40, i / 40, ref.depth[i], f.depth[i]);
        }
    }
}

// The eye comes within a cell's bounding sphere (closer than half a cell diagonal to a
// surface cell seen in the previous frame): that cell covers the whole image with depth 0.
TEST(Leap, EyeInsideACellsBoundingSphere) {
    const Grid g = Grid::uniform({24, 24, 24}, glm::dvec3(1.0), glm::dvec3(-500.0));
    auto vol = std::make_unique<Volume>(g, std::int16_t{-1000});
    for (int k = 0; k < 24; ++k)
        for (int j = 0; j < 24; ++j)
            for (int i = 14; i < 24; ++i) vol->at(i, j, k) = 40; // a wall at x >= 14
    TestScene ts = makeScene(std::move(vol), TransferFunction::colonDefault());
    for (bool mesh : {false, true}) {
        Renderer r(ts.scene()), prc(ts.scene());
        RenderSettings s = leapSettings(true);
        s.leap.hitMesh = mesh; // the hit points then lie within a voxel of the eye
        CameraPose p;
        p.forward = {1.0, 0.1, 0.05};
        p.up = {0, 0, 1};
        for (double x : {9.0, 11.0, 12.6, 13.2}) { // the last eye is 0.3 mm from the visible cell (13,..)
            p.eye = g.localToWorld(glm::dvec3(x, 11.6, 11.4));
            const ViewParams v = viewAt(p, 32, 32, 90.0);
            Frame ref, f;
            prc.render(v, prcSettings(), ref);
            r.render(v, s, f);
            EXPECT_TRUE(sameFrame(ref, f)) << x << " mesh " << mesh;
            if (x == 13.2 && !mesh) {
                EXPECT_EQ(f.stats.holePixels, 0u); // covered everywhere, at depth 0
            }
        }
    }
}

// The paper's approximations (depth d - r/2, eq. 2 with epsilon) on smooth flights: the error
// is measured and bounded here (the speed-versus-error study is vcnav-cli bench --sweep).
TEST(Leap, PaperOptionsErrorIsBoundedOnSmoothFlights) {
    for (Kind kind : {Kind::Cubic, Kind::Regular}) {
        const TubeSpec t = tubeOf(kind);
        TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
        const Grid& g = ts.volume->grid();
        Renderer leap(ts.scene()), prc(ts.scene());
        const RenderSettings s = leapSettings(false);
        Diff total;
        for (int f = 0; f < 16; ++f) {
            const ViewParams v = viewAt(tubePose(t, g, 8.0 + 1.0 * f), 64, 64);
            Frame a, b;
            prc.render(v, prcSettings(), a);
            leap.render(v, s, b);
            const Diff d = compare(a, b, 0.5);
            total.wrongPixels += d.wrongPixels;
            total.missedFirstHits += d.missedFirstHits;
            total.pixels += d.pixels;
        }
        const double wrong = double(total.wrongPixels) / double(total.pixels);
        std::printf("[ measured ] %s tube, paper options: wrong pixel fraction %.2e, missed first hits %zu\n",
                    toString(g.kind()), wrong, total.missedFirstHits);
        EXPECT_EQ(total.missedFirstHits, 0u);
        EXPECT_LT(wrong, 1e-3);
    }
}

namespace {
// A straight tube with six spheres floating in its lumen.
TubeSpec floatingObjectsTube() {
    TubeSpec t;
    t.wave = 0.0;
    t.dims = {48, 48, 110};
    t.radius = 14.0;
    for (int q = 0; q < 6; ++q) {
        const double z = 30.0 + 10.0 * q, a = q * 2.1;
        t.floaters.emplace_back(glm::dvec3(23.5 + 8.0 * std::cos(a), 23.5 + 8.0 * std::sin(a), z), 2.5);
    }
    return t;
}
} // namespace

// Objects floating in the lumen and a camera that steps back past them while looking forward
// (paper sec. 6): they enter the view from the border over pixels the previous frame's wall
// cells cover. Detection must bring the missed first hits to zero; without it they are not.
TEST(Leap, NewIncomingObjectDetection) {
    const TubeSpec t = floatingObjectsTube();
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const Grid& g = ts.volume->grid();
    std::size_t missed[2] = {0, 0};
    std::uint64_t marked = 0;
    for (int detect = 0; detect < 2; ++detect) {
        Renderer leap(ts.scene()), prc(ts.scene());
        RenderSettings s = leapSettings(true);
        s.leap.newObjectDetection = detect == 1;
        for (int f = 0; f < 40; ++f) {
            const ViewParams v = viewAt(tubePose(t, g, 85.0 - 1.2 * f), 64, 64, 90.0);
            Frame a, b;
            prc.render(v, prcSettings(), a);
            leap.render(v, s, b);
            missed[detect] += compare(a, b, 0.5).missedFirstHits;
            if (detect) marked += b.stats.newObjectPixels;
        }
    }
    std::printf("[ measured ] stepping back past floating objects: missed first hits %zu without detection, %zu "
                "with (%llu pixels marked)\n",
                missed[0], missed[1], static_cast<unsigned long long>(marked));
    EXPECT_GT(missed[0], 0u);
    EXPECT_EQ(missed[1], 0u);
    EXPECT_GT(marked, 0u);
}

// Jerky flights: turns of 25 degrees between frames. Variants 0-3 switch the coherence fallback
// off so that reprojection itself is measured under the jerks; variant 4 is the defaults, whose
// fallback rule (LeapOptions::fallbackAngleDeg, measured by scripts/fallback-rule.sh) sends
// such frames to DFB.
TEST(Leap, JerkyFlightsWithDefaultOptions) {
    const TubeSpec t = tubeOf(Kind::Regular);
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const Grid& g = ts.volume->grid();
    // 0 paper; 1 conservative depth without margin on the paper's footprint; 2 defaults without
    // the fallback; 3 conservative depth without margin on the tight footprint (the margin
    // matters more there: no 2*s2 over-coverage lets a neighbouring cell cover a silhouette
    // pixel); 4 defaults.
    for (int variant = 0; variant < 5; ++variant) {
        Renderer leap(ts.scene()), prc(ts.scene());
        RenderSettings s = leapSettings(variant > 0);
        if (variant == 1 || variant == 3) s.leap.footprintMarginPx = 0.0;
        if (variant == 1) s.leap.tightFootprint = false;
        if (variant == 3) s.leap.tightFootprint = true;
        if (variant == 2 || variant == 4) {
            s = RenderSettings{};
            s.threads = 1;
        }
        if (variant < 4) s.leap.fallbackAngleDeg = 180.0;
        Diff total;
        std::uint64_t fellBack = 0;
        for (int f = 0; f < 14; ++f) {
            // alternate: a 25 degree swing
            const ViewParams v = viewAt(turned(tubePose(t, g, 10.0 + 1.5 * f), ((f % 2) ? 22.0 : -3.0) * M_PI / 180.0), 64, 64);
            Frame ra, rb;
            prc.render(v, prcSettings(), ra);
            leap.render(v, s, rb);
            fellBack += rb.stats.leapFellBack;
            const Diff d = compare(ra, rb, 0.5);
            total.wrongPixels += d.wrongPixels;
            total.missedFirstHits += d.missedFirstHits;
            total.pixels += d.pixels;
        }
        const double wrong = double(total.wrongPixels) / double(total.pixels);
        std::printf("[ measured ] jerky flight (25 deg swings), variant %d: wrong pixel fraction %.2e, missed "
                    "first hits %zu, fallbacks %llu\n",
                    variant, wrong, total.missedFirstHits, static_cast<unsigned long long>(fellBack));
        if (variant == 4) { // every turn is beyond the measured rule: DFB, exact
            EXPECT_EQ(fellBack, 14u);
            EXPECT_EQ(total.wrongPixels, 0u);
            EXPECT_EQ(total.missedFirstHits, 0u);
            continue;
        }
        EXPECT_EQ(fellBack, 1u); // only the first frame
        if (variant == 2) { // reprojection with the default options meets the error goal here too
            EXPECT_EQ(total.missedFirstHits, 0u);
            EXPECT_LT(wrong, 1e-4);
        } else if (variant == 3) { // measured 69 missed, 1.0e-3 wrong
            EXPECT_LE(total.missedFirstHits, 120u);
            EXPECT_LT(wrong, 2e-3);
        } else { // the approximations' measured error, bounded
            EXPECT_LE(total.missedFirstHits, 30u);
            EXPECT_LT(wrong, 1e-3);
        }
    }
}

// Ten frames along the tube at 64x64, the view turned by -swing/2 and +swing/2 in turn: LEAP
// with s must equal PRC on every frame and render every frame after the first itself (below
// the fallback). Returns LEAP's approach samples after the first frame and the fewest cells (or
// patches) it reprojected on one of them.
struct SwingRun {
    std::uint64_t approach = 0, minReprojected = ~std::uint64_t{0};
};
SwingRun swingFlight(const TestScene& ts, const TubeSpec& t, const Grid& g, const RenderSettings& s, double swing,
                     const char* what) {
    Renderer leap(ts.scene()), prc(ts.scene());
    SwingRun run;
    for (int f = 0; f < 10; ++f) {
        const ViewParams v =
            viewAt(turned(tubePose(t, g, 12.0 + 1.2 * f), ((f % 2) ? 0.5 : -0.5) * swing * M_PI / 180.0), 64, 64);
        Frame a, b;
        prc.render(v, prcSettings(), a);
        leap.render(v, s, b);
        EXPECT_EQ(b.stats.leapFellBack, f == 0) << what << " frame " << f;
        EXPECT_TRUE(sameFrame(a, b)) << "swing " << swing << " " << what << " frame " << f << " wrong "
                                     << compare(a, b, 0.5).wrongPixels << " missed " << compare(a, b, 0.5).missedFirstHits;
        if (f > 0) {
            run.approach += b.stats.approachSamples;
            run.minReprojected = std::min(run.minReprojected, b.stats.reprojectedCells);
        }
    }
    return run;
}

// The sub-cell depth (LeapOptions::subCellDepth, an option, off by default): on voxels of 2-3 steps (here
// 1 x 1 x 1.5 mm at a 0.5 mm step: 2 x 2 x 3 parts per cell) the depth is taken to the box of
// the cell's visible parts. It must stay exact (LEAP equal to PRC, bit for bit, on a smooth
// flight and on 15 degree turns, below the fallback) and start rays nearer their hits than the
// whole cell's box does. A box that left out a visible part would start some ray behind its
// first hit, which the equality catches.
TEST(Leap, SubCellDepthIsExactAndStartsNearer) {
    const TubeSpec t = tubeWith({40, 40, 70}, {1.0, 1.0, 1.5});
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const Grid& g = ts.volume->grid();
    for (double swing : {0.0, 15.0}) {
        std::uint64_t approach[2] = {0, 0};
        for (int on = 0; on < 2; ++on) {
            RenderSettings s = leapSettings(true);
            s.leap.subCellDepth = on == 1;
            approach[on] = swingFlight(ts, t, g, s, swing, on ? "sub-cell depth" : "whole cell").approach;
        }
        std::printf("[ measured ] sub-cell depth, %.0f degree swings: approach samples %llu (whole cell) -> %llu\n",
                    swing, static_cast<unsigned long long>(approach[0]), static_cast<unsigned long long>(approach[1]));
        EXPECT_LT(approach[1], approach[0]);
    }
}

// The start depths from the previous frame's hit points (LeapOptions::hitMesh, an option): exact
// against PRC on a smooth flight, on 15 degree turns (below the fallback) and on turns on the
// spot with the fallback off, where the previous hit points end up at the border and behind the
// eye; nearer starts than the cells'; the same image for any thread count (bands of patch rows
// from 2 x 16 rows on).
TEST(Leap, HitMeshIsExactStartsNearerAndThreadIndependent) {
    const TubeSpec t = tubeOf(Kind::Regular);
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const Grid& g = ts.volume->grid();
    for (double swing : {0.0, 15.0}) {
        std::uint64_t approach[2] = {0, 0};
        for (int mesh = 0; mesh < 2; ++mesh) {
            RenderSettings s = leapSettings(true);
            s.leap.hitMesh = mesh == 1;
            s.leap.meshMarginPx = 1; // on 64 x 64 pixels the default 3 costs more than it saves
            const SwingRun run = swingFlight(ts, t, g, s, swing, mesh ? "hit mesh" : "cells");
            approach[mesh] = run.approach;
            if (mesh == 1) {
                EXPECT_GT(run.minReprojected, 3000u); // patches: most of the 63 x 63
            }
        }
        std::printf("[ measured ] %.0f degree swings: approach samples %llu (cells) -> %llu (hit mesh)\n", swing,
                    static_cast<unsigned long long>(approach[0]), static_cast<unsigned long long>(approach[1]));
        EXPECT_LT(approach[1], approach[0]);
    }
    RenderSettings mesh = leapSettings(false);
    mesh.leap.hitMesh = true;
    expectSameForThreadCounts(ts, t, g, mesh, 96, 96, "hit mesh");
}

// New objects entering beside a hole (LeapOptions::holeBorders, beyond the paper). The colon
// phantom with every third slice kept (1 x 1 x 3 mm voxels, as thick-slice CT has), flown
// retrograde (its path backwards, looking the way it moves): on the second of these two frames
// (of a 60-frame flight measured with bench, the only frame with an error) a surface enters over
// the bottom border of the image into a notch of holes whose sides are covered, down to the
// border, by one far cell's footprint. The paper's scans (the first and last covered pixel of
// every row and column) never probe those sides, whose pixels start up to 3 steps past their
// hits (2 missed first hits). Probing every covered pixel beside a hole finds the nearer
// surface there and floods it: LEAP then equals PRC. The scene is a measured case, so a change
// of the phantom or the footprints may move it; the equality with the option on must hold anyway.
TEST(Leap, HoleBordersCatchSurfacesEnteringBesideHoles) {
    const Phantom ph = makeColonPhantom();
    const Grid& g0 = ph.volume.grid();
    const int nz = (g0.dim(2) + 2) / 3;
    auto thick = std::make_unique<Volume>(
        Grid::uniform({g0.dim(0), g0.dim(1), nz}, glm::dvec3(g0.spacing(0), g0.spacing(1), 3.0 * g0.spacing(2)),
                      g0.origin(), g0.direction()),
        std::int16_t{0});
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < g0.dim(1); ++j)
            for (int i = 0; i < g0.dim(0); ++i) thick->at(i, j, k) = ph.volume.at(i, j, 3 * k);
    TestScene ts = makeScene(std::move(thick), TransferFunction::colonDefault());
    ASSERT_GE(ph.path.frames.size(), 228u);
    std::size_t missed[2] = {0, 0}, wrong[2] = {0, 0};
    for (int borders = 0; borders < 2; ++borders) {
        Renderer leap(ts.scene()), prc(ts.scene());
        RenderSettings s; // the defaults
        s.threads = 2;
        s.leap.holeBorders = borders == 1;
        for (std::size_t f : {227u, 226u}) {
            ViewParams v = viewAt(ph.path.frames[f].pose, 256, 256, 90.0);
            v.pose.forward = -v.pose.forward;
            Frame a, b;
            prc.render(v, prcSettings(), a);
            leap.render(v, s, b);
            EXPECT_EQ(b.stats.leapFellBack, f == 227u);
            const Diff d = compare(a, b, 0.5);
            missed[borders] += d.missedFirstHits;
            wrong[borders] += d.wrongPixels;
            if (borders == 1) {
                EXPECT_TRUE(sameFrame(a, b)) << "frame " << f;
            }
        }
    }
    std::printf("[ measured ] retrograde, 1 x 1 x 3 mm: missed first hits %zu with the paper's scans, %zu with the hole "
                "borders (wrong pixels %zu, %zu)\n",
                missed[0], missed[1], wrong[0], wrong[1]);
    EXPECT_GT(missed[0], 0u);
    EXPECT_EQ(missed[1], 0u);
}

// LeapOptions::marginVoxels (off by default): the conservative depth's margin widened to the
// cell's largest gap. On 3 mm slices at a 0.5 mm step that is 6 steps instead of one: LEAP must
// still equal PRC (a start is only ever earlier), with and without, on a flight with 12-degree
// swings, and start its rays earlier than with the one-step margin (more approach samples).
TEST(Leap, MarginVoxelsIsExactAndStartsEarlier) {
    const TubeSpec t = tubeWith({48, 48, 40}, {1.0, 1.0, 3.0});
    TestScene ts = makeScene(tubeVolume(t), TransferFunction::colonDefault());
    const Grid& g = ts.volume->grid();
    RenderSettings s; // the defaults
    s.threads = 1;
    const SwingRun one = swingFlight(ts, t, g, s, 12.0, "one-step margin");
    s.leap.marginVoxels = 1.0;
    const SwingRun voxel = swingFlight(ts, t, g, s, 12.0, "voxel margin");
    std::printf("[ measured ] 1 x 1 x 3 mm tube, 12-degree swings: approach samples %llu (one step) against %llu "
                "(one voxel)\n",
                static_cast<unsigned long long>(one.approach), static_cast<unsigned long long>(voxel.approach));
    EXPECT_GT(voxel.approach, one.approach);
}

namespace {
// Opacity only in a tent of HU around -500 (a narrow band, zero again above it: the visible
// shell of the tube's wall and of the floating objects is thinner than a step).
TransferFunction narrowBandTf(double halfWidth) {
    TransferFunction tf = TransferFunction::colonDefault();
    tf.opacity = {{-1024, 0.0}, {-500 - halfWidth, 0.0}, {-500, 1.0}, {-500 + halfWidth, 0.0}, {3071, 0.0}};
    return tf;
}
} // namespace

// LeapOptions::recordPassages: under a narrow-band transfer function rays step over a thin
// visible shell and hit something farther; with the first-hit cell that farther cell started
// the next frame's rays beyond the shell (missed first hits), and so did the neighbours' cells
// at the pixel of a ray that stepped through a shell and hit nothing. Recording the first
// visible cell of such a passage brings them to zero here (measured, forward flight at 64x64:
// a tent of +-10 HU 94 -> 0, +-5 167 -> 0, +-1 54 -> 0, +-25 17 -> 0; stepping back, +-10
// 84 -> 0). Under the colon preset (a ramp: no closed band) it changes nothing.
TEST(Leap, PassagesThroughThinShellsAreRecorded) {
    const TubeSpec t = floatingObjectsTube();
    for (int preset = 0; preset < 2; ++preset) {
        TestScene ts = makeScene(tubeVolume(t), preset ? TransferFunction::colonDefault() : narrowBandTf(10.0));
        const Grid& g = ts.volume->grid();
        std::size_t missed[2] = {0, 0};
        std::uint64_t passages[2] = {0, 0};
        std::vector<Frame> frames[3];
        for (int on = 0; on < 3; ++on) { // 2: on, without the AVX2 approach (the same record)
            Renderer leap(ts.scene()), prc(ts.scene());
            RenderSettings s = leapSettings(true);
            s.leap.recordPassages = on >= 1;
            s.simd = on != 2;
            for (int f = 0; f < 40; ++f) {
                const ViewParams v = viewAt(tubePose(t, g, 20.0 + 1.5 * f), 64, 64, 90.0);
                Frame a, b;
                prc.render(v, prcSettings(), a);
                leap.render(v, s, b);
                if (on == 2) {
                    EXPECT_TRUE(sameFrame(frames[1][static_cast<std::size_t>(f)], b)) << f;
                    EXPECT_EQ(frames[1][static_cast<std::size_t>(f)].stats.passageRays, b.stats.passageRays) << f;
                    continue;
                }
                missed[on] += compare(a, b, 0.5).missedFirstHits;
                passages[on] += b.stats.passageRays;
                frames[on].push_back(b);
            }
        }
        // DFB records (and counts) them too: its frames are the history of LEAP's first frame and
        // of every fallback frame.
        std::uint64_t dfbPassages = 0;
        {
            Renderer dfb(ts.scene());
            RenderSettings s = leapSettings(true);
            s.mode = RenderMode::DFB;
            Frame d;
            for (int f = 0; f < 40; f += 8) {
                dfb.render(viewAt(tubePose(t, g, 20.0 + 1.5 * f), 64, 64, 90.0), s, d);
                dfbPassages += d.stats.passageRays;
            }
        }
        std::printf("[ measured ] %s: missed first hits %zu without passages, %zu with (%llu passage rays)\n",
                    preset ? "colon preset" : "tent of +-10 HU", missed[0], missed[1],
                    static_cast<unsigned long long>(passages[1]));
        EXPECT_EQ(passages[0], 0u);
        if (preset) {
            EXPECT_EQ(passages[1], 0u); // a ramp: not recorded
            EXPECT_EQ(dfbPassages, 0u);
            for (std::size_t f = 0; f < frames[0].size(); ++f) EXPECT_TRUE(sameFrame(frames[0][f], frames[1][f])) << f;
        } else {
            EXPECT_GT(missed[0], 0u);
            EXPECT_EQ(missed[1], 0u);
            // LEAP's frames count every pass's rays (its final cast too: 139216 here; the
            // detection's probes alone, as the first version counted, 4777), and DFB's have them.
            EXPECT_GT(passages[1], 40u * 1000u);
            EXPECT_GT(dfbPassages, 0u);
        }
    }
}

// Under a narrow band a shell thinner than a step shows only where a sample falls in its band:
// a speckle of pixels. On a jerky flight a shell that comes into view from the side is found by
// the new-object detection only if its flood reaches the speckle, so the flood also goes on from
// a probe that went through visible cells nearer than its start without a hit (renderer_leap.cpp,
// step 4). Without that rule this flight missed 9 first hits (scalar and AVX2 alike; 1 to 9 with
// turns of 6 to 20 degrees at 64x64 and 96x96); with it none (new-object pixels 3 -> 1094).
TEST(Leap, DetectionFloodsThroughShellsItPassedThrough) {
    const TubeSpec t = floatingObjectsTube();
    TestScene ts = makeScene(tubeVolume(t), narrowBandTf(5.0));
    const Grid& g = ts.volume->grid();
    std::size_t newObjects[2] = {0, 0};
    for (int simd = 0; simd < 2; ++simd) {
        Renderer leap(ts.scene()), prc(ts.scene());
        RenderSettings s; // the defaults
        s.mode = RenderMode::LEAP;
        s.threads = 2;
        s.simd = simd == 1;
        std::size_t missed = 0;
        for (int f = 0; f < 60; ++f) { // turns of 10 degrees between frames
            const CameraPose p = turned(tubePose(t, g, 20.0 + 1.0 * f), (f % 2 ? 5.0 : -5.0) * M_PI / 180.0);
            const ViewParams v = viewAt(p, 64, 64, 90.0);
            Frame a, b;
            prc.render(v, prcSettings(), a);
            leap.render(v, s, b);
            missed += compare(a, b, 0.5).missedFirstHits;
            newObjects[simd] += b.stats.newObjectPixels;
            EXPECT_EQ(b.stats.leapFellBack, f == 0) << f; // LEAP's reprojection on every later frame
        }
        std::printf("[ measured ] simd %d: missed first hits %zu, new-object pixels %zu\n", simd, missed,
                    newObjects[simd]);
        EXPECT_EQ(missed, 0u) << "simd " << simd;
    }
    // The same record either way; and the rule's floods (3 new-object pixels without it).
    EXPECT_EQ(newObjects[0], newObjects[1]);
    EXPECT_GT(newObjects[1], 100u);
}
