#pragma once
// Generated scenes for the renderer tests: random blobby volumes on all three grid kinds,
// random transfer functions and cameras.
#include "vcnav/engine/renderer.hpp"

#include <algorithm>
#include <cmath>
#include <memory>
#include <random>

namespace vcnav::test {

enum class Kind { Cubic, Regular, Rectilinear };

struct TestScene {
    std::unique_ptr<Volume> volume;
    std::unique_ptr<FloatField> distance;
    TransferFunction tf;
    [[nodiscard]] Scene scene() const { return Scene{volume.get(), distance.get(), tf}; }
};

inline glm::dmat3 randomRotation(std::mt19937& rng) {
    std::normal_distribution<double> n(0.0, 1.0);
    glm::dvec3 a{n(rng), n(rng), n(rng)}, b{n(rng), n(rng), n(rng)};
    a = glm::normalize(a);
    b = glm::normalize(b - glm::dot(a, b) * a);
    return glm::dmat3(a, b, glm::cross(a, b));
}

inline Grid randomGrid(std::mt19937& rng, Kind kind, std::array<int, 3> dims, bool rotate) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const glm::dvec3 origin{-500.0 + 40.0 * u(rng), -500.0 + 40.0 * u(rng), -200.0 * u(rng)};
    const glm::dmat3 dir = rotate ? randomRotation(rng) : glm::dmat3(1.0);
    if (kind == Kind::Cubic) return Grid::uniform(dims, glm::dvec3(0.5 + 1.5 * u(rng)), origin, dir);
    if (kind == Kind::Regular) {
        // Anisotropy up to 1:5.
        const double s = 0.4 + 0.6 * u(rng);
        glm::dvec3 sp{s, s * (1.0 + 4.0 * u(rng)), s * (1.0 + 4.0 * u(rng))};
        return Grid::uniform(dims, sp, origin, dir);
    }
    std::array<std::vector<double>, 3> c;
    for (int a = 0; a < 3; ++a) {
        double x = 0.0;
        for (int i = 0; i < dims[static_cast<std::size_t>(a)]; ++i) {
            c[static_cast<std::size_t>(a)].push_back(x);
            x += 0.5 + 4.5 * u(rng); // gaps 0.5 .. 5 mm
        }
    }
    return Grid::rectilinear(c, origin, dir);
}

// Blobs of tissue in air with a partial-volume edge and noise.
inline std::unique_ptr<Volume> randomVolume(std::mt19937& rng, const Grid& g) {
    auto v = std::make_unique<Volume>(g, std::int16_t{-1000});
    std::uniform_real_distribution<double> u(0.0, 1.0);
    const glm::dvec3 ext = g.extent();
    const int blobs = 1 + static_cast<int>(u(rng) * 5);
    std::vector<std::pair<glm::dvec3, double>> b;
    for (int q = 0; q < blobs; ++q) {
        glm::dvec3 c{u(rng) * ext.x, u(rng) * ext.y, u(rng) * ext.z};
        const double r = (0.08 + 0.25 * u(rng)) * std::max({ext.x, ext.y, ext.z});
        b.emplace_back(c, r);
    }
    const auto& d = g.dims();
    for (int k = 0; k < d[2]; ++k)
        for (int j = 0; j < d[1]; ++j)
            for (int i = 0; i < d[0]; ++i) {
                const glm::dvec3 p(g.coord(0, i), g.coord(1, j), g.coord(2, k));
                double hu = -1000.0;
                for (const auto& [c, r] : b) {
                    const double e = std::clamp((r - glm::length(p - c)) / 2.0, 0.0, 1.0);
                    hu = std::max(hu, -1000.0 + 1100.0 * e);
                }
                hu += 30.0 * (u(rng) - 0.5);
                v->at(i, j, k) = static_cast<std::int16_t>(std::lround(hu));
            }
    return v;
}

inline TransferFunction randomTf(std::mt19937& rng) {
    std::uniform_real_distribution<double> u(0.0, 1.0);
    TransferFunction tf;
    tf.opacityUnitMm = 0.5 + u(rng);
    const double a = -900.0 + 850.0 * u(rng) + 0.37; // a non-integer breakpoint on purpose
    const double w = 1.0 + 300.0 * u(rng);
    if (u(rng) < 0.3) { // a band: transparent again above it
        tf.opacity = {{-1024, 0.0}, {a, 0.0}, {a + w, 0.2 + 0.8 * u(rng)}, {a + 2 * w, 0.0}, {3071, 0.0}};
    } else {
        const double top = 0.05 + 0.95 * u(rng);
        tf.opacity = {{-1024, 0.0}, {a, 0.0}, {a + w, top}, {3071, top}};
    }
    tf.color = {{-1024, {u(rng), u(rng), u(rng)}}, {a + w, {u(rng), u(rng), u(rng)}}, {3071, {u(rng), u(rng), u(rng)}}};
    return tf;
}

inline TestScene makeScene(std::unique_ptr<Volume> v, TransferFunction tf) {
    TestScene s;
    s.volume = std::move(v);
    s.tf = std::move(tf);
    s.distance = std::make_unique<FloatField>(computeRenderDistance(*s.volume, s.tf));
    return s;
}

// A random volume on g, then a transfer function from makeTf(rng), drawn in that order. (The
// order of a call's arguments is unspecified, and GCC and clang differ: every draw from rng in
// these tests is sequenced, by statements or braced lists, so that both compilers make the same
// scenes; the ThreadSanitizer stage builds the engine's tests with clang.)
template <class MakeTf = TransferFunction (*)(std::mt19937&)>
inline TestScene randomScene(std::mt19937& rng, const Grid& g, MakeTf makeTf = &randomTf) {
    std::unique_ptr<Volume> v = randomVolume(rng, g);
    TransferFunction tf = makeTf(rng);
    return makeScene(std::move(v), std::move(tf));
}

// A wavy tube (the colon's lumen in miniature): air inside, a soft-tissue wall with a
// partial-volume edge, fat outside; haustra-like radius changes; optional floating spheres.
struct TubeSpec {
    std::array<int, 3> dims{48, 48, 96};
    glm::dvec3 spacing{1.0, 1.0, 1.0};
    double radius = 12.0;   // mm
    double wave = 4.0;      // centreline amplitude (mm)
    double period = 80.0;   // mm
    std::vector<std::pair<glm::dvec3, double>> floaters; // local centre, radius (mm)
    std::uint32_t seed = 1;
};
inline glm::dvec3 tubeCentre(const TubeSpec& t, double z) {
    const glm::dvec3 ext = glm::dvec3(t.dims[0] - 1, t.dims[1] - 1, t.dims[2] - 1) * t.spacing;
    const double w = 2.0 * 3.14159265358979 * z / t.period;
    return {0.5 * ext.x + t.wave * std::sin(w), 0.5 * ext.y + 0.5 * t.wave * std::cos(w), z};
}
inline std::unique_ptr<Volume> tubeVolume(const TubeSpec& t) {
    const Grid g = Grid::uniform(t.dims, t.spacing, glm::dvec3(-500.0, -480.0, -300.0));
    auto v = std::make_unique<Volume>(g, std::int16_t{-100});
    std::mt19937 rng(t.seed);
    std::uniform_real_distribution<double> u(-1.0, 1.0);
    for (int k = 0; k < t.dims[2]; ++k)
        for (int j = 0; j < t.dims[1]; ++j)
            for (int i = 0; i < t.dims[0]; ++i) {
                const glm::dvec3 p = glm::dvec3(i, j, k) * t.spacing;
                const glm::dvec3 c = tubeCentre(t, p.z);
                const double rz = t.radius * (1.0 + 0.12 * std::sin(2.0 * 3.14159265358979 * p.z / 17.0));
                const double rho = glm::length(glm::dvec2(p.x - c.x, p.y - c.y)) - rz;
                double hu;
                if (rho < -1.0) hu = -1000.0;
                else if (rho < 1.0) hu = -1000.0 + 1040.0 * (rho + 1.0) / 2.0;
                else if (rho < 4.0) hu = 40.0;
                else hu = -100.0;
                for (const auto& [fc, fr] : t.floaters) {
                    const double e = std::clamp((fr - glm::length(p - fc) + 1.0) / 2.0, 0.0, 1.0);
                    hu = std::max(hu, -1000.0 + 1040.0 * e);
                }
                v->at(i, j, k) = static_cast<std::int16_t>(std::lround(hu + 10.0 * u(rng)));
            }
    return v;
}
// A pose on the tube's centreline at z, looking along +z (the tangent).
inline CameraPose tubePose(const TubeSpec& t, const Grid& g, double z) {
    const glm::dvec3 a = tubeCentre(t, z), b = tubeCentre(t, z + 0.5);
    CameraPose p;
    p.eye = g.localToWorld(a);
    p.forward = g.direction() * (b - a);
    p.up = g.direction() * glm::dvec3(0.0, 1.0, 0.0);
    return p;
}

// World position of a local point.
inline glm::dvec3 worldOf(const Grid& g, glm::dvec3 local) { return g.localToWorld(local); }

} // namespace vcnav::test
