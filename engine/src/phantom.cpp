// Procedural phantoms (issue 2; the floating-objects phantom for issue 5).
//
// Every phantom is an analytic scene sampled at the voxel centres. Each material region has a
// signed distance (mm, negative inside); a voxel takes the region's material with the occupancy
// clamp(0.5 - sd / w, 0, 1), w = the voxel width: the box-filtered coverage of a planar edge, so
// edges carry partial-volume values as a CT scanner's do. Regions are painted in a fixed order
// (each over the previous ones) so that overlaps have a defined material. CT noise is added last.
// The true lumen mask is "voxel centre inside the lumen region" (sd < 0), i.e. occupancy > 0.5.
//
// Geometry (world = LPS mm; index (i, j, k) -> world = origin + (i, j, k) * spacing):
//
// PIPE (paper sec. 6: "a CT scan of a plastic pipe of 20 mm radius forming a cubic volume of
//   512 x 512 x 107"). 512 x 512 x 107 voxels, cubic spacing 0.5 mm (extent 255.5 x 255.5 x 53
//   mm: the 107 slices span the pipe's 46 mm outer diameter with 3.5 mm of air on each side),
//   origin (-127.75, -127.75, -26.5) so the volume is centred on the world origin. The pipe's
//   axis is a quarter circle of radius 160 mm in the slice plane z = 26.5 mm (local), centred on
//   the local corner (0, 0): it enters through the face y = 0 and leaves through the face x = 0,
//   both perpendicularly; axis length 251.3 mm. Inner radius 20 mm, wall 3 mm (outer radius 23),
//   plastic +250 HU; air -1000 HU inside and outside. Eight rubber objects (+100 HU) are attached
//   to the inner wall (table kPipeObjects below: arc position, angle around the axis, shape,
//   size, protrusion into the lumen <= 7 mm). Noise: Gaussian, sigma 12 HU. The flight goes along
//   the axis from arc length 10 mm to 241 mm in 1 mm steps (232 frames, 20 mm/s), forward = the
//   tangent, up = +z (constant: the axis is planar, and parallel transport keeps it). Clearance
//   from the eye to the lumen boundary >= 13 mm (26 voxels).
//   Scaled variant (PipePhantomOptions::scale): spacing 0.5/scale, same extent and geometry.
//
// COLON. Extent 300 (x, right-left) x 250 (y, anterior-posterior) x 350 (z, inferior-superior)
//   mm, origin (-150, -125, -520), so the body centre is at world (0, 0, -345). Default spacing
//   1 mm cubic (301 x 251 x 351 voxels); --anisotropic 0.7 x 0.7 x 1.0 mm (429 x 358 x 351);
//   scale s divides the spacing. The colon's centre line is a uniform cubic B-spline through 20
//   control points (kColonControl: rectum at x = 0 posterior and inferior, sigmoid loop anterior
//   to the left, descending colon on the patient's left (+x), splenic flexure, transverse colon
//   anterior and sagging, hepatic flexure, ascending colon on the right (-x), caecum), resampled
//   at 1 mm of arc length; its lumen is the union of spheres of the interpolated radius (14 to 25
//   mm) along it, closed at both ends. Wall 2.5 mm, +40 HU. Haustral folds: ring-shaped inward
//   ridges every 18-26 mm (seeded) from arc length 45 mm to the end, 7 mm wide at the base,
//   height 22-35% of the radius with a three-lobed variation around the ring (the taeniae).
//   Eight sessile polyps (+45 HU) of 3, 4, 5, 6, 7, 8, 9 and 10 mm diameter, three of them
//   elongated 1.35x along the colon, at seeded positions between folds. Around the colon 4 mm of
//   pericolic fat; the body: an elliptic cylinder (semi-axes 138 +- 4 by 105 mm, centre y = +10)
//   of soft tissue (+40 HU) with 2 mm skin, 16 mm subcutaneous fat (-100 HU), 10 mm abdominal
//   muscle (+50 HU), a fat-filled cavity (-100 HU) holding the colon, a vertebral column (+250 HU
//   with a +700 HU cortex), psoas muscles and four soft-tissue organs; air (-1000 HU) outside the
//   body. Noise: Gaussian, sigma 20 HU. Tagged fluid (option): the patient lies supine, so gravity
//   points posterior = +y in LPS (prone, option: anterior, -y, and "posterior" below reads
//   "anterior"); at each local posterior-most stretch of the colon a pool of
//   +550 HU fills the lumen below a horizontal level (world y > level), the level chosen so that
//   the centre line stays >= 8 mm above it. The lumen mask then holds air and fluid.
//   The flight goes along the centre line (758 mm) from the rectum to the caecum in 2.5 mm steps
//   (292 frames, 20 mm/s),
//   up = anterior (-y) at the start, parallel-transported. Every fold, polyp and fluid level
//   leaves >= 8 mm between the centre line and the lumen boundary, which is >= 2 voxel widths
//   for every allowed scale (0.3 .. 2; at 0.3 the voxel width is 3.33 mm).
//
// FLOATING OBJECTS (issue 5, paper sec. 6: "when we stepped back from the further rubber block
//   ... we detected the closer rubber block ... as a new incoming object"). 101 x 101 x 201
//   voxels, cubic 1 mm, origin (-50, -50, -100). A straight plastic tube (+250 HU) along z through
//   local (50, 50): inner radius 34 mm, wall 4 mm, closed by 4 mm end plates; lumen z in [12, 188]
//   mm (local). Six rubber objects (+100 HU: spheres and rounded blocks, kFloatingObjects) float
//   10 to 30 mm off the axis, at least 3 mm from the wall and 8 mm from the axis. The flight looks
//   along +z and steps BACKWARD (-z) on the axis from z = 178 to z = 22 mm in 1.5 mm steps (105
//   frames): each object passes the eye and then enters the view from its periphery, nearer than
//   the surface seen there before. Noise sigma 10 HU.
#include "vcnav/engine/phantom.hpp"

#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <array>
#include <cmath>
#include <limits>
#include <random>
#include <sstream>
#include <stdexcept>

namespace vcnav {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr double kAirHu = -1000.0;

// ---- Deterministic random numbers ------------------------------------------------------------

std::uint64_t splitmix64(std::uint64_t x) {
    x += 0x9E3779B97F4A7C15ull;
    x = (x ^ (x >> 30)) * 0xBF58476D1CE4E5B9ull;
    x = (x ^ (x >> 27)) * 0x94D049BB133111EBull;
    return x ^ (x >> 31);
}

// Seeds of independent streams: (user seed, purpose, index) -> 64 bits.
enum Stream : std::uint64_t { kNoiseStream = 1, kFoldStream = 2, kPolypStream = 3 };
std::uint64_t streamSeed(std::uint64_t seed, Stream stream, std::uint64_t index) {
    return splitmix64(splitmix64(splitmix64(seed) ^ static_cast<std::uint64_t>(stream)) ^ index);
}

// std::mt19937_64's output sequence is fixed by the standard; the distributions on top of it are
// not (std::normal_distribution is implementation-defined), so they are implemented here.
class Rng {
  public:
    explicit Rng(std::uint64_t seed) : gen_(seed) {}
    // Uniform in [0, 1) from the top 53 bits.
    double uniform() { return static_cast<double>(gen_() >> 11) * 0x1.0p-53; }
    double uniform(double a, double b) { return a + (b - a) * uniform(); }
    // Standard normal by the Box-Muller transform (both values of a pair are used).
    double normal() {
        if (hasSpare_) {
            hasSpare_ = false;
            return spare_;
        }
        const double u1 = 1.0 - uniform(); // (0, 1]: log is finite
        const double u2 = uniform();
        const double r = std::sqrt(-2.0 * std::log(u1));
        spare_ = r * std::sin(2.0 * kPi * u2);
        hasSpare_ = true;
        return r * std::cos(2.0 * kPi * u2);
    }

  private:
    std::mt19937_64 gen_;
    bool hasSpare_ = false;
    double spare_ = 0.0;
};

// ---- Shapes and partial volume ---------------------------------------------------------------

// Box-filtered coverage of a voxel of width w by the region sd < 0.
inline double occupancy(double sd, double w) {
    return std::clamp(0.5 - sd / w, 0.0, 1.0);
}
inline double paint(double hu, double material, double alpha) {
    return hu + (material - hu) * alpha;
}

inline std::int16_t toHu(double hu) {
    return static_cast<std::int16_t>(std::clamp(std::lround(hu), -1024L, 3071L));
}

// An object with its own frame: an ellipsoid or a rounded box.
struct Shape {
    enum class Kind { Ellipsoid, RoundedBox };
    Kind kind = Kind::Ellipsoid;
    glm::dvec3 center{0.0}; // local mm
    glm::dmat3 axes{1.0};   // columns: orthonormal axes of the object
    glm::dvec3 half{1.0};   // semi-axes (ellipsoid) or half sizes (box)
    double round = 0.0;     // edge rounding radius of a box

    [[nodiscard]] double boundingRadius() const {
        return kind == Kind::Ellipsoid ? std::max({half.x, half.y, half.z}) : glm::length(half);
    }
    // Signed distance (mm): exact for spheres and rounded boxes; for an ellipsoid
    // (|q/a| - 1) * min(a), a lower bound of the distance in magnitude (|q/a| is Lipschitz with
    // constant 1/min(a)), which is all the partial-volume ramp and the clearance need.
    [[nodiscard]] double sd(glm::dvec3 p) const {
        const glm::dvec3 q = glm::transpose(axes) * (p - center);
        if (kind == Kind::Ellipsoid) {
            const double m = std::min({half.x, half.y, half.z});
            return (glm::length(q / half) - 1.0) * m;
        }
        const glm::dvec3 d = glm::abs(q) - (half - glm::dvec3(round));
        return glm::length(glm::max(d, glm::dvec3(0.0))) +
               std::min(std::max({d.x, d.y, d.z}), 0.0) - round;
    }
};

// Orthonormal frame whose columns are (t, b, n) from a tangent t and an inward normal n.
glm::dmat3 frameFrom(glm::dvec3 t, glm::dvec3 n) {
    t = glm::normalize(t);
    n = glm::normalize(n - glm::dot(n, t) * t);
    return glm::dmat3(t, glm::cross(n, t), n);
}

// ---- Paths -----------------------------------------------------------------------------------

// A flight through eyes (world), forward = the tangent (central differences), up parallel
// transported along the polyline by the double-reflection rotation-minimising frame (Wang,
// Juettler, Zheng, Liu 2008), so it never flips; t = arc length / speed.
Path pathAlong(const std::vector<glm::dvec3>& eyes, glm::dvec3 initialUp, double speedMmPerS) {
    Path path;
    path.fovDeg = 90.0;
    const std::size_t n = eyes.size();
    if (n < 2) throw std::logic_error("phantom path needs two eyes");
    std::vector<glm::dvec3> tan(n);
    for (std::size_t i = 0; i < n; ++i) {
        const glm::dvec3 a = eyes[i == 0 ? 0 : i - 1], b = eyes[i + 1 == n ? n - 1 : i + 1];
        tan[i] = glm::normalize(b - a);
    }
    glm::dvec3 up = initialUp - glm::dot(initialUp, tan[0]) * tan[0];
    up = glm::normalize(up);
    double t = 0.0;
    for (std::size_t i = 0; i < n; ++i) {
        if (i > 0) {
            const glm::dvec3 v1 = eyes[i] - eyes[i - 1];
            const double c1 = glm::dot(v1, v1);
            t += std::sqrt(c1) / speedMmPerS;
            const glm::dvec3 rL = up - (2.0 / c1) * glm::dot(v1, up) * v1;
            const glm::dvec3 tL = tan[i - 1] - (2.0 / c1) * glm::dot(v1, tan[i - 1]) * v1;
            const glm::dvec3 v2 = tan[i] - tL;
            const double c2 = glm::dot(v2, v2);
            up = c2 > 1e-300 ? rL - (2.0 / c2) * glm::dot(v2, rL) * v2 : rL;
            up = glm::normalize(up - glm::dot(up, tan[i]) * tan[i]); // remove rounding drift
        }
        PathFrame f;
        f.t = t;
        f.pose.eye = eyes[i];
        f.pose.forward = tan[i];
        f.pose.up = up;
        path.frames.push_back(f);
    }
    return path;
}

void checkScale(double scale, double lo, double hi, const char* what) {
    if (!std::isfinite(scale) || scale < lo || scale > hi) {
        std::ostringstream s;
        s << what << " phantom: scale must be between " << lo << " and " << hi << ", got " << scale;
        throw InputError(s.str());
    }
}

// base / scale, rounded to 1e-9 mm so that scales like 0.4 give 1.75 mm, not 1.7499999999999998.
glm::dvec3 scaledSpacing(glm::dvec3 base, double scale) {
    glm::dvec3 s = base / scale;
    for (int a = 0; a < 3; ++a)
        s[a] = std::round(s[a] * 1e9) / 1e9;
    return s;
}

std::array<int, 3> dimsFor(glm::dvec3 extent, glm::dvec3 spacing) {
    std::array<int, 3> d{};
    for (int a = 0; a < 3; ++a)
        d[static_cast<std::size_t>(a)] =
            static_cast<int>(std::floor(extent[a] / spacing[a] + 1e-9)) + 1;
    checkVolumeSize({d[0], d[1], d[2]}, 3); // int16 volume + uint8 mask
    return d;
}

std::string fmt(double v, int prec = 1) {
    std::ostringstream s;
    s.setf(std::ios::fixed);
    s.precision(prec);
    s << v;
    return s.str();
}

// ---- Pipe ------------------------------------------------------------------------------------

constexpr double kPlasticHu = 250.0;
constexpr double kRubberHu = 100.0;

constexpr double kPipeSpacing = 0.5;
constexpr double kPipeExtentXY = 255.5, kPipeExtentZ = 53.0;
constexpr double kPipeBend = 160.0; // radius of the axis' quarter circle (mm)
constexpr double kPipeInner = 20.0; // paper: "a plastic pipe of 20 mm radius"
constexpr double kPipeOuter = 23.0; // 3 mm wall
constexpr double kPipeNoise = 12.0;

// Objects on the pipe's inner wall: arc length s along the axis, angle psi around the axis
// (0 = outer side of the bend, 90 = +z, 180 = inner side, 270 = -z), shape and size (along the
// axis, around it, radially: semi-axes or half sizes, mm), rounding, protrusion into the lumen.
struct WallObjectSpec {
    double s, psiDeg;
    bool block;
    double ht, hb, hn, round, protrusion;
};
constexpr WallObjectSpec kPipeObjects[] = {
    {40.0, 270.0, false, 5.0, 5.0, 5.0, 0.0, 5.0},  // hemispherical polyp on the floor
    {65.0, 150.0, false, 3.5, 3.5, 3.5, 0.0, 5.5},  // small polyp, more than a hemisphere
    {90.0, 30.0, true, 6.0, 4.0, 3.5, 1.5, 5.0},    // rubber block
    {115.0, 200.0, false, 6.0, 6.0, 6.0, 0.0, 4.0}, // flat cap
    {140.0, 0.0, true, 5.0, 5.0, 4.0, 2.0, 7.0},    // block on the outer side of the bend
    {165.0, 100.0, false, 2.5, 2.5, 2.5, 0.0, 3.5}, // tiny polyp
    {190.0, 300.0, true, 4.0, 7.0, 3.0, 1.5, 5.0},  // wide flat block
    {215.0, 60.0, false, 5.5, 4.5, 4.5, 0.0, 6.0},  // elongated polyp
};

struct PipeGeometry {
    double zc;         // local z of the axis plane
    glm::dvec3 origin; // world origin
    std::vector<Shape> objects;
};

glm::dvec3 pipeAxisPoint(double s, double zc) {
    const double th = s / kPipeBend;
    return {kPipeBend * std::cos(th), kPipeBend * std::sin(th), zc};
}

PipeGeometry pipeGeometry() {
    PipeGeometry g;
    g.zc = kPipeExtentZ / 2.0;
    g.origin = glm::dvec3(-kPipeExtentXY / 2.0, -kPipeExtentXY / 2.0, -kPipeExtentZ / 2.0);
    for (const auto& o : kPipeObjects) {
        const double th = o.s / kPipeBend, psi = o.psiDeg * kPi / 180.0;
        const glm::dvec3 axis = pipeAxisPoint(o.s, g.zc);
        const glm::dvec3 tangent(-std::sin(th), std::cos(th), 0.0);
        const glm::dvec3 outward(std::cos(th), std::sin(th), 0.0);
        const glm::dvec3 d = std::cos(psi) * outward + std::sin(psi) * glm::dvec3(0, 0, 1);
        Shape sh;
        sh.kind = o.block ? Shape::Kind::RoundedBox : Shape::Kind::Ellipsoid;
        sh.half = {o.ht, o.hb, o.hn};
        sh.round = o.round;
        sh.axes = frameFrom(tangent, -d);
        // The object's innermost point lies `protrusion` inside the wall surface.
        sh.center = axis + (kPipeInner - o.protrusion + o.hn) * d;
        g.objects.push_back(sh);
    }
    return g;
}

} // namespace

Phantom makePipePhantom(std::uint64_t seed) {
    PipePhantomOptions o;
    o.seed = seed;
    return makePipePhantom(o);
}

Phantom makePipePhantom(const PipePhantomOptions& options) {
    checkScale(options.scale, 0.2, 2.0, "pipe");
    const double sp = scaledSpacing(glm::dvec3(kPipeSpacing), options.scale).x;
    const auto dims = dimsFor({kPipeExtentXY, kPipeExtentXY, kPipeExtentZ}, glm::dvec3(sp));
    const PipeGeometry geo = pipeGeometry();
    Phantom ph;
    ph.volume = Volume(Grid::uniform(dims, glm::dvec3(sp), geo.origin));
    ph.lumen = Mask(ph.volume.grid(), 0);
    const double w = sp;
    const int nx = dims[0], ny = dims[1], nz = dims[2];

#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < nz; ++k) {
        Rng rng(streamSeed(options.seed, kNoiseStream, static_cast<std::uint64_t>(k)));
        const double z = k * sp, dz = z - geo.zc;
        // Objects that reach this slice.
        std::vector<const Shape*> near;
        for (const auto& s : geo.objects)
            if (std::abs(s.center.z - z) < s.boundingRadius() + w) near.push_back(&s);
        for (int j = 0; j < ny; ++j) {
            const double y = j * sp;
            for (int i = 0; i < nx; ++i) {
                const double x = i * sp;
                const double dr = std::hypot(x, y) - kPipeBend;
                const double r = std::sqrt(dr * dr + dz * dz); // distance from the axis
                double hu = kAirHu;
                bool lumen = false;
                if (r < kPipeOuter + w) {
                    // Solid = wall or object. Its occupancy comes from the union's distance, so a
                    // voxel whose centre is in the lumen is always more than half air; the solid's
                    // HU mixes plastic and rubber by their own occupancies.
                    const double sdOuter = r - kPipeOuter;
                    const double sdWall = std::max(sdOuter, kPipeInner - r);
                    double sdObjects = std::numeric_limits<double>::infinity();
                    const glm::dvec3 p(x, y, z);
                    for (const Shape* s : near)
                        if (glm::length(p - s->center) <= s->boundingRadius() + w)
                            sdObjects = std::min(sdObjects, std::max(s->sd(p), sdOuter));
                    const double aWall = occupancy(sdWall, w), aObj = occupancy(sdObjects, w);
                    if (aWall + aObj > 0.0) {
                        const double solid =
                            (aWall * kPlasticHu + aObj * kRubberHu) / (aWall + aObj);
                        hu = paint(hu, solid, occupancy(std::min(sdWall, sdObjects), w));
                    }
                    lumen = r < kPipeInner && sdObjects > 0.0;
                }
                if (options.noise) hu += kPipeNoise * rng.normal();
                const std::size_t idx = ph.volume.index(i, j, k);
                ph.volume.values()[idx] = toHu(hu);
                ph.lumen.values()[idx] = lumen ? 1 : 0;
            }
        }
    }

    // Flight along the axis, 1 mm steps.
    std::vector<glm::dvec3> eyes;
    for (double s = 10.0; s <= 241.0 + 1e-9; s += 1.0)
        eyes.push_back(geo.origin + pipeAxisPoint(s, geo.zc));
    ph.path = pathAlong(eyes, {0.0, 0.0, 1.0}, 20.0);

    for (std::size_t n = 0; n < geo.objects.size(); ++n) {
        const auto& s = geo.objects[n];
        ph.objects.push_back({kPipeObjects[n].block ? "block" : "polyp", geo.origin + s.center,
                              s.boundingRadius(), false});
    }
    std::ostringstream d;
    d << "pipe phantom (paper sec. 6): " << nx << "x" << ny << "x" << nz << " voxels, cubic "
      << fmt(sp, 3)
      << " mm; plastic pipe (+250 HU) of inner radius 20 mm, wall 3 mm, its axis a quarter circle "
         "of radius "
      << fmt(kPipeBend) << " mm in the plane z = " << fmt(geo.origin.z + geo.zc) << " mm (world); "
      << geo.objects.size() << " rubber objects (+100 HU) on the inner wall; air -1000 HU; noise "
      << (options.noise ? "sigma 12 HU" : "off") << "; seed " << options.seed << "; flight of "
      << ph.path.frames.size() << " frames along the axis, 1 mm apart";
    ph.description = d.str();
    return ph;
}

// ---- Colon -----------------------------------------------------------------------------------

namespace {

constexpr double kWallHu = 40.0, kPolypHu = 45.0, kFatHu = -100.0, kSoftHu = 40.0, kMuscleHu = 50.0;
constexpr double kFluidHu = 550.0;
constexpr double kColonWall = 2.5;     // mm
constexpr double kSleeve = 4.0;        // pericolic fat around the wall (mm)
constexpr double kMinClearance = 8.0;  // centre line to lumen boundary (mm), for every feature
constexpr double kSampleStep = 1.0;    // arc length between centre-line samples (mm)
constexpr double kFoldHalfWidth = 3.5; // mm along the colon
constexpr double kColonNoise = 20.0;

const glm::dvec3 kColonOrigin(-150.0, -125.0, -520.0);
const glm::dvec3 kColonExtent(300.0, 250.0, 350.0);
const glm::dvec3 kBodyCentre(0.0, 0.0, -345.0); // world; the control points are relative to it

// Centre line control points (x, y, z relative to the body centre; radius), rectum to caecum.
// x: patient's left, y: posterior, z: superior (LPS).
constexpr std::array<std::array<double, 4>, 20> kColonControl{{
    {0, 34, -146, 17},   // rectum (anal end)
    {0, 36, -120, 19},   //
    {2, 30, -92, 18},    // upper rectum
    {12, 10, -72, 15},   // rectosigmoid
    {20, -22, -66, 14},  // sigmoid, turning anterior
    {45, -32, -84, 14},  // sigmoid loop
    {70, -12, -90, 14},  //
    {82, 18, -66, 15},   // sigmoid-descending junction (posterior)
    {82, 26, -10, 15},   // descending colon
    {80, 24, 50, 16},    //
    {72, 4, 104, 18},    // splenic flexure
    {50, -34, 118, 20},  //
    {20, -55, 90, 21},   // transverse colon, anterior and sagging
    {-20, -58, 80, 22},  //
    {-50, -40, 104, 22}, //
    {-72, -5, 110, 22},  // hepatic flexure
    {-80, 18, 60, 23},   // ascending colon
    {-80, 22, 0, 24},    //
    {-75, 16, -50, 25},  // caecum
    {-70, 10, -76, 25},  // caecal pole
}};

struct TubeSample {
    glm::dvec3 c;       // world
    glm::dvec3 t, n, b; // tangent and a rotation-minimising normal frame
    double s;           // arc length (mm)
    double r;           // lumen radius (mm)
};

// Uniform cubic B-spline through the control points (ends reflected so that the curve starts
// and ends at the first and last point), resampled every `step` mm of arc length.
std::vector<TubeSample> colonCentreLine(double step) {
    const std::size_t m = kColonControl.size();
    std::vector<glm::dvec4> q(m + 2);
    for (std::size_t i = 0; i < m; ++i) {
        const auto& c = kColonControl[i];
        q[i + 1] =
            glm::dvec4(c[0] + kBodyCentre.x, c[1] + kBodyCentre.y, c[2] + kBodyCentre.z, c[3]);
    }
    q[0] = 2.0 * q[1] - q[2];
    q[m + 1] = 2.0 * q[m] - q[m - 1];
    std::vector<glm::dvec4> dense;
    constexpr int kSub = 400;
    for (std::size_t seg = 0; seg + 1 < m; ++seg)
        for (int u = 0; u <= kSub; ++u) {
            if (u == kSub && seg + 2 < m) continue;
            const double t = static_cast<double>(u) / kSub, t2 = t * t, t3 = t2 * t;
            const double b0 = (1 - t) * (1 - t) * (1 - t) / 6.0, b1 = (3 * t3 - 6 * t2 + 4) / 6.0,
                         b2 = (-3 * t3 + 3 * t2 + 3 * t + 1) / 6.0, b3 = t3 / 6.0;
            dense.push_back(b0 * q[seg] + b1 * q[seg + 1] + b2 * q[seg + 2] + b3 * q[seg + 3]);
        }
    std::vector<double> len(dense.size(), 0.0);
    for (std::size_t i = 1; i < dense.size(); ++i)
        len[i] = len[i - 1] + glm::length(glm::dvec3(dense[i]) - glm::dvec3(dense[i - 1]));
    std::vector<TubeSample> out;
    std::size_t j = 0;
    for (double s = 0.0; s <= len.back() + 1e-9; s += step) {
        while (j + 2 < len.size() && len[j + 1] < s)
            ++j;
        const double f = std::clamp((s - len[j]) / (len[j + 1] - len[j]), 0.0, 1.0);
        const glm::dvec4 v = dense[j] + f * (dense[j + 1] - dense[j]);
        TubeSample ts;
        ts.c = glm::dvec3(v);
        ts.r = v.w;
        ts.s = s;
        out.push_back(ts);
    }
    const std::size_t n = out.size();
    for (std::size_t i = 0; i < n; ++i)
        out[i].t = glm::normalize(out[i + 1 == n ? n - 1 : i + 1].c - out[i == 0 ? 0 : i - 1].c);
    // Rotation-minimising frame, starting with n = anterior (-y).
    glm::dvec3 nn = glm::dvec3(0, -1, 0) - glm::dot(glm::dvec3(0, -1, 0), out[0].t) * out[0].t;
    nn = glm::normalize(nn);
    for (std::size_t i = 0; i < n; ++i) {
        if (i > 0) {
            const glm::dvec3 v1 = out[i].c - out[i - 1].c;
            const double c1 = glm::dot(v1, v1);
            const glm::dvec3 rL = nn - (2.0 / c1) * glm::dot(v1, nn) * v1;
            const glm::dvec3 tL = out[i - 1].t - (2.0 / c1) * glm::dot(v1, out[i - 1].t) * v1;
            const glm::dvec3 v2 = out[i].t - tL;
            const double c2 = glm::dot(v2, v2);
            nn = c2 > 1e-300 ? rL - (2.0 / c2) * glm::dot(v2, rL) * v2 : rL;
            nn = glm::normalize(nn - glm::dot(nn, out[i].t) * out[i].t);
        }
        out[i].n = nn;
        out[i].b = glm::cross(out[i].t, nn);
    }
    return out;
}

// The design must not let two stretches of the colon touch, nor the colon leave the volume or
// the body; the control points are constants, so a violation is a programming error.
void checkColonLayout(const std::vector<TubeSample>& cs) {
    for (std::size_t a = 0; a < cs.size(); a += 2)
        for (std::size_t b = a + 1; b < cs.size(); b += 2) {
            const double ra = cs[a].r + kColonWall, rb = cs[b].r + kColonWall;
            if (cs[b].s - cs[a].s < 2.5 * (ra + rb)) continue; // neighbours along the colon
            if (glm::length(cs[a].c - cs[b].c) < ra + rb + 4.0)
                throw std::logic_error("colon phantom: colon stretches at s = " + fmt(cs[a].s) +
                                       " and " + fmt(cs[b].s) + " mm touch");
        }
    const glm::dvec3 lo = kColonOrigin, hi = kColonOrigin + kColonExtent;
    for (const auto& c : cs) {
        const double r = c.r + kColonWall + 2.0;
        if (glm::any(glm::lessThan(c.c - r, lo)) || glm::any(glm::greaterThan(c.c + r, hi)))
            throw std::logic_error("colon phantom: the colon leaves the volume at s = " + fmt(c.s) +
                                   " mm");
    }
}

struct Fold {
    double s, height, phase;
};
struct Pool {
    std::size_t i0, i1; // sample range of the pool
    double level;       // the fluid surface along gravity: fluid where down * y > level
};
struct Polyp {
    Shape shape;
    double s;
};

struct ColonGeometry {
    std::vector<TubeSample> line;
    std::vector<Fold> folds; // sorted by s
    std::vector<Polyp> polyps;
    std::vector<Pool> pools;
    double down = 1.0; // world y's sign along gravity: +1 supine, -1 prone
};

// Height of the fold ring at (s, phi) and its derivatives along s and phi.
struct FoldValue {
    double h = 0.0, hs = 0.0, hphi = 0.0;
};
FoldValue foldAt(const std::vector<Fold>& folds, double s, double phi) {
    FoldValue v;
    // Folds are > 2 half-widths apart: only the nearest one can reach s.
    const auto it = std::lower_bound(folds.begin(), folds.end(), s,
                                     [](const Fold& f, double x) { return f.s < x; });
    for (auto f = (it == folds.begin() ? it : it - 1); f != folds.end() && f <= it; ++f) {
        const double u = (s - f->s) / kFoldHalfWidth;
        if (std::abs(u) >= 1.0) continue;
        const double g = (1 - u * u) * (1 - u * u), gs = -4.0 * u * (1 - u * u) / kFoldHalfWidth;
        const double ang = 0.6 + 0.4 * std::cos(3.0 * (phi - f->phase));
        const double angPhi = -1.2 * std::sin(3.0 * (phi - f->phase));
        v.h += f->height * g * ang;
        v.hs += f->height * gs * ang;
        v.hphi += f->height * g * angPhi;
    }
    return v;
}

ColonGeometry colonGeometry(const ColonPhantomOptions& o) {
    ColonGeometry g;
    g.line = colonCentreLine(kSampleStep);
    checkColonLayout(g.line);
    const double length = g.line.back().s;
    auto radiusAt = [&](double s) {
        const auto i = static_cast<std::size_t>(
            std::clamp(std::lround(s / kSampleStep), 0L, static_cast<long>(g.line.size() - 1)));
        return g.line[i].r;
    };
    auto sampleAt = [&](double s) -> const TubeSample& {
        return g.line[static_cast<std::size_t>(
            std::clamp(std::lround(s / kSampleStep), 0L, static_cast<long>(g.line.size() - 1)))];
    };

    // Haustral folds.
    Rng fr(streamSeed(o.seed, kFoldStream, 0));
    for (double s = 45.0 + fr.uniform(0.0, 6.0); s < length - 25.0; s += fr.uniform(18.0, 26.0)) {
        const double r = radiusAt(s);
        const double h = std::min(r * fr.uniform(0.22, 0.35), r - kMinClearance);
        g.folds.push_back({s, h, fr.uniform(0.0, 2.0 * kPi / 3.0)});
    }

    // Polyps between the folds.
    Rng pr(streamSeed(o.seed, kPolypStream, 0));
    const double diameters[] = {3, 4, 5, 6, 7, 8, 9, 10};
    for (int n = 0; n < 8; ++n) {
        const double rad = diameters[n] / 2.0, elong = (n % 3 == 1) ? 1.35 : 1.0;
        for (int attempt = 0; attempt < 1000; ++attempt) {
            const double s = pr.uniform(50.0, length - 40.0), phi = pr.uniform(0.0, 2.0 * kPi);
            const double prot = rad * pr.uniform(1.0, 1.6);
            const double r = radiusAt(s);
            bool ok = prot <= r - kMinClearance;
            for (const auto& f : g.folds)
                if (std::abs(f.s - s) < kFoldHalfWidth + elong * rad + 1.0) ok = false;
            for (const auto& p : g.polyps)
                if (std::abs(p.s - s) < 15.0) ok = false;
            if (!ok) continue;
            const TubeSample& ts = sampleAt(s);
            const glm::dvec3 d = std::cos(phi) * ts.n + std::sin(phi) * ts.b;
            Polyp p;
            p.s = s;
            p.shape.kind = Shape::Kind::Ellipsoid;
            p.shape.half = {elong * rad, rad, rad};
            p.shape.axes = frameFrom(ts.t, -d);
            p.shape.center = ts.c + (r - prot + rad) * d;
            g.polyps.push_back(p);
            break;
        }
    }

    // Tagged-fluid pools at the lowest stretches: posterior-most for a supine patient (gravity
    // +y), anterior-most for a prone one (gravity -y). Depths below are along gravity: y' =
    // down * y, fluid where y' > level.
    if (o.taggedFluid) {
        const double down = o.prone ? -1.0 : 1.0;
        g.down = down;
        const std::size_t n = g.line.size();
        std::vector<double> bottom(n);
        for (std::size_t i = 0; i < n; ++i)
            bottom[i] = down * g.line[i].c.y + g.line[i].r;
        const auto window = static_cast<std::size_t>(40.0 / kSampleStep);
        for (std::size_t i = 10; i + 10 < n; ++i) {
            bool isMax = true;
            for (std::size_t j = (i > window ? i - window : 0); j < std::min(n, i + window + 1);
                 ++j)
                if (bottom[j] > bottom[i] || (bottom[j] == bottom[i] && j < i)) isMax = false;
            if (!isMax) continue;
            bool inPool = false;
            for (const auto& p : g.pools)
                if (i >= p.i0 && i <= p.i1) inPool = true;
            if (inPool) continue;
            // Deepest pool (up to 30% of the diameter) that keeps the centre line kMinClearance
            // above the surface along its whole extent.
            for (double depth = 0.6 * g.line[i].r; depth >= 2.0; depth -= 0.5) {
                const double level = bottom[i] - depth;
                std::size_t a = i, b = i;
                while (a > 0 && bottom[a - 1] > level)
                    --a;
                while (b + 1 < n && bottom[b + 1] > level)
                    ++b;
                bool ok = a > 0 && b + 1 < n;
                for (std::size_t j = a; j <= b && ok; ++j)
                    if (level - down * g.line[j].c.y < kMinClearance) ok = false;
                if (ok) {
                    g.pools.push_back({a, b, level});
                    break;
                }
            }
        }
    }
    return g;
}

// The body outside the colon, painted from the outside in. The per-slice part (the body's
// lateral semi-axis varies with z) is computed once per slice.
class Body {
  public:
    explicit Body(double zWorld, double w) : w_(w), qz_(zWorld - kBodyCentre.z) {
        ax_ = 138.0 + 4.0 * std::sin(2.0 * kPi * qz_ / 350.0);
    }
    [[nodiscard]] double hu(double xWorld, double yWorld) const {
        const double qx = xWorld - kBodyCentre.x, qy = yWorld - kBodyCentre.y;
        // Elliptic cylinder: depth below the skin by the lower-bound ellipse distance.
        const double ex = qx / ax_, ey = (qy - 10.0) / kBy;
        const double sdBody = (std::sqrt(ex * ex + ey * ey) - 1.0) * kBy;
        if (sdBody > w_) return kAirHu;
        double hu = kFatHu; // the abdominal cavity
        if (sdBody > -28.0 - w_) {
            hu = paint(kAirHu, kSoftHu, occupancy(sdBody, w_));
            hu = paint(hu, kFatHu, occupancy(sdBody + 2.0, w_));
            hu = paint(hu, kMuscleHu, occupancy(sdBody + 18.0, w_));
            hu = paint(hu, kFatHu, occupancy(sdBody + 28.0, w_));
        }
        // Psoas muscles beside the spine, the vertebral column (cancellous bone in a cortex).
        if (qy > 64.0 - 12.0 - w_ && qy < 64.0 + 12.0 + w_ && std::abs(qx) < 40.0 + 15.0 + w_)
            hu = paint(hu, kMuscleHu,
                       occupancy(std::min(ellipse(qx, qy, -40, 64, 15, 12),
                                          ellipse(qx, qy, 40, 64, 15, 12)),
                                 w_));
        if (qy > 86.0 - 15.0 - w_ && std::abs(qx) < 17.0 + w_) {
            const double sdSpine = ellipse(qx, qy, 0, 86, 17, 15);
            hu = paint(hu, 700.0, occupancy(sdSpine, w_));
            hu = paint(hu, 250.0, occupancy(sdSpine + 2.0, w_));
        }
        // Soft-tissue organs: small-bowel mass, liver, spleen, bladder.
        for (const auto& o : kOrgans) {
            const glm::dvec3 d = glm::dvec3(qx, qy, qz_) - o.c;
            if (std::abs(d.x) > o.a.x + w_ || std::abs(d.y) > o.a.y + w_ ||
                std::abs(d.z) > o.a.z + w_)
                continue;
            hu = paint(
                hu, o.hu,
                occupancy((glm::length(d / o.a) - 1.0) * std::min({o.a.x, o.a.y, o.a.z}), w_));
        }
        return hu;
    }

  private:
    static double ellipse(double qx, double qy, double cx, double cy, double a, double b) {
        const double u = (qx - cx) / a, v = (qy - cy) / b;
        return (std::sqrt(u * u + v * v) - 1.0) * std::min(a, b);
    }
    struct Organ {
        glm::dvec3 c, a;
        double hu;
    };
    static constexpr double kBy = 105.0;
    inline static const Organ kOrgans[] = {
        {{0, -5, 15}, {40, 28, 55}, 35.0},     // small-bowel mass
        {{-60, -10, 190}, {60, 55, 42}, 60.0}, // liver
        {{78, 30, 180}, {28, 24, 32}, 50.0},   // spleen
        {{0, -25, -150}, {35, 25, 22}, 10.0},  // bladder
    };
    double w_, qz_, ax_;
};

} // namespace

Phantom makeColonPhantom(const ColonPhantomOptions& o) {
    checkScale(o.scale, 0.3, 2.0, "colon");
    const glm::dvec3 spacing =
        scaledSpacing(o.anisotropic ? glm::dvec3(0.7, 0.7, 1.0) : glm::dvec3(1.0), o.scale);
    const auto dims = dimsFor(kColonExtent, spacing);
    const ColonGeometry geo = colonGeometry(o);
    Phantom ph;
    ph.volume = Volume(Grid::uniform(dims, spacing, kColonOrigin));
    ph.lumen = Mask(ph.volume.grid(), 0);
    const double w = std::max({spacing.x, spacing.y, spacing.z});
    // Voxels whose nearest sphere surface is within `band` get the colon's layers.
    const double band = kColonWall + kSleeve + w + 0.5;
    const int nx = dims[0], ny = dims[1], nz = dims[2];
    const auto& line = geo.line;

#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < nz; ++k) {
        Rng rng(streamSeed(o.seed, kNoiseStream, static_cast<std::uint64_t>(k)));
        const double z = kColonOrigin.z + k * spacing.z;
        // Splat the union of spheres into this slice: best[] = min over samples of |p - c| - r.
        std::vector<float> best(static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny),
                                std::numeric_limits<float>::infinity());
        std::vector<int> arg(best.size(), -1);
        for (std::size_t si = 0; si < line.size(); ++si) {
            const TubeSample& ts = line[si];
            const double dz = z - ts.c.z, reach = ts.r + band;
            if (std::abs(dz) >= reach) continue;
            const double rd = std::sqrt(reach * reach - dz * dz);
            const int j0 = std::max(
                0, static_cast<int>(std::ceil((ts.c.y - rd - kColonOrigin.y) / spacing.y)));
            const int j1 = std::min(
                ny - 1, static_cast<int>(std::floor((ts.c.y + rd - kColonOrigin.y) / spacing.y)));
            for (int j = j0; j <= j1; ++j) {
                const double dy = kColonOrigin.y + j * spacing.y - ts.c.y;
                if (dy * dy >= rd * rd) continue;
                const double chord = std::sqrt(rd * rd - dy * dy);
                const int i0 = std::max(
                    0, static_cast<int>(std::ceil((ts.c.x - chord - kColonOrigin.x) / spacing.x)));
                const int i1 = std::min(
                    nx - 1,
                    static_cast<int>(std::floor((ts.c.x + chord - kColonOrigin.x) / spacing.x)));
                for (int i = i0; i <= i1; ++i) {
                    const double dx = kColonOrigin.x + i * spacing.x - ts.c.x;
                    const double d = std::sqrt(dx * dx + dy * dy + dz * dz) - ts.r;
                    const std::size_t idx =
                        static_cast<std::size_t>(i) +
                        static_cast<std::size_t>(nx) * static_cast<std::size_t>(j);
                    if (d < band && d < best[idx]) {
                        best[idx] = static_cast<float>(d);
                        arg[idx] = static_cast<int>(si);
                    }
                }
            }
        }
        const Body body(z, w);
        for (int j = 0; j < ny; ++j) {
            for (int i = 0; i < nx; ++i) {
                const glm::dvec3 p = kColonOrigin + glm::dvec3(i, j, k) * spacing;
                double hu = body.hu(p.x, p.y);
                bool lumen = false;
                const int a = arg[static_cast<std::size_t>(i) +
                                  static_cast<std::size_t>(nx) * static_cast<std::size_t>(j)];
                if (a >= 0) {
                    const TubeSample& ts = line[static_cast<std::size_t>(a)];
                    const glm::dvec3 d = p - ts.c;
                    const double rho = glm::length(d);
                    const double sdOuter = rho - ts.r - kColonWall;
                    hu = paint(hu, kFatHu, occupancy(sdOuter - kSleeve, w));
                    hu = paint(hu, kWallHu, occupancy(sdOuter, w));
                    // Folds: the inner surface is rho = r - h(s, phi); dividing by the gradient
                    // norm of that implicit function gives a first-order distance.
                    const double s =
                        ts.s + std::clamp(glm::dot(d, ts.t), -0.5 * kSampleStep, 0.5 * kSampleStep);
                    const double phi = std::atan2(glm::dot(d, ts.b), glm::dot(d, ts.n));
                    const FoldValue f = foldAt(geo.folds, s, phi);
                    const double hphi = f.hphi / std::max(rho, 1.0);
                    const double sdInner =
                        (rho - (ts.r - f.h)) / std::sqrt(1.0 + f.hs * f.hs + hphi * hphi);
                    double sdPolyps = std::numeric_limits<double>::infinity();
                    for (const auto& po : geo.polyps) {
                        if (glm::length(p - po.shape.center) > po.shape.boundingRadius() + w)
                            continue;
                        const double sd = po.shape.sd(p);
                        sdPolyps = std::min(sdPolyps, sd);
                        hu = paint(hu, kPolypHu, occupancy(std::max(sd, sdOuter), w));
                    }
                    // The lumen (inside the folded wall, outside the polyps) is painted last, with
                    // the occupancy of its own distance: a voxel whose centre is in the lumen is
                    // always more than half air (or fluid).
                    const double sdLumen = std::max(sdInner, -sdPolyps);
                    const double aLumen = occupancy(sdLumen, w);
                    if (aLumen > 0.0) {
                        double content = kAirHu;
                        for (const auto& pool : geo.pools)
                            if (static_cast<std::size_t>(a) >= pool.i0 &&
                                static_cast<std::size_t>(a) <= pool.i1)
                                content = paint(kAirHu, kFluidHu, occupancy(pool.level - geo.down * p.y, w));
                        hu = paint(hu, content, aLumen);
                    }
                    lumen = sdLumen < 0.0;
                }
                if (o.noise) hu += kColonNoise * rng.normal();
                const std::size_t idx = ph.volume.index(i, j, k);
                ph.volume.values()[idx] = toHu(hu);
                ph.lumen.values()[idx] = lumen ? 1 : 0;
            }
        }
    }

    // Flight from the rectum to the caecum: centre-line samples every 2.5 mm (292 frames), 15 mm
    // from the ends.
    std::vector<glm::dvec3> eyes;
    const double length = line.back().s;
    for (double s = 15.0; s <= length - 15.0; s += 2.5) {
        const auto i = std::min(static_cast<std::size_t>(s / kSampleStep), line.size() - 2);
        const double f = s / kSampleStep - static_cast<double>(i);
        eyes.push_back(line[i].c + f * (line[i + 1].c - line[i].c));
    }
    ph.path = pathAlong(eyes, {0.0, -1.0, 0.0}, 20.0);

    for (const auto& p : geo.polyps)
        ph.objects.push_back({"polyp", p.shape.center, p.shape.boundingRadius(), false});
    double rmin = 1e9, rmax = 0;
    for (const auto& t : line) {
        rmin = std::min(rmin, t.r);
        rmax = std::max(rmax, t.r);
    }
    std::ostringstream ds;
    ds << "colon phantom: " << nx << "x" << ny << "x" << nz << " voxels, spacing "
       << fmt(spacing.x, 3) << " x " << fmt(spacing.y, 3) << " x " << fmt(spacing.z, 3)
       << " mm, origin (-150, -125, -520); colon centre line " << fmt(length)
       << " mm (rectum to caecum), lumen radius " << fmt(rmin) << "-" << fmt(rmax)
       << " mm, wall 2.5 mm (+40 HU), " << geo.folds.size() << " haustral folds, "
       << geo.polyps.size() << " polyps (3-10 mm); body of fat and soft tissue, air outside; "
       << (o.taggedFluid
               ? std::to_string(geo.pools.size()) + " tagged-fluid pools (+550 HU; " +
                     (o.prone ? "prone: anterior, gravity -y)" : "supine: posterior, gravity +y)")
               : std::string("no tagged fluid"))
       << "; noise " << (o.noise ? "sigma 20 HU" : "off") << "; seed " << o.seed << "; flight of "
       << ph.path.frames.size() << " frames along the centre line, 2.5 mm apart";
    ph.description = ds.str();
    ph.patientPosition = o.prone ? "HFP" : "HFS";
    return ph;
}

// ---- Floating objects ------------------------------------------------------------------------

namespace {

constexpr double kFloatInner = 34.0, kFloatWall = 4.0;
constexpr double kFloatZ0 = 12.0, kFloatZ1 = 188.0; // lumen z range (local mm)
constexpr double kFloatNoise = 10.0;
const glm::dvec3 kFloatOrigin(-50.0, -50.0, -100.0);
constexpr double kFloatAxisX = 50.0, kFloatAxisY = 50.0;

// Floating objects: distance from the axis, angle around it (from +x towards +y), z (local),
// shape and half sizes (radial, around, along z), rounding.
struct FloatSpec {
    double rho, psiDeg, z;
    bool block;
    double hr, hp, hz, round;
};
constexpr FloatSpec kFloatingObjects[] = {
    {18.0, 90.0, 50.0, false, 6.0, 6.0, 6.0, 0.0},
    {18.0, 200.0, 65.0, true, 5.0, 5.0, 7.0, 1.5},
    {20.0, 320.0, 90.0, false, 5.0, 5.0, 5.0, 0.0},
    {17.0, 30.0, 115.0, true, 4.0, 7.0, 5.0, 1.5},
    {19.0, 160.0, 140.0, false, 7.0, 7.0, 7.0, 0.0},
    {14.0, 260.0, 160.0, false, 4.0, 4.0, 4.0, 0.0},
};

} // namespace

Phantom makeFloatingObjectsPhantom(std::uint64_t seed) {
    const double sp = 1.0, w = sp;
    const auto dims = dimsFor({100.0, 100.0, 200.0}, glm::dvec3(sp));
    Phantom ph;
    ph.volume = Volume(Grid::uniform(dims, glm::dvec3(sp), kFloatOrigin));
    ph.lumen = Mask(ph.volume.grid(), 0);
    std::vector<Shape> shapes;
    for (const auto& f : kFloatingObjects) {
        const double psi = f.psiDeg * kPi / 180.0;
        const glm::dvec3 radial(std::cos(psi), std::sin(psi), 0.0);
        Shape s;
        s.kind = f.block ? Shape::Kind::RoundedBox : Shape::Kind::Ellipsoid;
        s.center = glm::dvec3(kFloatAxisX, kFloatAxisY, f.z) + f.rho * radial;
        s.axes = glm::dmat3(radial, glm::dvec3(-radial.y, radial.x, 0.0), glm::dvec3(0, 0, 1));
        s.half = {f.hr, f.hp, f.hz};
        s.round = f.round;
        shapes.push_back(s);
        ph.objects.push_back(
            {f.block ? "block" : "sphere", kFloatOrigin + s.center, s.boundingRadius(), true});
    }
    const int nx = dims[0], ny = dims[1], nz = dims[2];
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < nz; ++k) {
        Rng rng(streamSeed(seed, kNoiseStream, static_cast<std::uint64_t>(k)));
        const double z = k * sp;
        // Lumen: a finite cylinder; the tube: the lumen grown by the wall thickness.
        const double sdZ = std::max(kFloatZ0 - z, z - kFloatZ1);
        for (int j = 0; j < ny; ++j)
            for (int i = 0; i < nx; ++i) {
                const glm::dvec3 p(i * sp, j * sp, z);
                const double r = std::hypot(p.x - kFloatAxisX, p.y - kFloatAxisY);
                const double sdLumen = std::max(r - kFloatInner, sdZ);
                const double sdTube = std::max(r - kFloatInner - kFloatWall, sdZ - kFloatWall);
                double hu = paint(kAirHu, kPlasticHu, occupancy(std::max(sdTube, -sdLumen), w));
                double sdObjects = std::numeric_limits<double>::infinity();
                for (const auto& s : shapes) {
                    if (glm::length(p - s.center) > s.boundingRadius() + w) continue;
                    const double sd = s.sd(p);
                    sdObjects = std::min(sdObjects, sd);
                    hu = paint(hu, kRubberHu, occupancy(sd, w));
                }
                hu += kFloatNoise * rng.normal();
                const std::size_t idx = ph.volume.index(i, j, k);
                ph.volume.values()[idx] = toHu(hu);
                ph.lumen.values()[idx] = (sdLumen < 0.0 && sdObjects > 0.0) ? 1 : 0;
            }
    }
    // Step backward along the axis while looking forward (+z).
    double t = 0.0;
    for (double z = 178.0; z >= 22.0 - 1e-9; z -= 1.5) {
        PathFrame f;
        f.t = t;
        f.pose.eye = kFloatOrigin + glm::dvec3(kFloatAxisX, kFloatAxisY, z);
        f.pose.forward = {0.0, 0.0, 1.0};
        f.pose.up = {0.0, -1.0, 0.0};
        ph.path.frames.push_back(f);
        t += 1.5 / 20.0;
    }
    ph.path.fovDeg = 90.0;
    std::ostringstream d;
    d << "floating-objects phantom: " << nx << "x" << ny << "x" << nz
      << " voxels, cubic 1 mm, origin (-50, -50, -100); straight plastic tube (+250 HU) along z, "
         "inner radius 34 mm, "
         "wall 4 mm, closed ends, lumen z = -88..88 mm (world); "
      << shapes.size()
      << " floating rubber objects (+100 HU) 8-30 mm off the axis; noise sigma 10 HU; seed " << seed
      << "; flight of " << ph.path.frames.size()
      << " frames stepping back along -z while looking along +z, 1.5 mm apart";
    ph.description = d.str();
    return ph;
}

} // namespace vcnav
