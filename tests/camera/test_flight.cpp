// Autopilot, manual flight, hand-off, orientation and segment handling of the FlightCamera.
#include "scenes.hpp"
#include "vcnav/camera/camera.hpp"
#include "vcnav/engine/errors.hpp"

#include <gtest/gtest.h>

using namespace vcnav;
using namespace vcnav::camera;
using vcnav::test::GridVariant;

namespace {

struct Scene {
    Grid grid;
    Mask lumen;
    FloatField edt;
    std::vector<glm::dvec3> curve; // world
    Path centerline;
};

Scene helixScene(GridVariant v, double tubeRadius = 5.0) {
    Scene s;
    const glm::dvec3 lo(0.0), hi(56.0, 56.0, 48.0);
    s.grid = test::makeGrid(v, lo, hi);
    for (const glm::dvec3& p : test::helixCurve(glm::dvec3(28, 28, 8), 18.0, 24.0, 1.25, 300))
        s.curve.push_back(test::boxToWorld(v, p));
    s.lumen = test::tubeLumen(s.grid, s.curve, [&](std::size_t) { return tubeRadius; });
    s.edt = test::wallEdt(s.lumen);
    s.centerline = test::polylinePath(s.curve);
    return s;
}

// Checks the rule at a frame with the engine's EDT sampled trilinearly (independent of the camera).
void expectFrameClear(const Scene& s, const ClearanceField& f, const CameraPose& p, const char* what) {
    const double d = sampleTrilinear(s.edt, s.grid.worldToIndex(p.eye));
    ASSERT_GE(d, f.requiredAt(p.eye)) << what; // the rule is local (DESIGN.md sec. 2)
}

class Autopilot : public ::testing::TestWithParam<GridVariant> {};

TEST_P(Autopilot, FliesTheHelixBothWaysKeepingTheClearance) {
    const Scene s = helixScene(GetParam());
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    for (Direction dir : {Direction::Antegrade, Direction::Retrograde}) {
        FlightCamera cam(field, s.centerline, s.centerline.frames.front().pose);
        double worstExact = 1e9;
        cam.onSubstep = [&](const glm::dvec3& p) {
            worstExact = std::min(worstExact, test::exactWallDistanceBelow(s.lumen, p, field.required() + 1.0));
        };
        cam.startAutopilotFromEnd(dir, 25.0);
        const glm::dvec3 start = cam.eye();
        glm::dvec3 prevF = cam.pose().forward;
        double maxTurn = 0.0;
        int frames = 0;
        while (cam.autopilotState() == AutopilotState::Flying && frames < 60 * 120) {
            cam.update(1.0 / 60.0, Controls{});
            ++frames;
            expectFrameClear(s, field, cam.pose(), "frame");
            const glm::dvec3 f = cam.pose().forward;
            maxTurn = std::max(maxTurn, std::acos(std::clamp(glm::dot(f, prevF), -1.0, 1.0)));
            prevF = f;
        }
        EXPECT_EQ(cam.autopilotState(), AutopilotState::Arrived) << cam.stop().message;
        const glm::dvec3 target = dir == Direction::Antegrade ? s.curve.back() : s.curve.front();
        EXPECT_LT(glm::length(cam.eye() - target), 6.0) << toString(dir);
        EXPECT_GT(glm::length(cam.eye() - start), 30.0);
        EXPECT_GE(worstExact, field.required());
        EXPECT_GE(cam.stats().minCertified, field.required());
        // No sudden flips: at most maxAngularSpeed * frame time per frame.
        EXPECT_LE(maxTurn, cam.params().maxAngularSpeed / 60.0 + 1e-9);
        // Looks where it goes: at the end of the flight forward is along the track.
        EXPECT_GT(glm::dot(cam.bodyPose().forward, cam.track()->tangentAt(cam.trackPosition()) *
                                                    (dir == Direction::Antegrade ? 1.0 : -1.0)),
                  0.8);
    }
}

INSTANTIATE_TEST_SUITE_P(Grids, Autopilot,
                         ::testing::Values(GridVariant::Cubic, GridVariant::Anisotropic, GridVariant::Rectilinear),
                         [](const auto& pinfo) { return std::string(test::variantName(pinfo.param)); });

// A straight tube along z on a 1 mm cubic grid, radius 6 mm except a narrow middle section.
struct NarrowScene {
    Grid grid = Grid::uniform({25, 25, 90}, glm::dvec3(1.0), glm::dvec3(-12.0, -12.0, -500.0));
    Mask lumen;
    Path centerline;
    double narrowStart = -500.0 + 35.0, narrowEnd = -500.0 + 55.0;
    explicit NarrowScene(double narrowRadius) {
        lumen = Mask(grid, 0);
        for (int k = 3; k < 87; ++k)
            for (int j = 0; j < 25; ++j)
                for (int i = 0; i < 25; ++i) {
                    const glm::dvec3 p = grid.indexToWorld(glm::dvec3(i, j, k));
                    const double r = (p.z >= narrowStart && p.z <= narrowEnd) ? narrowRadius : 6.0;
                    if (p.x * p.x + p.y * p.y <= r * r) lumen.at(i, j, k) = 1;
                }
        std::vector<glm::dvec3> pts;
        for (double z = -500.0 + 10.0; z <= -500.0 + 80.0; z += 2.0) pts.push_back({0.0, 0.0, z});
        centerline = test::polylinePath(pts);
    }
};

TEST(Autopilot, PassesATubeJustWideEnoughWithoutTouching) {
    // Radius 2.2: the nearest wall voxels from the axis are at sqrt(5) = 2.236 mm > 2 mm.
    const NarrowScene s(2.2);
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    FlightCamera cam(field, s.centerline, s.centerline.frames.front().pose);
    double worst = 1e9;
    cam.onSubstep = [&](const glm::dvec3& p) {
        worst = std::min(worst, test::exactWallDistanceBelow(s.lumen, p, 5.0));
    };
    cam.startAutopilotFromEnd(Direction::Antegrade, 20.0);
    for (int f = 0; f < 60 * 30 && cam.autopilotState() == AutopilotState::Flying; ++f) cam.update(1.0 / 60.0, {});
    EXPECT_EQ(cam.autopilotState(), AutopilotState::Arrived) << cam.stop().message;
    EXPECT_GT(cam.eye().z, s.narrowEnd);
    EXPECT_EQ(cam.stats().contacts, 0);
    EXPECT_GE(worst, field.required());
}

TEST(Autopilot, StopsBeforeATubeTooNarrowWithoutOscillating) {
    // Radius 1.9: the nearest wall voxels from the axis are at exactly 2 mm, not more.
    for (double radius : {1.9, 1.2}) {
        const NarrowScene s(radius);
        const ClearanceField field = ClearanceField::fromLumen(s.lumen);
        FlightCamera cam(field, s.centerline, s.centerline.frames.front().pose);
        cam.startAutopilotFromEnd(Direction::Antegrade, 20.0);
        std::vector<double> z;
        for (int f = 0; f < 60 * 30 && cam.autopilotState() == AutopilotState::Flying; ++f) {
            cam.update(1.0 / 60.0, {});
            z.push_back(cam.eye().z);
        }
        ASSERT_EQ(cam.autopilotState(), AutopilotState::Blocked) << cam.stop().message;
        EXPECT_LT(cam.eye().z, s.narrowStart);
        EXPECT_GT(cam.eye().z, s.narrowStart - 6.0) << "stopped too early";
        EXPECT_NEAR(cam.stop().blockedAt.z, s.narrowStart, 3.0);
        EXPECT_TRUE(cam.stop().hasNextSegment);
        EXPECT_NE(cam.stop().message.find("too narrow"), std::string::npos) << cam.stop().message;
        // Never moved back (no overshoot and return), then stays put.
        double backward = 0.0;
        for (std::size_t i = 1; i < z.size(); ++i) backward = std::max(backward, z[i - 1] - z[i]);
        EXPECT_LT(backward, 1e-3);
        const glm::dvec3 rest = cam.eye();
        for (int f = 0; f < 120; ++f) cam.update(1.0 / 60.0, {});
        EXPECT_LT(glm::length(cam.eye() - rest), 0.05);
        // Offer to continue: jump past the narrow part and fly to the end.
        ASSERT_TRUE(cam.continueInNextSegment());
        EXPECT_GT(cam.eye().z, s.narrowEnd);
        for (int f = 0; f < 60 * 30 && cam.autopilotState() == AutopilotState::Flying; ++f) cam.update(1.0 / 60.0, {});
        EXPECT_EQ(cam.autopilotState(), AutopilotState::Arrived) << cam.stop().message;
        EXPECT_FALSE(cam.continueInNextSegment());
    }
}

TEST(Autopilot, ContinuesInTheNextSegmentAfterTheStopWasHandedToTheUser) {
    // The GUI reports a Blocked stop by handing control back (setManual); the reader may then
    // continue in the next segment. A new autopilot start forgets the stop.
    const NarrowScene s(1.2);
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    FlightCamera cam(field, s.centerline, s.centerline.frames.front().pose);
    cam.startAutopilotFromEnd(Direction::Antegrade, 20.0);
    for (int f = 0; f < 60 * 30 && cam.autopilotState() == AutopilotState::Flying; ++f) cam.update(1.0 / 60.0, {});
    ASSERT_EQ(cam.autopilotState(), AutopilotState::Blocked) << cam.stop().message;
    cam.setManual();
    ASSERT_TRUE(cam.continueInNextSegment());
    EXPECT_GT(cam.eye().z, s.narrowEnd);
    EXPECT_EQ(cam.mode(), Mode::Autopilot);
    // Blocked again from the start, then a fresh start: nothing to continue.
    FlightCamera again(field, s.centerline, s.centerline.frames.front().pose);
    again.startAutopilotFromEnd(Direction::Antegrade, 20.0);
    for (int f = 0; f < 60 * 30 && again.autopilotState() == AutopilotState::Flying; ++f) again.update(1.0 / 60.0, {});
    ASSERT_EQ(again.autopilotState(), AutopilotState::Blocked);
    again.setManual();
    again.startAutopilot(Direction::Antegrade, 20.0);
    again.setManual();
    EXPECT_FALSE(again.continueInNextSegment());
    // Blocked, handed over, then moved elsewhere (a click in a view): the stop is forgotten.
    FlightCamera moved(field, s.centerline, s.centerline.frames.front().pose);
    moved.startAutopilotFromEnd(Direction::Antegrade, 20.0);
    for (int f = 0; f < 60 * 30 && moved.autopilotState() == AutopilotState::Flying; ++f) moved.update(1.0 / 60.0, {});
    ASSERT_EQ(moved.autopilotState(), AutopilotState::Blocked);
    moved.setManual();
    moved.place(s.centerline.frames.front().pose);
    EXPECT_FALSE(moved.continueInNextSegment());
    EXPECT_TRUE(moved.stop().message.empty());
}

TEST(Autopilot, FlyAutopilotReportsAndContinuesSegments) {
    const NarrowScene s(1.2);
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    FlightOptions o;
    o.speed = 25.0;
    o.fps = 25.0;
    int sinkCalls = 0;
    FlightReport r = flyAutopilot(field, s.centerline, o, [&](const Path&) { ++sinkCalls; });
    EXPECT_FALSE(r.reachedEnd);
    ASSERT_EQ(r.stops.size(), 1u);
    EXPECT_GT(sinkCalls, 0);
    EXPECT_GE(r.minClearanceMm, field.required());
    EXPECT_NEAR(r.path.frames[1].t - r.path.frames[0].t, 1.0 / 25.0, 1e-12);
    o.continueSegments = true;
    o.direction = Direction::Retrograde;
    r = flyAutopilot(field, s.centerline, o);
    EXPECT_TRUE(r.reachedEnd) << r.finalMessage;
    EXPECT_EQ(r.stops.size(), 1u);
    EXPECT_LT(r.path.frames.back().pose.eye.z, s.narrowStart);
    EXPECT_GT(r.lengthMm, 35.0);
}

TEST(Placement, StartInsideTheWallMovesToTheNearestValidPlace) {
    for (GridVariant v : {GridVariant::Cubic, GridVariant::Anisotropic, GridVariant::Rectilinear}) {
        const Scene s = helixScene(v);
        const ClearanceField field = ClearanceField::fromLumen(s.lumen);
        CameraPose inWall;
        inWall.eye = test::boxToWorld(v, glm::dvec3(28, 28, 20)); // the helix's axis: solid tissue
        FlightCamera cam(field, s.centerline, inWall);
        EXPECT_TRUE(field.valid(cam.eye()));
        // Nearest: no valid voxel centre is closer than where it went.
        const double moved = glm::length(cam.eye() - inWall.eye);
        EXPECT_GT(moved, 18.0 - 5.0 - 1.0);
        EXPECT_LT(moved, 18.0 - 5.0 + 2.0 + 2.0);
        const FlightCamera::Placement pl = cam.place(inWall);
        EXPECT_TRUE(pl.moved);
        EXPECT_NEAR(pl.distance, moved, 1e-12);
        // A place already valid stays exactly where it is.
        CameraPose ok;
        ok.eye = s.curve[150];
        EXPECT_FALSE(cam.place(ok).moved);
        EXPECT_EQ(cam.eye(), s.curve[150]);
    }
    // No lumen wide enough anywhere: a clear refusal.
    const NarrowScene thin(1.2);
    Mask lumen = thin.lumen;
    for (int k = 0; k < 90; ++k)
        for (int j = 0; j < 25; ++j)
            for (int i = 0; i < 25; ++i)
                if (std::abs(i - 12) > 1 || std::abs(j - 12) > 1) lumen.at(i, j, k) = 0;
    const ClearanceField field = ClearanceField::fromLumen(lumen);
    try {
        FlightCamera cam(field, thin.centerline, thin.centerline.frames.front().pose);
        FAIL() << "expected InputError";
    } catch (const InputError& e) {
        EXPECT_NE(std::string(e.what()).find("wide enough"), std::string::npos);
    }
}

TEST(HandOff, AutopilotToManualAndBackWithoutAJump) {
    const Scene s = helixScene(GridVariant::Cubic);
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    FlightCamera cam(field, s.centerline, s.centerline.frames.front().pose);
    cam.startAutopilotFromEnd(Direction::Antegrade, 30.0);
    const double h = cam.params().fixedDt;
    const double maxDv = h * (cam.params().driveGain * 2.0 * cam.params().maxSpeed + 2.0 * cam.params().repulsionAccel);
    glm::dvec3 prevEye = cam.eye(), prevV = cam.velocity();
    glm::dquat prevQ = cam.orientation();
    double worstJump = 0.0, worstDv = 0.0, worstTurn = 0.0;
    auto check = [&] {
        worstJump = std::max(worstJump, glm::length(cam.eye() - prevEye));
        worstDv = std::max(worstDv, glm::length(cam.velocity() - prevV));
        worstTurn = std::max(worstTurn, 2.0 * std::acos(std::min(1.0, std::abs(glm::dot(cam.orientation(), prevQ)))));
        prevEye = cam.eye();
        prevV = cam.velocity();
        prevQ = cam.orientation();
    };
    Controls manual;
    manual.thrust = 0.6;
    manual.yaw = 0.3;
    for (int i = 0; i < 240; ++i) { cam.step({}); check(); }
    const double speedBefore = glm::length(cam.velocity());
    EXPECT_GT(speedBefore, 10.0);
    cam.setManual();
    cam.step(manual);
    check();
    EXPECT_GT(glm::length(cam.velocity()), 0.5 * speedBefore); // carries on, no sudden stop
    for (int i = 0; i < 240; ++i) { cam.step(manual); check(); }
    cam.startAutopilot(Direction::Antegrade, 30.0);
    for (int i = 0; i < 600; ++i) { cam.step({}); check(); }
    EXPECT_EQ(cam.mode(), Mode::Autopilot);
    EXPECT_LE(worstJump, cam.params().maxSpeed * h + 1e-12);
    EXPECT_LE(worstDv, maxDv);
    EXPECT_LE(worstTurn, cam.params().maxAngularSpeed * h + 1e-9);
}

TEST(Orientation, LookAroundAndReturn) {
    const Scene s = helixScene(GridVariant::Cubic);
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    FlightCamera cam(field, s.centerline, s.centerline.frames.front().pose);
    cam.startAutopilotFromEnd(Direction::Antegrade, 10.0);
    for (int i = 0; i < 120; ++i) cam.step({});
    Controls look;
    look.lookYaw = 1.0;
    look.lookPitch = -0.5;
    for (int i = 0; i < 90; ++i) cam.step(look);
    const double off = std::acos(std::clamp(glm::dot(cam.pose().forward, cam.bodyPose().forward), -1.0, 1.0));
    EXPECT_GT(off, 0.8); // looked about 1.5 rad to the side
    for (int i = 0; i < 360; ++i) cam.step({});
    const double back = std::acos(std::clamp(glm::dot(cam.pose().forward, cam.bodyPose().forward), -1.0, 1.0));
    EXPECT_LT(back, 0.01);
}

// Flies a closed, non-planar loop (a saddle: parallel transport alone would roll the view by
// its holonomy on every lap) four times and returns the view's up and forward each time the
// camera passes the middle of a lap. inPlane: the loop's plane contains the reference up, so
// forward passes through it twice a lap (there the up is only parallel transported).
void flyLoops(bool inPlane, std::vector<glm::dvec3>* ups, std::vector<glm::dvec3>* fwds) {
    const glm::dvec3 lo(0.0), hi(70.0, 70.0, 70.0);
    const Grid g = test::makeGrid(GridVariant::Cubic, lo, hi);
    std::vector<glm::dvec3> loop, center;
    const int n = 240;
    for (int i = 0; i <= n; ++i) {
        const double th = 2.0 * M_PI * i / n;
        const double a = 35 + 24 * std::cos(th), b = 35 + 24 * std::sin(th), c = 35 + 10 * std::sin(2 * th);
        loop.push_back(inPlane ? glm::dvec3(a, b, c) : glm::dvec3(a, c, b));
    }
    const Mask lumen = test::tubeLumen(g, loop, [](std::size_t) { return 6.0; });
    for (int lap = 0; lap < 4; ++lap)
        for (int i = (lap == 0 ? 0 : 1); i <= n; ++i) center.push_back(loop[static_cast<std::size_t>(i)]);
    const ClearanceField field = ClearanceField::fromLumen(lumen);
    FlightCamera cam(field, test::polylinePath(center), CameraPose{});
    cam.startAutopilotFromEnd(Direction::Antegrade, 40.0);
    const double lapLength = cam.track()->length() / 4.0;
    int next = 0;
    for (int f = 0; f < 60 * 120 && cam.autopilotState() == AutopilotState::Flying && next < 3; ++f) {
        cam.update(1.0 / 60.0, {});
        if (cam.trackPosition() > lapLength * (next + 0.5)) {
            ups->push_back(cam.pose().up);
            fwds->push_back(cam.pose().forward);
            ++next;
        }
    }
    ASSERT_EQ(ups->size(), 3u) << cam.stop().message;
}

double angleBetween(glm::dvec3 a, glm::dvec3 b) { return std::acos(std::clamp(glm::dot(a, b), -1.0, 1.0)); }

TEST(Orientation, UpDoesNotDriftOverLoops) {
    std::vector<glm::dvec3> ups, fwds;
    // Reference up across the loop: the same forward gives the same up from the first lap on.
    flyLoops(false, &ups, &fwds);
    for (std::size_t k = 1; k < ups.size(); ++k) {
        EXPECT_LT(angleBetween(fwds[k], fwds[0]), 0.05);
        EXPECT_LT(angleBetween(ups[k], ups[0]), 0.02) << "lap " << k;
    }
    // Forward passing through the reference up: no drift lap over lap once past the first.
    ups.clear();
    fwds.clear();
    flyLoops(true, &ups, &fwds);
    EXPECT_LT(angleBetween(fwds[2], fwds[1]), 0.05);
    EXPECT_LT(angleBetween(ups[2], ups[1]), 0.02);
}

TEST(Manual, TurnByAnglesAndStartPose) {
    const Scene s = helixScene(GridVariant::Cubic);
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    FlightCamera cam(field, s.centerline, s.centerline.frames[40].pose);
    const CameraPose before = cam.bodyPose();
    cam.turn(0.3, 0.0);
    const CameraPose after = cam.bodyPose();
    EXPECT_NEAR(std::acos(glm::dot(before.forward, after.forward)), 0.3, 1e-9);
    EXPECT_GT(glm::dot(after.forward, -before.right()), 0.0); // turned left
    EXPECT_LT(glm::length(after.up - before.up), 1e-9);        // about the up axis
    EXPECT_EQ(cam.eye(), before.eye);
    cam.turn(0.0, 0.2);
    EXPECT_GT(glm::dot(cam.bodyPose().forward, after.up), 0.19); // looked up
    const CameraPose sp = cam.startPose(Direction::Retrograde);
    EXPECT_TRUE(field.valid(sp.eye));
    EXPECT_LT(glm::length(sp.eye - s.curve.back()), 3.0);
    EXPECT_LT(glm::dot(sp.forward, glm::normalize(s.curve.back() - s.curve[s.curve.size() - 5])), -0.9);
}

TEST(Manual, NeedsNoCenterline) {
    const Scene s = helixScene(GridVariant::Cubic);
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    FlightCamera cam(field, Path{}, s.centerline.frames[10].pose);
    EXPECT_THROW(cam.startAutopilot(Direction::Antegrade, 10.0), InputError);
    Controls c;
    c.thrust = 1.0;
    for (int i = 0; i < 600; ++i) cam.step(c);
    EXPECT_GT(cam.stats().distanceFlown, 5.0);
    EXPECT_GE(cam.stats().minCertified, field.required());
}

} // namespace

namespace {

TEST(Track, RecentresACenterlineThatGrazesTheWall) {
    // The tube's axis is at x = 0; the given centerline runs 5.2 mm off it, 1.8 mm from the wall.
    const NarrowScene s(6.0);
    Path off = s.centerline;
    for (auto& f : off.frames) f.pose.eye.x += 5.2;
    const ClearanceField field = ClearanceField::fromLumen(s.lumen);
    for (const auto& f : off.frames) ASSERT_FALSE(field.valid(f.pose.eye));
    const CenterlineTrack track(off, field);
    ASSERT_EQ(track.runs().size(), 1u);
    EXPECT_EQ(track.runs()[0].first, 0u);
    EXPECT_EQ(track.runs()[0].last, track.size() - 1);
    FlightCamera cam(field, off, off.frames.front().pose);
    cam.startAutopilotFromEnd(Direction::Antegrade, 20.0);
    for (int f = 0; f < 60 * 20 && cam.autopilotState() == AutopilotState::Flying; ++f) cam.update(1.0 / 60.0, {});
    EXPECT_EQ(cam.autopilotState(), AutopilotState::Arrived) << cam.stop().message;
}

} // namespace

// DESIGN.md sec. 2: the voxel width of the two-voxel rule is the largest spacing at that place.
// A rectilinear series 1 mm apart with its last slices 3 mm apart (slices missing) and a straight
// tube of radius 4.5 mm through it: with the grid's largest spacing everywhere (a 6 mm clearance)
// the camera had no place to be at all ("no place in the lumen is wide enough"); with the local
// one it flies the 1 mm part, keeping two local voxel widths, and stops where the slices widen.
TEST(LocalClearance, RectilinearSeriesWithMissingSlices) {
    std::array<std::vector<double>, 3> c;
    for (int i = 0; i <= 24; ++i) {
        c[0].push_back(i);
        c[1].push_back(i);
    }
    for (int k = 0; k <= 60; ++k) c[2].push_back(k);
    for (int k = 1; k <= 6; ++k) c[2].push_back(60.0 + 3.0 * k);
    const Grid g = Grid::rectilinear(c);
    const std::vector<glm::dvec3> axis = {glm::dvec3(12, 12, 3), glm::dvec3(12, 12, 75)};
    const Mask lumen = test::tubeLumen(g, axis, [](std::size_t) { return 4.5; });
    const FloatField edt = test::wallEdt(lumen);
    const ClearanceField field = ClearanceField::fromLumen(lumen);
    EXPECT_DOUBLE_EQ(field.required(), 6.0);
    EXPECT_DOUBLE_EQ(field.requiredMin(), 2.0);
    EXPECT_DOUBLE_EQ(field.requiredAt(glm::dvec3(12, 12, 30.5)), 2.0);
    EXPECT_DOUBLE_EQ(field.requiredAt(glm::dvec3(12, 12, 60.0)), 6.0); // a face: both cells count
    EXPECT_DOUBLE_EQ(field.requiredAt(glm::dvec3(12, 12, 59.5)), 2.0);
    std::vector<glm::dvec3> line;
    for (int k = 5; k <= 72; ++k) line.emplace_back(12, 12, k);
    FlightOptions o;
    o.speed = 15.0;
    const FlightReport r = flyAutopilot(field, test::polylinePath(line), o);
    EXPECT_FALSE(r.reachedEnd);
    EXPECT_GT(r.lengthMm, 45.0) << r.finalMessage;
    EXPECT_NE(r.finalMessage.find("too narrow for the 6.0 mm clearance"), std::string::npos) << r.finalMessage;
    EXPECT_GE(r.minClearanceVoxels, 2.0);
    ASSERT_FALSE(r.path.frames.empty());
    for (const PathFrame& f : r.path.frames) {
        const double need = field.requiredAt(f.pose.eye);
        ASSERT_GE(test::exactWallDistanceBelow(lumen, f.pose.eye, need + 1.0), need) << f.t;
        ASSERT_GE(sampleTrilinear(edt, g.worldToIndex(f.pose.eye)), need) << f.t;
    }
    std::printf("[ measured ] rectilinear series with missing slices: flew %.1f mm, min clearance %.2f voxel widths; %s\n",
                r.lengthMm, r.minClearanceVoxels, r.finalMessage.c_str());
}
