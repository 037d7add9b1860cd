// Phantoms (issue 2; the floating-objects phantom of issue 5): geometry as documented in
// phantom.cpp, determinism, the true lumen mask against the HU, and the flight paths' clearance
// checked independently with the exact distance transform.
#include "vcnav/engine/distance_transform.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/engine/phantom.hpp"

#include <gtest/gtest.h>
#include <omp.h>

#include <cmath>
#include <deque>

using namespace vcnav;

namespace {

constexpr double kPi = 3.14159265358979323846;

Mask complement(const Mask& m) {
    Mask out(m.grid(), 0);
    for (std::size_t i = 0; i < m.size(); ++i)
        out.values()[i] = m.values()[i] ? 0 : 1;
    return out;
}

glm::ivec3 nearestVoxel(const Grid& g, glm::dvec3 world) {
    const glm::dvec3 idx = g.worldToIndex(world);
    glm::ivec3 v;
    for (int a = 0; a < 3; ++a)
        v[a] = std::clamp(static_cast<int>(std::lround(idx[a])), 0, g.dim(a) - 1);
    return v;
}

// Distance (mm) from a point to the nearest feature voxel centre. The exact EDT at the point's
// nearest voxel v bounds it: the feature voxel nearest to v lies within d(v) + |eye - v| of the
// point, so a brute-force scan of that ball (pruned by the EDT) gives the exact value.
double clearanceAt(const Mask& feature, const FloatField& dist, glm::dvec3 eye) {
    const Grid& g = dist.grid();
    const glm::ivec3 v = nearestVoxel(g, eye);
    const double reach = dist.at(v.x, v.y, v.z) + glm::length(eye - g.indexToWorld(glm::dvec3(v)));
    if (!std::isfinite(reach)) return reach;
    const glm::dvec3 lo = g.worldToIndex(eye - glm::dvec3(reach)),
                     hi = g.worldToIndex(eye + glm::dvec3(reach));
    double best = reach;
    for (int k = std::max(0, static_cast<int>(std::floor(lo.z)));
         k <= std::min(g.dim(2) - 1, static_cast<int>(std::ceil(hi.z))); ++k)
        for (int j = std::max(0, static_cast<int>(std::floor(lo.y)));
             j <= std::min(g.dim(1) - 1, static_cast<int>(std::ceil(hi.y))); ++j)
            for (int i = std::max(0, static_cast<int>(std::floor(lo.x)));
                 i <= std::min(g.dim(0) - 1, static_cast<int>(std::ceil(hi.x))); ++i)
                if (feature.at(i, j, k))
                    best = std::min(best, glm::length(eye - g.indexToWorld(glm::dvec3(i, j, k))));
    return best;
}

// Every eye lies in the lumen, at least `minVoxelWidths` voxel widths (DESIGN.md sec. 2: the
// largest spacing) from every feature voxel. Returns the smallest clearance in mm.
double expectClearPath(const Phantom& ph, const Mask& feature, double minVoxelWidths) {
    const FloatField dist = distanceTransform(feature);
    const Grid& g = ph.lumen.grid();
    double worst = 1e9;
    for (std::size_t f = 0; f < ph.path.frames.size(); ++f) {
        const glm::dvec3 eye = ph.path.frames[f].pose.eye;
        const glm::dvec3 idx = g.worldToIndex(eye);
        EXPECT_TRUE(g.containsIndex(idx)) << "frame " << f;
        const glm::ivec3 v = nearestVoxel(g, eye);
        EXPECT_EQ(ph.lumen.at(v.x, v.y, v.z), 1) << "frame " << f << " eye not in the lumen";
        const double c = clearanceAt(feature, dist, eye);
        EXPECT_GE(c, minVoxelWidths * g.voxelWidthAt(idx)) << "frame " << f;
        worst = std::min(worst, c);
    }
    return worst;
}

// Unit forward and up, orthogonal; no flips between consecutive frames; t increasing; eyes
// between minStep and maxStep mm apart.
void expectGoodFrames(const Path& path, double minStep, double maxStep) {
    ASSERT_GE(path.frames.size(), 100u);
    ASSERT_LE(path.frames.size(), 300u);
    EXPECT_EQ(path.fovDeg, 90.0);
    for (std::size_t i = 0; i < path.frames.size(); ++i) {
        const auto& p = path.frames[i].pose;
        EXPECT_NEAR(glm::length(p.forward), 1.0, 1e-9) << i;
        EXPECT_NEAR(glm::length(p.up), 1.0, 1e-9) << i;
        EXPECT_NEAR(glm::dot(p.forward, p.up), 0.0, 1e-9) << i;
        if (i == 0) {
            EXPECT_EQ(path.frames[0].t, 0.0);
            continue;
        }
        const auto& q = path.frames[i - 1].pose;
        EXPECT_GT(path.frames[i].t, path.frames[i - 1].t) << i;
        EXPECT_GT(glm::dot(p.up, q.up), 0.99) << "up flips at frame " << i;
        EXPECT_GT(glm::dot(p.forward, q.forward), 0.97) << "forward jumps at frame " << i;
        const double step = glm::length(p.eye - q.eye);
        EXPECT_GE(step, minStep) << i;
        EXPECT_LE(step, maxStep) << i;
    }
}

// A lumen voxel whose 26 neighbours are lumen too: the boundary is more than half a voxel away,
// so the partial-volume ramp does not reach it.
bool interiorLumen(const Mask& m, int i, int j, int k) {
    for (int c = -1; c <= 1; ++c)
        for (int b = -1; b <= 1; ++b)
            for (int a = -1; a <= 1; ++a)
                if (!m.at(i + a, j + b, k + c)) return false;
    return true;
}

// Lumen voxels are air (their centre is inside the lumen, so the occupancy of the wall is < 1/2);
// interior ones are pure air plus noise.
void expectLumenIsAir(const Phantom& ph, double maxHu, double noiseBand) {
    const auto& d = ph.volume.dims();
    std::size_t lumen = 0;
    for (int k = 1; k + 1 < d[2]; ++k)
        for (int j = 1; j + 1 < d[1]; ++j)
            for (int i = 1; i + 1 < d[0]; ++i) {
                if (!ph.lumen.at(i, j, k)) continue;
                ++lumen;
                const int hu = ph.volume.at(i, j, k);
                ASSERT_LT(hu, maxHu) << i << "," << j << "," << k;
                if (interiorLumen(ph.lumen, i, j, k)) {
                    ASSERT_LE(std::abs(hu + 1000), noiseBand) << i << "," << j << "," << k;
                }
            }
    EXPECT_GT(lumen, 0u);
}

struct Flood {
    std::size_t voxels = 0;
    bool touchesBorder = false;
};
// 6-connected component of the lumen containing `seed`.
Flood floodLumen(const Mask& m, glm::ivec3 seed) {
    const auto& d = m.dims();
    std::vector<std::uint8_t> seen(m.size(), 0);
    std::deque<glm::ivec3> q{seed};
    seen[m.index(seed.x, seed.y, seed.z)] = 1;
    Flood f;
    const glm::ivec3 nb[6] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    while (!q.empty()) {
        const glm::ivec3 v = q.front();
        q.pop_front();
        ++f.voxels;
        for (const auto& o : nb) {
            const glm::ivec3 w = v + o;
            if (w.x < 0 || w.y < 0 || w.z < 0 || w.x >= d[0] || w.y >= d[1] || w.z >= d[2]) {
                f.touchesBorder = true;
                continue;
            }
            const std::size_t idx = m.index(w.x, w.y, w.z);
            if (seen[idx] || !m.values()[idx]) continue;
            seen[idx] = 1;
            q.push_back(w);
        }
    }
    return f;
}

std::size_t count(const Mask& m) {
    std::size_t n = 0;
    for (auto v : m.values())
        n += v;
    return n;
}

// Runs f with the OpenMP team size set to n, restoring it afterwards.
template <class F> auto withThreads(int n, F f) {
    const int old = omp_get_max_threads();
    omp_set_num_threads(n);
    auto r = f();
    omp_set_num_threads(old);
    return r;
}

// Distance from `from` along unit `dir` to the first non-lumen voxel (nearest-voxel lookup,
// 0.1 mm steps).
double marchToWall(const Mask& lumen, glm::dvec3 from, glm::dvec3 dir) {
    const Grid& g = lumen.grid();
    for (double t = 0.0; t < 100.0; t += 0.1) {
        const glm::ivec3 v = nearestVoxel(g, from + t * dir);
        if (!lumen.at(v.x, v.y, v.z)) return t;
    }
    return 100.0;
}

} // namespace

// ---- Pipe ------------------------------------------------------------------------------------

TEST(PipePhantom, FullSizeIsThePapersGeometry) {
    const Phantom ph = makePipePhantom(1);
    const Grid& g = ph.volume.grid();
    EXPECT_EQ(g.dims(), (std::array<int, 3>{512, 512, 107}));
    EXPECT_EQ(g.kind(), GridKind::Cubic);
    for (int a = 0; a < 3; ++a)
        EXPECT_DOUBLE_EQ(g.spacing(a), 0.5);
    EXPECT_TRUE(g.sameGeometry(ph.lumen.grid()));
    EXPECT_NEAR(g.origin().x, -127.75, 1e-9);
    EXPECT_NEAR(g.origin().z, -26.5, 1e-9);
    expectLumenIsAir(ph, -250, 75);
    // Lumen volume: a 20 mm radius tube along a quarter circle of radius 160 mm (251.3 mm of
    // axis), less the rubber objects (a few hundred mm^3).
    const double tube = kPi * 20.0 * 20.0 * 160.0 * kPi / 2.0;
    const double lumenMm3 = static_cast<double>(count(ph.lumen)) * 0.125;
    EXPECT_LT(lumenMm3, tube);
    EXPECT_GT(lumenMm3, tube * 0.985);
    expectGoodFrames(ph.path, 0.99, 1.01);
    EXPECT_EQ(ph.path.frames.size(), 232u);
    const double worst = expectClearPath(ph, complement(ph.lumen), 2.0);
    EXPECT_GT(worst, 12.0); // objects protrude at most 7 mm into the 20 mm lumen
    EXPECT_EQ(ph.objects.size(), 8u);
    // The wall is plastic: the voxel 21.5 mm from the axis, beside the first eye, is ~+250 HU.
    const auto& f0 = ph.path.frames.front().pose;
    const glm::ivec3 wv = nearestVoxel(g, f0.eye + 21.5 * f0.up);
    EXPECT_NEAR(ph.volume.at(wv.x, wv.y, wv.z), 250, 60);
}

TEST(PipePhantom, ObjectsSitOnTheWallAndProtrude) {
    PipePhantomOptions o;
    o.scale = 0.5; // 1 mm voxels, same geometry
    const Phantom ph = makePipePhantom(o);
    EXPECT_EQ(ph.volume.dims(), (std::array<int, 3>{256, 256, 54}));
    const Mask wall = complement(ph.lumen);
    const FloatField dist = distanceTransform(wall);
    for (const auto& obj : ph.objects) {
        // The path runs on the pipe's axis: the nearest eye gives the axis point.
        double best = 1e9;
        glm::dvec3 eye{};
        for (const auto& f : ph.path.frames)
            if (glm::length(f.pose.eye - obj.center) < best) {
                best = glm::length(f.pose.eye - obj.center);
                eye = f.pose.eye;
            }
        EXPECT_FALSE(obj.floating);
        // Attached: the object's bounding sphere reaches the inner wall (20 mm from the axis).
        EXPECT_GE(best + obj.radius, 20.0) << obj.kind;
        // Protrudes: from the axis the lumen boundary is nearer than the 20 mm wall.
        EXPECT_LT(clearanceAt(wall, dist, eye), 20.0 - 2.5)
            << obj.kind << " at " << obj.center.x << "," << obj.center.y;
        // Rubber (+100 HU) 2 mm behind the object's surface (1 mm voxels).
        const glm::dvec3 dir = glm::normalize(obj.center - eye);
        const double t = marchToWall(ph.lumen, eye, dir);
        const glm::ivec3 v = nearestVoxel(ph.volume.grid(), eye + (t + 2.0) * dir);
        EXPECT_NEAR(ph.volume.at(v.x, v.y, v.z), 100, 60) << obj.kind;
    }
    // Away from the objects the lumen radius is 20 mm: the frame 8 mm from the entry face.
    EXPECT_NEAR(clearanceAt(wall, dist, ph.path.frames[8].pose.eye), 20.0, 0.5);
}

TEST(PipePhantom, DeterministicForASeedAndTheThreadCount) {
    PipePhantomOptions o;
    o.scale = 0.25;
    const Phantom a = withThreads(1, [&] { return makePipePhantom(o); });
    const Phantom b = withThreads(2, [&] { return makePipePhantom(o); });
    EXPECT_EQ(a.volume.dims(), (std::array<int, 3>{128, 128, 27}));
    EXPECT_EQ(a.volume.values(), b.volume.values());
    EXPECT_EQ(a.lumen.values(), b.lumen.values());
    o.seed = 2;
    const Phantom c = makePipePhantom(o);
    EXPECT_NE(a.volume.values(), c.volume.values());
    EXPECT_EQ(a.lumen.values(), c.lumen.values()); // the seed changes only the noise
    o.noise = false;
    const Phantom n = makePipePhantom(o);
    // Without noise, air is exactly -1000 and partial-volume values lie between air and plastic.
    std::size_t partial = 0;
    for (auto v : n.volume.values()) {
        EXPECT_GE(v, -1000);
        EXPECT_LE(v, 250);
        partial += (v > -990 && v < 90) ? 1 : 0;
    }
    EXPECT_GT(partial, 1000u);
}

// ---- Colon -----------------------------------------------------------------------------------

TEST(ColonPhantom, GeometryLumenBodyAndPath) {
    ColonPhantomOptions o;
    o.scale = 0.5; // 2 mm voxels: the hardest case for the two-voxel clearance
    const Phantom ph = makeColonPhantom(o);
    const Grid& g = ph.volume.grid();
    EXPECT_EQ(g.dims(), (std::array<int, 3>{151, 126, 176}));
    EXPECT_EQ(g.kind(), GridKind::Cubic);
    EXPECT_DOUBLE_EQ(g.spacing(0), 2.0);
    EXPECT_NEAR(glm::length(g.origin() - glm::dvec3(-150, -125, -520)), 0.0, 1e-9);
    expectLumenIsAir(ph, -300, 110);
    // Air outside the body, not lumen; fat and soft tissue inside.
    EXPECT_LT(ph.volume.at(0, 0, 0), -900);
    EXPECT_EQ(ph.lumen.at(0, 0, 0), 0);
    std::size_t fat = 0, soft = 0, air = 0;
    for (std::size_t i = 0; i < ph.volume.size(); ++i) {
        const int v = ph.volume.values()[i];
        fat += (v > -140 && v < -60) ? 1 : 0;
        soft += (v > 0 && v < 80) ? 1 : 0;
        air += (v < -900 && !ph.lumen.values()[i]) ? 1 : 0;
    }
    EXPECT_GT(fat, ph.volume.size() / 10);
    EXPECT_GT(soft, ph.volume.size() / 20);
    EXPECT_GT(air, ph.volume.size() / 10);
    // One closed lumen: everything reachable from the first eye, never the volume border.
    const glm::ivec3 seed = nearestVoxel(g, ph.path.frames.front().pose.eye);
    const Flood f = floodLumen(ph.lumen, seed);
    EXPECT_FALSE(f.touchesBorder);
    EXPECT_EQ(f.voxels, count(ph.lumen));
    // Path: a few hundred mm along the centre line, 2.5 mm apart, clear of the wall.
    expectGoodFrames(ph.path, 2.3, 2.7);
    EXPECT_GT(ph.path.frames.back().t * 20.0, 600.0);
    expectClearPath(ph, complement(ph.lumen), 2.0);
    // The lumen radius varies along the colon (12-25 mm, folds and polyps make it narrower).
    const Mask wall = complement(ph.lumen);
    const FloatField dist = distanceTransform(wall);
    double lo = 1e9, hi = 0;
    for (const auto& fr : ph.path.frames) {
        const double c = clearanceAt(wall, dist, fr.pose.eye);
        lo = std::min(lo, c);
        hi = std::max(hi, c);
    }
    EXPECT_LT(lo, 13.0);
    EXPECT_GT(hi, 20.0);
    EXPECT_EQ(ph.objects.size(), 8u);
}

TEST(ColonPhantom, FullSizePolypsAndFolds) {
    const Phantom ph = makeColonPhantom({});
    const Grid& g = ph.volume.grid();
    EXPECT_EQ(g.dims(), (std::array<int, 3>{301, 251, 351}));
    EXPECT_DOUBLE_EQ(g.spacing(2), 1.0);
    ASSERT_EQ(ph.objects.size(), 8u);
    std::vector<double> diameters;
    for (const auto& obj : ph.objects) {
        EXPECT_EQ(obj.kind, "polyp");
        diameters.push_back(2.0 * obj.radius);
        // The nearest eye (on the centre line) sees the polyp as a bump: the wall is nearer in
        // the polyp's direction than 30 degrees around the colon to either side.
        const PathFrame* near = &ph.path.frames.front();
        for (const auto& f : ph.path.frames)
            if (glm::length(f.pose.eye - obj.center) < glm::length(near->pose.eye - obj.center))
                near = &f;
        const glm::dvec3 e = near->pose.eye, t = near->pose.forward;
        glm::dvec3 u = obj.center - e;
        u = glm::normalize(u - glm::dot(u, t) * t);
        const glm::dvec3 v = glm::cross(t, u);
        const double a = 30.0 * kPi / 180.0;
        const double dPolyp = marchToWall(ph.lumen, e, u);
        const double dLeft = marchToWall(ph.lumen, e, std::cos(a) * u + std::sin(a) * v);
        const double dRight = marchToWall(ph.lumen, e, std::cos(a) * u - std::sin(a) * v);
        EXPECT_LT(dPolyp, std::min(dLeft, dRight) - 0.9)
            << "polyp of " << 2 * obj.radius << " mm at " << obj.center.x << "," << obj.center.y
            << "," << obj.center.z;
    }
    std::sort(diameters.begin(), diameters.end());
    EXPECT_NEAR(diameters.front(), 3.0, 1e-9);
    EXPECT_NEAR(diameters.back(), 13.5, 1e-9); // 10 mm, elongated 1.35x along the colon
    // Haustral folds: along the path the lumen boundary straight "up" comes and goes in ridges.
    int ridges = 0;
    double prev = -1;
    bool inRidge = false;
    for (const auto& f : ph.path.frames) {
        const double d = marchToWall(ph.lumen, f.pose.eye, f.pose.up);
        if (prev > 0 && d < prev - 1.5) inRidge = true;
        if (inRidge && d > prev + 1.5) {
            ++ridges;
            inRidge = false;
        }
        prev = d;
    }
    EXPECT_GT(ridges, 10);
}

TEST(ColonPhantom, AnisotropicSpacing) {
    ColonPhantomOptions o;
    o.anisotropic = true;
    o.scale = 0.5;
    const Phantom ph = makeColonPhantom(o);
    const Grid& g = ph.volume.grid();
    EXPECT_EQ(g.kind(), GridKind::Regular);
    EXPECT_DOUBLE_EQ(g.spacing(0), 1.4);
    EXPECT_DOUBLE_EQ(g.spacing(1), 1.4);
    EXPECT_DOUBLE_EQ(g.spacing(2), 2.0);
    EXPECT_EQ(g.dims(), (std::array<int, 3>{215, 179, 176}));
    expectLumenIsAir(ph, -300, 110);
    expectClearPath(ph, complement(ph.lumen), 2.0);
}

TEST(ColonPhantom, TaggedFluidLiesPosterior) {
    ColonPhantomOptions o;
    o.taggedFluid = true;
    o.scale = 0.5;
    const Phantom ph = makeColonPhantom(o);
    const auto& d = ph.volume.dims();
    std::size_t fluid = 0, wrongWay = 0, lumenHigh = 0;
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j + 1 < d[1]; ++j)
            for (int i = 0; i < d[0]; ++i) {
                if (!ph.lumen.at(i, j, k)) continue;
                const int hu = ph.volume.at(i, j, k);
                if (hu > -300) ++lumenHigh;
                if (hu < 300) continue;
                ++fluid;
                // Gravity is +y (supine): below fluid there is fluid or the wall, never air.
                if (ph.lumen.at(i, j + 1, k) && ph.volume.at(i, j + 1, k) < -300) ++wrongWay;
            }
    EXPECT_GT(fluid, 500u);
    EXPECT_EQ(wrongWay, 0u);
    EXPECT_LT(lumenHigh, fluid * 2); // besides fluid only its partial-volume surface layer
    // The flight stays clear of the wall and of the fluid surface.
    Mask feature = complement(ph.lumen);
    for (std::size_t i = 0; i < feature.size(); ++i)
        if (ph.volume.values()[i] > -500) feature.values()[i] = 1;
    expectClearPath(ph, feature, 2.0);
    // Without the option there is no fluid.
    o.taggedFluid = false;
    const Phantom dry = makeColonPhantom(o);
    for (std::size_t i = 0; i < dry.volume.size(); ++i)
        if (dry.lumen.values()[i]) {
            ASSERT_LT(dry.volume.values()[i], -300);
        }
}

TEST(ColonPhantom, DeterministicForASeedAndTheThreadCount) {
    ColonPhantomOptions o;
    o.scale = 0.3;
    const Phantom a = withThreads(1, [&] { return makeColonPhantom(o); });
    const Phantom b = withThreads(2, [&] { return makeColonPhantom(o); });
    EXPECT_EQ(a.volume.values(), b.volume.values());
    EXPECT_EQ(a.lumen.values(), b.lumen.values());
    o.seed = 7;
    const Phantom c = makeColonPhantom(o);
    EXPECT_NE(a.volume.values(), c.volume.values());
    EXPECT_NE(a.lumen.values(), c.lumen.values()); // folds and polyps move with the seed
    EXPECT_NE(a.objects.front().center, c.objects.front().center);
    expectClearPath(c, complement(c.lumen), 2.0); // 3.3 mm voxels, the coarsest allowed
    o.noise = false;
    const Phantom n = makeColonPhantom(o);
    expectLumenIsAir(n, -300, 0); // no noise: interior lumen voxels are exactly -1000
}

// Folds, polyps and fluid levels move with the seed; the flight keeps its two voxel widths at the
// coarsest scale for every one of them, and all eight polyps find a place.
TEST(ColonPhantom, ClearanceHoldsAcrossSeeds) {
    for (std::uint64_t seed = 11; seed <= 16; ++seed) {
        ColonPhantomOptions o;
        o.seed = seed;
        o.scale = 0.3;
        o.taggedFluid = seed % 2 == 1;
        o.anisotropic = seed % 3 == 0;
        const Phantom ph = makeColonPhantom(o);
        EXPECT_EQ(ph.objects.size(), 8u) << "seed " << seed;
        Mask feature = complement(ph.lumen);
        for (std::size_t i = 0; i < feature.size(); ++i)
            if (ph.volume.values()[i] > -500) feature.values()[i] = 1; // tagged fluid is opaque too
        SCOPED_TRACE("seed " + std::to_string(seed));
        expectClearPath(ph, feature, 2.0);
    }
}

TEST(ColonPhantom, RejectsBadScale) {
    ColonPhantomOptions o;
    o.scale = 0.25;
    EXPECT_THROW((void)makeColonPhantom(o), InputError);
    o.scale = std::nan("");
    EXPECT_THROW((void)makeColonPhantom(o), InputError);
    PipePhantomOptions p;
    p.scale = 5.0;
    EXPECT_THROW((void)makePipePhantom(p), InputError);
}

// ---- Floating objects ------------------------------------------------------------------------

TEST(FloatingObjectsPhantom, ObjectsFloatAndEnterTheViewFromBehind) {
    const Phantom ph = makeFloatingObjectsPhantom(1);
    const Grid& g = ph.volume.grid();
    EXPECT_EQ(g.dims(), (std::array<int, 3>{101, 101, 201}));
    EXPECT_EQ(g.kind(), GridKind::Cubic);
    expectLumenIsAir(ph, -300, 60);
    expectGoodFrames(ph.path, 1.49, 1.51);
    const double worst = expectClearPath(ph, complement(ph.lumen), 2.0);
    EXPECT_GE(worst, 7.5);
    const Flood fl = floodLumen(ph.lumen, nearestVoxel(g, ph.path.frames.front().pose.eye));
    EXPECT_FALSE(fl.touchesBorder);
    EXPECT_EQ(fl.voxels, count(ph.lumen));
    // The camera steps backward while looking forward.
    for (std::size_t i = 1; i < ph.path.frames.size(); ++i) {
        const auto& p = ph.path.frames[i].pose;
        EXPECT_LT(glm::dot(p.forward, p.eye - ph.path.frames[i - 1].pose.eye), -1.4);
    }
    ASSERT_EQ(ph.objects.size(), 6u);
    int entering = 0;
    for (const auto& obj : ph.objects) {
        EXPECT_TRUE(obj.floating);
        // Floating: a shell of lumen surrounds the object; its centre is rubber.
        for (int n = 0; n < 400; ++n) {
            const double th = std::acos(1.0 - 2.0 * (n + 0.5) / 400.0), ph2 = n * 2.39996323;
            const glm::dvec3 dir(std::sin(th) * std::cos(ph2), std::sin(th) * std::sin(ph2),
                                 std::cos(th));
            const glm::ivec3 v = nearestVoxel(g, obj.center + (obj.radius + 2.0) * dir);
            ASSERT_EQ(ph.lumen.at(v.x, v.y, v.z), 1) << obj.kind << " touches something";
        }
        const glm::ivec3 c = nearestVoxel(g, obj.center);
        EXPECT_EQ(ph.lumen.at(c.x, c.y, c.z), 0);
        EXPECT_NEAR(ph.volume.at(c.x, c.y, c.z), 100, 50);
        // Behind the eye first, then in front but outside the 90 degree view, then inside it.
        int stage = 0;
        for (const auto& f : ph.path.frames) {
            const glm::dvec3 d = obj.center - f.pose.eye;
            const double along = glm::dot(d, f.pose.forward);
            const double angle =
                std::atan2(glm::length(d - along * f.pose.forward), along) * 180.0 / kPi;
            if (stage == 0 && along < -obj.radius) stage = 1;
            if (stage == 1 && along > 0 && angle > 50.0) stage = 2;
            if (stage == 2 && angle < 40.0) stage = 3;
        }
        entering += stage == 3 ? 1 : 0;
    }
    EXPECT_EQ(entering, 6);
    const Phantom other = makeFloatingObjectsPhantom(2);
    EXPECT_NE(ph.volume.values(), other.volume.values());
    EXPECT_EQ(ph.lumen.values(), other.lumen.values());
}

TEST(FloatingObjectsPhantom, DeterministicForTheThreadCount) {
    const Phantom a = withThreads(1, [] { return makeFloatingObjectsPhantom(9); });
    const Phantom b = withThreads(2, [] { return makeFloatingObjectsPhantom(9); });
    EXPECT_EQ(a.volume.values(), b.volume.values());
    EXPECT_EQ(a.lumen.values(), b.lumen.values());
    ASSERT_EQ(a.path.frames.size(), b.path.frames.size());
    for (std::size_t i = 0; i < a.path.frames.size(); ++i)
        EXPECT_EQ(a.path.frames[i].pose.eye, b.path.frames[i].pose.eye);
}
