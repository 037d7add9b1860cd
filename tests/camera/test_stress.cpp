// Numerical stability: millions of physics steps with random steering, random frame times
// (including huge ones and garbage), random physics steps, mode switches and random starts (also
// inside the wall), on cubic, anisotropic and rectilinear grids far from the origin. The
// clearance rule is checked at every sub-step by brute force over the wall voxels, and at every
// frame with the engine's EDT; no NaN, bounded energy, unit quaternion.
#include "scenes.hpp"
#include "vcnav/camera/camera.hpp"

#include <cstring>
#include <gtest/gtest.h>
#include <random>

using namespace vcnav;
using namespace vcnav::camera;
using vcnav::test::GridVariant;

namespace {

struct StressScene {
    GridVariant variant;
    Grid grid;
    Mask lumen;
    FloatField edt;
    std::vector<glm::dvec3> curve;
    Path centerline;
};

StressScene makeScene(GridVariant v, double tubeRadius, double turns) {
    StressScene s{v, {}, {}, {}, {}, {}};
    s.grid = test::makeGrid(v, glm::dvec3(0.0), glm::dvec3(50.0, 50.0, 40.0));
    for (const glm::dvec3& p : test::helixCurve(glm::dvec3(25, 25, 8), 15.0, 24.0 / turns, turns, 200))
        s.curve.push_back(test::boxToWorld(v, p));
    s.lumen = test::tubeLumen(s.grid, s.curve, [&](std::size_t i) {
        // The radius varies along the tube, down to barely passable.
        return tubeRadius * (0.75 + 0.25 * std::cos(0.07 * static_cast<double>(i)));
    });
    s.edt = test::wallEdt(s.lumen);
    s.centerline = test::polylinePath(s.curve);
    return s;
}

struct Trace {
    std::vector<glm::dvec3> eye, vel;
    std::vector<glm::dquat> q;
};

struct SessionResult {
    long long steps = 0, substeps = 0, frames = 0;
};

// One random session. Failures are reported through gtest; the trace allows comparing runs.
SessionResult runSession(const StressScene& s, const ClearanceField& field, std::uint64_t seed, int frames,
                         Trace* trace, bool checkExact) {
    std::mt19937_64 rng(seed);
    std::uniform_real_distribution<double> u(0.0, 1.0);
    CameraParams params;
    if (seed % 4 == 3) params.fixedDt = 0.02 + 0.5 * u(rng); // huge physics steps too
    if (seed % 5 == 4) params.maxSpeed = 400.0;
    CameraPose start;
    // Half the sessions start anywhere in the volume (often inside the wall).
    if (seed % 2 == 0) {
        const Grid& g = s.grid;
        start.eye = g.indexToWorld(glm::dvec3{u(rng) * (g.dim(0) - 1), u(rng) * (g.dim(1) - 1), u(rng) * (g.dim(2) - 1)});
    } else {
        start.eye = s.curve[static_cast<std::size_t>(u(rng) * static_cast<double>(s.curve.size() - 1))];
    }
    start.forward = glm::dvec3{u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
    start.up = glm::dvec3{u(rng) - 0.5, u(rng) - 0.5, u(rng) - 0.5};
    FlightCamera cam(field, s.centerline, start, params);
    // The rule is local (DESIGN.md sec. 2): two voxel widths of the cell the eye is in.
    bool substepOk = true;
    glm::dvec3 badAt(0.0);
    if (checkExact)
        cam.onSubstep = [&](const glm::dvec3& p) {
            const double required = field.requiredAt(p);
            if (substepOk && test::exactWallDistanceBelow(s.lumen, p, required + 0.5) < required) {
                substepOk = false;
                badAt = p;
            }
        };
    const double eBound = 0.5 * params.mass * params.maxSpeed * params.maxSpeed +
                          0.5 * params.inertia * params.maxAngularSpeed * params.maxAngularSpeed;
    Controls c;
    SessionResult r;
    for (int f = 0; f < frames; ++f) {
        if (f % 20 == 0) {
            auto in = [&] { return u(rng) < 0.2 ? 0.0 : 2.4 * u(rng) - 1.2; };
            c.thrust = in();
            c.yaw = in();
            c.pitch = in();
            c.lookYaw = u(rng) < 0.7 ? 0.0 : in();
            c.lookPitch = u(rng) < 0.7 ? 0.0 : in();
            c.returnLook = u(rng) < 0.8;
            c.push = u(rng) < 0.5 ? glm::dvec3(0.0) : glm::dvec3{in(), in(), in()} * 2000.0;
            if (u(rng) < 0.02) c.thrust = NAN;
            const double m = u(rng);
            if (m < 0.3) {
                const Direction dir = u(rng) < 0.5 ? Direction::Antegrade : Direction::Retrograde;
                cam.startAutopilot(dir, 5.0 + 150.0 * u(rng));
            } else if (m < 0.5)
                cam.setManual();
            else if (m < 0.52)
                (void)cam.continueInNextSegment();
        }
        double dt = 1.0 / 60.0 * (0.5 + u(rng));
        const double pick = u(rng);
        if (pick < 0.05) dt = 0.2 + 3.0 * u(rng); // long frames
        else if (pick < 0.06) dt = 1e4;           // the machine slept
        else if (pick < 0.07) dt = 1e-9;
        else if (pick < 0.075) dt = -1.0;         // garbage: ignored
        else if (pick < 0.08) dt = NAN;
        cam.update(dt, c);
        ++r.frames;
        const CameraPose p = cam.pose();
        const glm::dquat q = cam.orientation();
        const double qn = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
        const bool finite = std::isfinite(p.eye.x + p.eye.y + p.eye.z + p.forward.x + p.forward.y + p.forward.z +
                                          p.up.x + p.up.y + p.up.z + cam.velocity().x + cam.velocity().y +
                                          cam.velocity().z);
        if (!finite || std::abs(qn - 1.0) > 1e-12 || !(cam.kineticEnergy() <= eBound * (1 + 1e-12))) {
            ADD_FAILURE() << "seed " << seed << " frame " << f << ": finite " << finite << " |q| " << qn
                          << " energy " << cam.kineticEnergy() << " bound " << eBound;
            return r;
        }
        const double edt = sampleTrilinear(s.edt, s.grid.worldToIndex(p.eye));
        const double required = field.requiredAt(p.eye);
        if (!(edt >= required) || !s.grid.containsIndex(s.grid.worldToIndex(p.eye))) {
            ADD_FAILURE() << "seed " << seed << " frame " << f << ": EDT clearance " << edt << " < " << required;
            return r;
        }
        if (!substepOk) {
            ADD_FAILURE() << "seed " << seed << " frame " << f << ": a sub-step came within "
                          << test::exactWallDistanceBelow(s.lumen, badAt, field.requiredAt(badAt)) << " mm of the wall";
            return r;
        }
        if (trace) {
            trace->eye.push_back(cam.eye());
            trace->vel.push_back(cam.velocity());
            trace->q.push_back(q);
        }
    }
    EXPECT_GE(cam.stats().minCertified, field.requiredMin());
    EXPECT_GE(cam.stats().minCertifiedVoxels, 2.0);
    r.steps = cam.stats().steps;
    r.substeps = cam.stats().substeps;
    return r;
}

TEST(Stress, MillionsOfRandomStepsKeepTheRule) {
    long long steps = 0, substeps = 0, frames = 0;
    for (GridVariant v : {GridVariant::Cubic, GridVariant::Anisotropic, GridVariant::Rectilinear}) {
        for (double radius : {3.4, 6.0}) {
            const StressScene s = makeScene(v, radius, radius < 4 ? 0.75 : 1.5);
            const ClearanceField field = ClearanceField::fromLumen(s.lumen);
            for (std::uint64_t seed = 0; seed < 8; ++seed) {
                const SessionResult r = runSession(s, field, seed * 101 + static_cast<std::uint64_t>(v) * 7 +
                                                             static_cast<std::uint64_t>(radius * 10),
                                                   2100, nullptr, true);
                steps += r.steps;
                substeps += r.substeps;
                frames += r.frames;
                if (HasFailure()) return;
            }
        }
    }
    std::printf("stress: %lld frames, %lld physics steps, %lld checked sub-steps\n", frames, steps, substeps);
    EXPECT_GE(steps, 1000000);
}

TEST(Stress, DeterministicForTheSameInputs) {
    const StressScene s = makeScene(GridVariant::Rectilinear, 5.0, 1.0);
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    for (std::uint64_t seed : {1u, 2u, 3u}) {
        Trace a, b, c;
        (void)runSession(s, field, seed, 600, &a, false);
        (void)runSession(s, field, seed, 600, &b, false);
        (void)runSession(s, field, seed + 1000, 600, &c, false);
        ASSERT_EQ(a.eye.size(), b.eye.size());
        ASSERT_FALSE(a.eye.empty());
        EXPECT_EQ(0, std::memcmp(a.eye.data(), b.eye.data(), a.eye.size() * sizeof(glm::dvec3)));
        EXPECT_EQ(0, std::memcmp(a.vel.data(), b.vel.data(), a.vel.size() * sizeof(glm::dvec3)));
        EXPECT_EQ(0, std::memcmp(a.q.data(), b.q.data(), a.q.size() * sizeof(glm::dquat)));
        EXPECT_NE(0, std::memcmp(a.eye.data(), c.eye.data(), std::min(a.eye.size(), c.eye.size()) * sizeof(glm::dvec3)));
    }
}

TEST(Stress, FrameRateDoesNotChangeTheTrajectory) {
    // Same simulated time at 30, 60 and 144 fps: the fixed step gives the same physics steps.
    const StressScene s = makeScene(GridVariant::Cubic, 6.0, 1.0);
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    std::vector<glm::dvec3> ends;
    for (double fps : {30.0, 60.0, 120.0}) {
        FlightCamera cam(field, s.centerline, s.centerline.frames.front().pose);
        cam.startAutopilotFromEnd(Direction::Antegrade, 30.0);
        const long long target = 600; // physics steps = 5 s
        while (cam.stats().steps < target) {
            const double rest = static_cast<double>(target - cam.stats().steps) * cam.params().fixedDt;
            cam.update(std::min(1.0 / fps, rest + 1e-9), {});
        }
        ends.push_back(cam.eye());
    }
    EXPECT_EQ(ends[0], ends[1]);
    EXPECT_EQ(ends[0], ends[2]);
}

} // namespace
