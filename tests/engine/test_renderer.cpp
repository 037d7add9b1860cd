// PRC, DFB and ORACLE: bit-identity of the modes, first-hit depth against an independent
// exhaustive sampler, numerical care (DESIGN.md sec. 3, 4, 7; issue 4).
#include "renderer_test_util.hpp"

#include "vcnav/engine/errors.hpp"

#include <array>
#include <cstring>
#include <gtest/gtest.h>
#include <thread>

using namespace vcnav;
using namespace vcnav::test;

namespace {

ViewParams randomView(std::mt19937& rng, const Grid& g, bool inside, int w, int h) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::normal_distribution<double> n(0.0, 1.0);
    const glm::dvec3 ext = g.extent();
    ViewParams v;
    v.width = w;
    v.height = h;
    v.fovDeg = 10.0 + 140.0 * u(rng);
    const glm::dvec3 centre = g.localToWorld(0.5 * ext);
    if (inside) {
        v.pose.eye = g.localToWorld(glm::dvec3{u(rng) * ext.x, u(rng) * ext.y, u(rng) * ext.z});
        v.pose.forward = glm::dvec3{n(rng), n(rng), n(rng)};
    } else {
        const glm::dvec3 dir = glm::normalize(glm::dvec3{n(rng), n(rng), n(rng)});
        v.pose.eye = centre + dir * (glm::length(ext) * (0.6 + 1.5 * u(rng)));
        v.pose.forward = centre - v.pose.eye + glm::dvec3{n(rng), n(rng), n(rng)} * (0.2 * glm::length(ext));
    }
    v.pose.up = glm::dvec3{n(rng), n(rng), n(rng)};
    return v;
}

RenderSettings settingsFor(RenderMode m, double step, int threads = 1) {
    RenderSettings s;
    s.mode = m;
    s.stepMm = step;
    s.threads = threads;
    s.tileSize = 8;
    return s;
}

void expectSameFrame(const Frame& a, const Frame& b, const std::string& what) {
    ASSERT_EQ(a.width, b.width) << what;
    ASSERT_EQ(a.height, b.height) << what;
    std::size_t diffRgba = 0, diffDepth = 0, diffCells = 0;
    for (std::size_t i = 0; i < a.rgba.size(); ++i) diffRgba += a.rgba[i] != b.rgba[i];
    for (std::size_t i = 0; i < a.depth.size(); ++i) {
        // Bitwise equality of the depth (both are t_k of the same k).
        diffDepth += std::memcmp(&a.depth[i], &b.depth[i], sizeof(float)) != 0;
        diffCells += a.cells[i] != b.cells[i];
    }
    EXPECT_EQ(diffRgba, 0u) << what;
    EXPECT_EQ(diffDepth, 0u) << what;
    EXPECT_EQ(diffCells, 0u) << what;
}

// The ray of DESIGN.md sec. 3 for pixel (px, py), computed independently of the renderer: in
// world space, then taken to the grid's local frame and clipped against the local box by slabs.
struct RefRay {
    glm::dvec3 o{0.0}, d{0.0}; // local
    double t0 = 0.0, t1 = -1.0;
    bool hit = false;
};
RefRay referenceRay(const Grid& g, const ViewParams& v, int px, int py) {
    const CameraPose p = v.pose.orthonormalized();
    const glm::dvec3 R = glm::cross(p.forward, p.up);
    const double f = (v.height / 2.0) / std::tan(v.fovDeg / 2.0 * M_PI / 180.0);
    const glm::dvec3 dir = glm::normalize(p.forward + ((px + 0.5) - v.width / 2.0) / f * R -
                                          ((py + 0.5) - v.height / 2.0) / f * p.up);
    RefRay r;
    r.o = g.worldToLocal(p.eye);
    r.d = glm::transpose(g.direction()) * dir;
    const glm::dvec3 ext = g.extent();
    double t0 = 0.0, t1 = 1e300;
    for (int a = 0; a < 3; ++a) {
        if (std::abs(r.d[a]) < 1e-300) {
            if (r.o[a] < 0 || r.o[a] > ext[a]) return r;
            continue;
        }
        double ta = -r.o[a] / r.d[a], tb = (ext[a] - r.o[a]) / r.d[a];
        if (ta > tb) std::swap(ta, tb);
        t0 = std::max(t0, ta);
        t1 = std::min(t1, tb);
    }
    r.t0 = t0;
    r.t1 = t1;
    r.hit = t0 <= t1;
    return r;
}

// Independent first-hit sampler: every t_k of referenceRay evaluated by the engine's reference
// trilinear (volume.cpp, double) and the transfer function itself.
struct Exhaustive {
    float depth = -1.0f;
    double huAtHit = 0.0;
};
Exhaustive exhaustiveFirstHit(const Volume& vol, const TransferFunction& tf, const ViewParams& v, int px, int py,
                              double step) {
    const Grid& g = vol.grid();
    const RefRay r = referenceRay(g, v, px, py);
    if (!r.hit) return {};
    for (long k = 0;; ++k) {
        const double t = r.t0 + k * step;
        if (t > r.t1) break;
        const double hu = sampleTrilinear(vol, g.localToIndex(r.o + t * r.d));
        if (tf.opacityAt(hu) > 0.0) return {static_cast<float>(t), hu};
    }
    return {};
}

// A shaded pixel computed independently, in double: DESIGN.md sec. 3's samples on
// referenceRay, the reference trilinear HU, the transfer function's opacity corrected to the
// step (1 - (1 - a)^(step / unit)) and its colour, the gradient as the trilinear interpolation
// of the central differences (HU per mm) at the cell's 8 corners (one-sided at the volume's
// faces), a two-sided headlight (0.15 + 0.85 N.L, specular 0.25 (N.L)^20), depth cueing
// 1 / (1 + (t / depthCue)^2) and front-to-back compositing up to the early-termination
// opacity; RGBA in [0, 1].
std::array<double, 4> referencePixel(const Volume& vol, const TransferFunction& tf, const ViewParams& v,
                                     const RenderSettings& s, int px, int py) {
    const Grid& g = vol.grid();
    const RefRay r = referenceRay(g, v, px, py);
    std::array<double, 4> acc{0.0, 0.0, 0.0, 0.0};
    if (!r.hit) return acc;
    const auto& n = g.dims();
    auto centralDifference = [&](int axis, std::array<int, 3> at) {
        std::array<int, 3> lo = at, hi = at;
        lo[axis] = std::max(0, at[axis] - 1);
        hi[axis] = std::min(n[axis] - 1, at[axis] + 1);
        return (static_cast<double>(vol.at(hi[0], hi[1], hi[2])) - static_cast<double>(vol.at(lo[0], lo[1], lo[2]))) /
               (g.coord(axis, hi[axis]) - g.coord(axis, lo[axis]));
    };
    const glm::dvec3 d = glm::normalize(r.d);
    for (long k = 0;; ++k) {
        const double t = r.t0 + k * s.stepMm;
        if (t > r.t1) break;
        const glm::dvec3 idx = g.localToIndex(r.o + t * r.d);
        const double hu = sampleTrilinear(vol, idx);
        const double a0 = std::min(1.0, tf.opacityAt(hu));
        if (!(a0 > 0.0)) continue;
        const double alpha = 1.0 - std::pow(1.0 - a0, s.stepMm / tf.opacityUnitMm);
        std::array<int, 3> cell{};
        std::array<double, 3> frac{};
        for (int q = 0; q < 3; ++q) {
            cell[q] = std::clamp(static_cast<int>(std::floor(idx[q])), 0, n[q] - 2);
            frac[q] = std::clamp(idx[q] - cell[q], 0.0, 1.0);
        }
        glm::dvec3 grad(0.0);
        for (int corner = 0; corner < 8; ++corner) {
            std::array<int, 3> at{};
            double w = 1.0;
            for (int q = 0; q < 3; ++q) {
                const int o = (corner >> q) & 1;
                at[q] = cell[q] + o;
                w *= o ? frac[q] : 1.0 - frac[q];
            }
            for (int q = 0; q < 3; ++q) grad[q] += w * centralDifference(q, at);
        }
        const double len = glm::length(grad);
        const double ndl = len > 0.0 ? std::min(1.0, std::abs(glm::dot(grad, d)) / len) : 1.0;
        const double cue = 1.0 / (1.0 + (t / s.depthCueMm) * (t / s.depthCueMm));
        const double lit = (0.15 + 0.85 * ndl) * cue, spec = 0.25 * std::pow(ndl, 20.0) * cue;
        const glm::dvec3 col = tf.colorAt(hu);
        const double wgt = (1.0 - acc[3]) * alpha;
        for (int q = 0; q < 3; ++q) acc[static_cast<std::size_t>(q)] += wgt * (col[q] * lit + spec);
        acc[3] += wgt;
        if (acc[3] >= s.earlyTermination) break;
    }
    return acc;
}

// A transfer function whose breakpoints lie at whole HU, so that the renderer's tables (the
// opacity and colour at every integer HU, interpolated linearly between them) are the function
// itself: the reference and the renderer then differ only by float rounding.
TransferFunction wholeHuTf(std::mt19937& rng) {
    std::uniform_int_distribution<int> at(-900, -100), width(20, 300);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const double a = at(rng), w = width(rng), top = 0.1 + 0.9 * u(rng);
    TransferFunction tf;
    tf.opacityUnitMm = 0.5 + u(rng);
    if (u(rng) < 0.3) tf.opacity = {{-1024, 0.0}, {a, 0.0}, {a + w, top}, {a + 2 * w, 0.0}, {3071, 0.0}};
    else tf.opacity = {{-1024, 0.0}, {a, 0.0}, {a + w, top}, {3071, top}};
    tf.color = {{-1024, {u(rng), u(rng), u(rng)}}, {a + w, {u(rng), u(rng), u(rng)}}, {3071, {u(rng), u(rng), u(rng)}}};
    return tf;
}

// Distance in HU from the transfer function's zero set boundary (for borderline samples).
double borderlineHu(const TransferFunction& tf, double hu) {
    double best = 1e9;
    for (const auto& [x, a] : tf.opacity) best = std::min(best, std::abs(x - hu));
    return best;
}

} // namespace

// The central property (issue 4): DFB skips only samples of opacity 0 and resumes on the t_k
// grid, so its image, depth and cell buffer are bit-identical to PRC's; ORACLE likewise.
TEST(Renderer, DfbAndOracleBitIdenticalToPrcOnRandomScenes) {
    std::mt19937 rng(20261214);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::uint64_t prcSamples = 0, dfbSamples = 0, dfbJumps = 0, oracleSamples = 0, hits = 0;
    for (int trial = 0; trial < 36; ++trial) {
        const Kind kind = static_cast<Kind>(trial % 3);
        std::array<int, 3> dims{6 + static_cast<int>(u(rng) * 18), 6 + static_cast<int>(u(rng) * 18),
                                 5 + static_cast<int>(u(rng) * 14)};
        const Grid g = randomGrid(rng, kind, dims, trial % 4 == 3);
        TestScene ts = randomScene(rng, g);
        Renderer prc(ts.scene()), dfb(ts.scene()), oracle(ts.scene());
        double minGap = 1e9;
        for (int a = 0; a < 3; ++a) minGap = std::min(minGap, g.minGap(a));
        const double step = minGap * (0.2 + 1.3 * u(rng));
        for (int cam = 0; cam < 3; ++cam) {
            const ViewParams v = randomView(rng, g, cam != 2, 23, 17);
            Frame a, b, o;
            prc.render(v, settingsFor(RenderMode::PRC, step), a);
            dfb.render(v, settingsFor(RenderMode::DFB, step), b);
            oracle.render(v, settingsFor(RenderMode::ORACLE, step), o);
            Frame pure; // the paper's DFB without the cell-block skip
            RenderSettings ps = settingsFor(RenderMode::DFB, step);
            ps.cellSkip = false;
            dfb.render(v, ps, pure);
            Frame scalar; // one ray at a time (no AVX2 free-space phase)
            RenderSettings ss = settingsFor(RenderMode::DFB, step);
            ss.simd = false;
            dfb.render(v, ss, scalar);
            Frame oracleScalar; // visit() sample by sample instead of oracle4's four rays to a register
            RenderSettings os = settingsFor(RenderMode::ORACLE, step);
            os.simd = false;
            oracle.render(v, os, oracleScalar);
            Frame prcScalar; // rays made one at a time (makeRay) instead of four to a register
            RenderSettings pss = settingsFor(RenderMode::PRC, step);
            pss.simd = false;
            prc.render(v, pss, prcScalar);
            const std::string what = "trial " + std::to_string(trial) + " cam " + std::to_string(cam) + " kind " +
                                     toString(g.kind()) + " fov " + std::to_string(v.fovDeg);
            expectSameFrame(a, b, what + " DFB");
            expectSameFrame(a, o, what + " ORACLE");
            expectSameFrame(a, pure, what + " DFB without cell skip");
            expectSameFrame(a, scalar, what + " DFB one ray at a time");
            expectSameFrame(a, prcScalar, what + " PRC with scalar ray setup");
            expectSameFrame(a, oracleScalar, what + " ORACLE one sample at a time");
            EXPECT_EQ(oracleScalar.stats.samples, o.stats.samples) << what;
            EXPECT_EQ(oracleScalar.stats.shadedSamples, o.stats.shadedSamples) << what;
            EXPECT_GE(pure.stats.samples, b.stats.samples) << what;
            EXPECT_EQ(o.stats.samples, a.stats.shadedSamples) << what;
            EXPECT_EQ(o.stats.shadedSamples, a.stats.shadedSamples) << what;
            EXPECT_EQ(b.stats.shadedSamples, a.stats.shadedSamples) << what;
            EXPECT_LE(b.stats.samples, a.stats.samples) << what;
            prcSamples += a.stats.samples;
            dfbSamples += b.stats.samples;
            dfbJumps += b.stats.jumps;
            oracleSamples += o.stats.samples;
            for (float d : a.depth) hits += d >= 0.0f;
        }
    }
    // The scenes are not trivial: rays hit things, DFB jumps and skips a good share of samples.
    EXPECT_GT(hits, 2000u);
    EXPECT_GT(dfbJumps, 1000u);
    EXPECT_LT(dfbSamples, prcSamples * 3 / 4);
    EXPECT_LT(oracleSamples, dfbSamples);
}

TEST(Renderer, FirstHitDepthMatchesExhaustiveSampler) {
    std::mt19937 rng(7);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::size_t compared = 0, exact = 0, hitsCount = 0;
    for (int trial = 0; trial < 12; ++trial) {
        const Kind kind = static_cast<Kind>(trial % 3);
        const Grid g = randomGrid(rng, kind, {14, 12, 10}, trial % 2 == 1);
        TestScene ts = randomScene(rng, g);
        Renderer r(ts.scene());
        const double step = 0.3 + 0.5 * u(rng);
        const ViewParams v = randomView(rng, g, trial % 3 != 0, 20, 16);
        Frame fr;
        r.render(v, settingsFor(RenderMode::PRC, step, 2), fr);
        for (int y = 0; y < v.height; ++y)
            for (int x = 0; x < v.width; ++x) {
                const Exhaustive ex = exhaustiveFirstHit(*ts.volume, ts.tf, v, x, y, step);
                const float d = fr.depth[static_cast<std::size_t>(y * v.width + x)];
                ++compared;
                hitsCount += ex.depth >= 0;
                if ((ex.depth < 0) == (d < 0) && std::abs(ex.depth - d) < 1e-4f) {
                    ++exact;
                    continue;
                }
                // Otherwise only a borderline sample (HU at a zero-set boundary, decided by
                // float vs double rounding) may differ, and by one step.
                const bool borderline = ex.depth >= 0 && borderlineHu(ts.tf, ex.huAtHit) < 0.05;
                EXPECT_TRUE(borderline && d >= 0 && std::abs(d - ex.depth) <= step * 1.0001)
                    << "trial " << trial << " pixel " << x << "," << y << " prc " << d << " exhaustive " << ex.depth;
            }
    }
    EXPECT_GT(hitsCount, compared / 10);
    EXPECT_GE(exact, compared * 995 / 1000);
}

// The shading itself against referencePixel, written apart from the renderer (every mode shades
// with the same code, so the property tests comparing modes with PRC cannot see an error in
// it): the gradient's corner differences and their interpolation, the light, the depth cue,
// the opacity correction and the compositing, on random scenes of all grid kinds, rotated or
// not, from inside and outside the volume.
TEST(Renderer, ShadingMatchesAnIndependentReference) {
    std::mt19937 rng(11);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    std::size_t channels = 0, close = 0, shaded = 0;
    int worst = 0;
    for (int trial = 0; trial < 12; ++trial) {
        const Kind kind = static_cast<Kind>(trial % 3);
        const Grid g = randomGrid(rng, kind, {14, 12, 10}, trial % 2 == 1);
        TestScene ts = randomScene(rng, g, wholeHuTf);
        Renderer r(ts.scene());
        const RenderSettings s = settingsFor(RenderMode::PRC, 0.3 + 0.5 * u(rng), 2);
        const ViewParams v = randomView(rng, g, trial % 3 != 0, 24, 20);
        Frame fr;
        r.render(v, s, fr);
        for (int y = 0; y < v.height; ++y)
            for (int x = 0; x < v.width; ++x) {
                const std::array<double, 4> ref = referencePixel(*ts.volume, ts.tf, v, s, x, y);
                shaded += ref[3] > 0.0;
                for (std::size_t q = 0; q < 4; ++q) {
                    const int want = static_cast<int>(std::clamp(ref[q], 0.0, 1.0) * 255.0 + 0.5);
                    const int got = fr.rgba[4 * static_cast<std::size_t>(y * v.width + x) + q];
                    ++channels;
                    close += std::abs(got - want) <= 1;
                    worst = std::max(worst, std::abs(got - want));
                    // Float against double moves a level at most, except where the opacity
                    // crosses the early-termination threshold a sample apart (at most (1 - et) of
                    // a sample's colour: a few levels).
                    EXPECT_LE(std::abs(got - want), 6) << "trial " << trial << " pixel " << x << "," << y << " channel " << q;
                }
            }
    }
    // Enough shaded pixels for the comparison to mean something: 1274 of the 5760 at this seed
    // (the scenes drawn in the order renderer_test_util.hpp fixes; the 0.84 mutation below fails).
    EXPECT_GT(shaded, 1000u) << "the views must shade enough pixels";
    // Measured at b5f23c0: every channel equal (worst 0); a light weight of 0.84 instead of 0.85
    // in shadeComposite puts 0.19% of the channels two levels off, which this fails.
    EXPECT_GE(close, channels * 999 / 1000) << "worst difference " << worst;
}

TEST(Renderer, SameImageForAnyThreadCountAndTileSize) {
    std::mt19937 rng(11);
    const Grid g = randomGrid(rng, Kind::Rectilinear, {20, 18, 16}, false);
    TestScene ts = randomScene(rng, g);
    Renderer r(ts.scene());
    const ViewParams v = randomView(rng, g, true, 64, 48);
    for (RenderMode m : {RenderMode::PRC, RenderMode::DFB, RenderMode::ORACLE}) {
        Frame one, two, three;
        RenderSettings s = settingsFor(m, 0.4, 1);
        r.render(v, s, one);
        s.threads = 2;
        s.tileSize = 5;
        r.render(v, s, two);
        s.threads = 3;
        s.tileSize = 64;
        r.render(v, s, three);
        expectSameFrame(one, two, toString(m));
        expectSameFrame(one, three, toString(m));
    }
}

// The gradient's corner differences are kept per thread across rays (GradCache, keyed by cell
// index and frame number). A renderer of another volume on the same grid, rendered in between
// on the same thread, has the same cell indices: its kept differences must not show in this
// volume's next frame, nor in a new renderer's.
TEST(Renderer, KeptGradientsNeverCrossVolumesOrFrames) {
    std::mt19937 rng(23);
    const Grid g = randomGrid(rng, Kind::Cubic, {16, 14, 12}, false);
    TestScene a = randomScene(rng, g);
    auto vb = std::make_unique<Volume>(*a.volume);
    const auto& d = g.dims();
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j < d[1]; ++j)
            for (int i = 0; i < d[0]; ++i) // the same walls, other gradients
                vb->at(i, j, k) = static_cast<std::int16_t>(vb->at(i, j, k) + ((i + 2 * j + 3 * k) % 5) * 40 - 80);
    TestScene b = makeScene(std::move(vb), a.tf);
    const ViewParams v = randomView(rng, g, false, 96, 80);
    for (RenderMode m : {RenderMode::PRC, RenderMode::DFB, RenderMode::ORACLE, RenderMode::LEAP}) {
        const RenderSettings s = settingsFor(m, 0.4, 1);
        Frame first, other, again, fresh;
        Renderer rb(b.scene());
        rb.render(v, s, first);
        ASSERT_GT(first.stats.shadedSamples, 1000u) << "the view must shade enough of the wall";
        Renderer ra(a.scene());
        ra.render(v, s, other);
        EXPECT_NE(std::memcmp(first.rgba.data(), other.rgba.data(), first.rgba.size()), 0)
            << "the two volumes must shade differently";
        rb.resetHistory();
        rb.render(v, s, again);
        expectSameFrame(first, again, std::string(toString(m)) + ": after another volume");
        ra.render(v, s, other);
        Renderer rb2(b.scene());
        rb2.render(v, s, fresh);
        expectSameFrame(first, fresh, std::string(toString(m)) + ": a new renderer");
    }
}

TEST(Renderer, CancelledRenderReturnsEarly) {
    std::mt19937 rng(5);
    const Grid g = randomGrid(rng, Kind::Cubic, {16, 16, 16}, false);
    TestScene ts = randomScene(rng, g);
    Renderer r(ts.scene());
    std::atomic<bool> cancel{true};
    Frame f;
    RenderSettings s = settingsFor(RenderMode::PRC, 0.5, 2);
    r.render(randomView(rng, g, true, 64, 64), s, f, &cancel);
    EXPECT_TRUE(f.stats.cancelled);
    EXPECT_EQ(f.stats.samples, 0u);
    cancel = false;
    r.render(randomView(rng, g, true, 64, 64), s, f, &cancel);
    EXPECT_FALSE(f.stats.cancelled);
    EXPECT_GT(f.stats.samples, 0u);
    // Cancelled from another thread while rendering a large frame.
    std::atomic<bool> late{false};
    std::thread t([&] {
        std::this_thread::sleep_for(std::chrono::milliseconds(5));
        late = true;
    });
    Frame big;
    r.render(randomView(rng, g, true, 2048, 2048), settingsFor(RenderMode::PRC, 0.05, 1), big, &late);
    t.join();
    EXPECT_TRUE(big.stats.cancelled);
}

// --- numerical care (issue 4) ---

namespace {
// A small volume with a visible slab in its middle and one voxel of tissue at a corner.
TestScene slabScene(const Grid& g) {
    auto v = std::make_unique<Volume>(g, std::int16_t{-1000});
    const auto& d = g.dims();
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j < d[1]; ++j)
            for (int i = 0; i < d[0]; ++i)
                if (i == d[0] / 2 || (i == 0 && j == 0 && k == 0)) v->at(i, j, k) = 40;
    TransferFunction tf = TransferFunction::colonDefault();
    return makeScene(std::move(v), tf);
}

void checkFrameSane(const Frame& f, const Grid& g, const ViewParams& v, const std::string& what) {
    const CameraPose p = v.pose.orthonormalized();
    const glm::dvec3 R = glm::cross(p.forward, p.up);
    const double fl = (v.height / 2.0) / std::tan(v.fovDeg / 2.0 * M_PI / 180.0);
    const glm::dvec3 ext = g.extent();
    for (int y = 0; y < f.height; ++y)
        for (int x = 0; x < f.width; ++x) {
            const std::size_t i = static_cast<std::size_t>(y * f.width + x);
            const float d = f.depth[i];
            ASSERT_TRUE(std::isfinite(d)) << what;
            if (d < 0) {
                ASSERT_EQ(d, -1.0f) << what;
                ASSERT_EQ(f.cells[i], -1) << what;
                continue;
            }
            // The first-hit sample lies inside the volume box.
            const glm::dvec3 dir = glm::normalize(p.forward + ((x + 0.5) - v.width / 2.0) / fl * R -
                                                  ((y + 0.5) - v.height / 2.0) / fl * p.up);
            const glm::dvec3 l = g.worldToLocal(p.eye + static_cast<double>(d) * dir);
            for (int a = 0; a < 3; ++a) {
                ASSERT_GE(l[a], -1e-3) << what;
                ASSERT_LE(l[a], ext[a] + 1e-3) << what;
            }
            ASSERT_GE(f.cells[i], 0) << what;
            ASSERT_LT(static_cast<std::size_t>(f.cells[i]), g.voxelCount()) << what;
        }
}

void checkAllModes(const TestScene& ts, const ViewParams& v, double step, const std::string& what,
                   bool exhaustive = true) {
    Renderer r(ts.scene());
    Frame a, b, o;
    r.render(v, settingsFor(RenderMode::PRC, step, 2), a);
    r.render(v, settingsFor(RenderMode::DFB, step, 2), b);
    r.render(v, settingsFor(RenderMode::ORACLE, step, 2), o);
    expectSameFrame(a, b, what + " DFB");
    RenderSettings scalar = settingsFor(RenderMode::DFB, step, 2);
    scalar.simd = false;
    Frame sc;
    r.render(v, scalar, sc);
    expectSameFrame(a, sc, what + " DFB one ray at a time");
    expectSameFrame(a, o, what + " ORACLE");
    checkFrameSane(a, ts.volume->grid(), v, what);
    if (!exhaustive) return;
    for (int y = 0; y < v.height; ++y)
        for (int x = 0; x < v.width; ++x) {
            const Exhaustive ex = exhaustiveFirstHit(*ts.volume, ts.tf, v, x, y, step);
            const float d = a.depth[static_cast<std::size_t>(y * v.width + x)];
            ASSERT_EQ(ex.depth < 0, d < 0) << what << " pixel " << x << "," << y;
            if (d >= 0) {
                ASSERT_NEAR(d, ex.depth, 1e-4) << what << " pixel " << x << "," << y;
            }
        }
}
} // namespace

TEST(RendererNumerics, RaysParallelToAxes) {
    const Grid g = Grid::uniform({9, 8, 7}, glm::dvec3(1.0, 1.5, 2.0), glm::dvec3(-500.0, -500.0, -500.0));
    const TestScene ts = slabScene(g);
    const glm::dvec3 c = g.localToWorld(0.5 * g.extent());
    const glm::dvec3 axes[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    for (const auto& a : axes) {
        ViewParams v;
        v.width = v.height = 1; // the single ray is exactly F
        v.fovDeg = 60.0;
        v.pose.forward = a;
        v.pose.up = std::abs(a.y) > 0 ? glm::dvec3(0, 0, 1) : glm::dvec3(0, 1, 0);
        for (double back : {0.0, 30.0}) { // eye inside and outside
            v.pose.eye = c - a * back;
            checkAllModes(ts, v, 0.25, "axis");
        }
        // The eye on a box face, the ray along the face: it grazes the box boundary.
        v.pose.eye = g.localToWorld(glm::dvec3(0.0, 0.0, 0.0)) - a * 3.0;
        checkAllModes(ts, v, 0.25, "graze");
    }
}

TEST(RendererNumerics, EyeOnVoxelAndCellBoundaries) {
    const Grid g = Grid::uniform({12, 10, 9}, glm::dvec3(0.8), glm::dvec3(-500.0, 12.5, -480.0));
    const TestScene ts = slabScene(g);
    std::mt19937 rng(3);
    const glm::dvec3 eyes[] = {g.indexToLocal(glm::dvec3(2, 3, 4)), g.indexToLocal(glm::dvec3(2, 3.5, 4)),
                               g.indexToLocal(glm::dvec3(0, 0, 0)), g.indexToLocal(glm::dvec3(11, 9, 8)),
                               g.indexToLocal(glm::dvec3(6, 0, 4))};
    for (const auto& e : eyes) {
        ViewParams v = randomView(rng, g, true, 31, 29);
        v.pose.eye = g.localToWorld(e);
        checkAllModes(ts, v, 0.4, "eye on boundary");
    }
}

TEST(RendererNumerics, TinyAndHugeImages) {
    const Grid g = Grid::uniform({4, 4, 4}, glm::dvec3(1.0), glm::dvec3(-500.0));
    auto v = std::make_unique<Volume>(g, std::int16_t{-1000});
    v->at(1, 1, 1) = v->at(2, 2, 2) = 100;
    const TestScene ts = makeScene(std::move(v), TransferFunction::colonDefault());
    ViewParams view;
    view.pose.eye = g.localToWorld(glm::dvec3(1.5, 1.5, -20.0));
    view.pose.forward = {0.01, 0.02, 1.0};
    view.pose.up = {0, 1, 0};
    view.fovDeg = 20.0;
    view.width = view.height = 1;
    checkAllModes(ts, view, 0.1, "1x1");
    view.width = view.height = 2048;
    checkAllModes(ts, view, 0.5, "2048x2048", false);
    Renderer r(ts.scene());
    Frame f;
    r.render(view, settingsFor(RenderMode::PRC, 0.5, 2), f);
    std::size_t hits = 0;
    for (float d : f.depth) hits += d >= 0;
    EXPECT_GT(hits, 1000u); // the tiny volume covers part of the big image
}

TEST(RendererNumerics, FieldOfViewExtremes) {
    std::mt19937 rng(9);
    for (double fov : {10.0, 45.0, 90.0, 120.0, 150.0}) {
        for (Kind kind : {Kind::Cubic, Kind::Regular, Kind::Rectilinear}) {
            const Grid g = randomGrid(rng, kind, {12, 11, 10}, false);
            const TestScene ts = randomScene(rng, g);
            ViewParams v = randomView(rng, g, true, 24, 18);
            v.fovDeg = fov;
            checkAllModes(ts, v, 0.3, "fov " + std::to_string(fov));
        }
    }
}

TEST(RendererNumerics, AnisotropyAndRectilinearGaps) {
    std::mt19937 rng(13);
    // 1:5 anisotropy, and rectilinear gaps from 0.5 to 5 mm, with the eye inside and outside.
    const Grid aniso = Grid::uniform({14, 14, 6}, glm::dvec3(0.5, 0.5, 2.5), glm::dvec3(-500.0));
    std::array<std::vector<double>, 3> c{std::vector<double>{0, 0.5, 5.5, 6, 11, 11.5, 16.5},
                                         std::vector<double>{0, 5, 5.5, 10.5, 11, 16},
                                         std::vector<double>{0, 0.5, 1, 6, 6.5, 11.5}};
    const Grid rect = Grid::rectilinear(c, glm::dvec3(-500.0, -500.0, -500.0));
    for (const Grid* g : {&aniso, &rect}) {
        const TestScene ts = randomScene(rng, *g);
        for (int cam = 0; cam < 4; ++cam) checkAllModes(ts, randomView(rng, *g, cam < 2, 21, 19), 0.3, "grid");
    }
}

TEST(RendererNumerics, EmptyAndFullVolumesAndBadSettings) {
    const Grid g = Grid::uniform({6, 6, 6}, glm::dvec3(1.0));
    std::mt19937 rng(1);
    // Nothing visible: the distance field is +inf everywhere; DFB leaves at once.
    TestScene empty = makeScene(std::make_unique<Volume>(g, std::int16_t{-1000}), TransferFunction::colonDefault());
    Renderer r(empty.scene());
    Frame f;
    const ViewParams v = randomView(rng, g, true, 16, 16);
    r.render(v, settingsFor(RenderMode::DFB, 0.25), f);
    for (float d : f.depth) EXPECT_EQ(d, -1.0f);
    EXPECT_LE(f.stats.samples, 16u * 16u);
    // All visible.
    TestScene full = makeScene(std::make_unique<Volume>(g, std::int16_t{100}), TransferFunction::colonDefault());
    checkAllModes(full, v, 0.25, "full");
    // Invalid settings never throw: a blank frame.
    RenderSettings bad = settingsFor(RenderMode::PRC, 0.0);
    Renderer rf(full.scene());
    rf.render(v, bad, f);
    EXPECT_EQ(f.width, 16);
    for (float d : f.depth) EXPECT_EQ(d, -1.0f);
    ViewParams badView = v;
    badView.fovDeg = 180.0;
    rf.render(badView, settingsFor(RenderMode::PRC, 0.5), f);
    for (float d : f.depth) EXPECT_EQ(d, -1.0f);
}

TEST(RendererNumerics, SceneValidation) {
    const Grid g = Grid::uniform({6, 6, 6}, glm::dvec3(1.0));
    Volume v(g, -1000);
    FloatField wrong(Grid::uniform({5, 6, 6}, glm::dvec3(1.0)));
    const Scene noVolume{nullptr, nullptr, TransferFunction::colonDefault()};
    EXPECT_THROW(Renderer{noVolume}, InputError);
    const Scene wrongField{&v, &wrong, TransferFunction::colonDefault()};
    EXPECT_THROW(Renderer{wrongField}, InputError);
    const Scene badTf{&v, nullptr, TransferFunction{}};
    EXPECT_THROW(Renderer{badTf}, InputError);
}
