// Path recording (flush at least once per second of recorded time) and playback (recorded
// times, interpolation, pause, seek, speed).
#include "vcnav/camera/camera.hpp"
#include "vcnav/engine/errors.hpp"

#include <gtest/gtest.h>

using namespace vcnav;
using namespace vcnav::camera;

namespace {

CameraPose poseAt(double t) {
    CameraPose p;
    p.eye = glm::dvec3(-500.0 + 10.0 * t, 3.0 * std::sin(t), -480.0 + t * t);
    p.forward = glm::dvec3(std::cos(0.3 * t), std::sin(0.3 * t), 0.2);
    p.up = glm::dvec3(0.0, 0.0, 1.0);
    return p.orthonormalized();
}

TEST(Recorder, HandsThePathToTheSinkAtLeastOncePerSecond) {
    std::vector<Path> seen;
    PathRecorder rec([&](const Path& p) { seen.push_back(p); }, 75.0);
    const double fps = 30.0;
    double lastFlushedSeen = -1.0;
    for (int f = 0; f <= 30 * 10 + 7; ++f) {
        const double t = f / fps;
        rec.record(t, poseAt(t));
        // A crash now would lose only the frames after the last flush: at most one second.
        if (!seen.empty()) lastFlushedSeen = seen.back().frames.back().t;
        EXPECT_LE(t - std::max(lastFlushedSeen, 0.0), 1.0 + 1e-9) << "frame " << f;
    }
    EXPECT_GE(seen.size(), 10u);
    EXPECT_LE(seen.size(), 11u);
    rec.flush();
    ASSERT_EQ(seen.back().frames.size(), static_cast<std::size_t>(30 * 10 + 8));
    EXPECT_EQ(seen.back().fovDeg, 75.0);
    for (std::size_t i = 0; i < seen.back().frames.size(); ++i) {
        EXPECT_EQ(seen.back().frames[i].t, static_cast<double>(i) / fps);
        EXPECT_EQ(seen.back().frames[i].pose.eye, poseAt(static_cast<double>(i) / fps).eye);
    }
    EXPECT_THROW(rec.record(1.0, poseAt(1.0)), InputError); // time going backward
}

TEST(Player, PlaysAtTheRecordedTimes) {
    Path path;
    for (int f = 0; f <= 100; ++f) path.frames.push_back({f * 0.04, poseAt(f * 0.04)});
    PathPlayer player(path);
    // At frame times, the recorded poses.
    for (int f = 0; f <= 100; ++f) {
        const CameraPose p = player.poseAt(f * 0.04);
        ASSERT_LT(glm::length(p.eye - path.frames[static_cast<std::size_t>(f)].pose.eye), 1e-12);
        ASSERT_LT(glm::length(p.forward - path.frames[static_cast<std::size_t>(f)].pose.forward), 1e-9);
        ASSERT_LT(glm::length(p.up - path.frames[static_cast<std::size_t>(f)].pose.up), 1e-9);
    }
    // Between frames: eye linear, orientation on the great arc (unit, in between).
    const CameraPose mid = player.poseAt(0.5 * (0.04 * 10 + 0.04 * 11));
    EXPECT_LT(glm::length(mid.eye - 0.5 * (path.frames[10].pose.eye + path.frames[11].pose.eye)), 1e-12);
    EXPECT_NEAR(glm::length(mid.forward), 1.0, 1e-12);
    const glm::dvec3 halfway = glm::normalize(path.frames[10].pose.forward + path.frames[11].pose.forward);
    EXPECT_LT(glm::length(mid.forward - halfway), 1e-4); // the frames also roll a little

    // Real-time play, pause, speed, seek.
    EXPECT_EQ(player.time(), 0.0);
    player.advance(1.0);
    EXPECT_NEAR(player.time(), 1.0, 1e-12);
    player.setPaused(true);
    player.advance(1.0);
    EXPECT_NEAR(player.time(), 1.0, 1e-12);
    player.setPaused(false);
    player.setSpeed(2.0);
    player.advance(0.5);
    EXPECT_NEAR(player.time(), 2.0, 1e-12);
    player.seek(3.0);
    EXPECT_NEAR(player.time(), 3.0, 1e-12);
    EXPECT_LT(glm::length(player.pose().eye - path.frames[75].pose.eye), 1e-9);
    player.seekFrame(20);
    EXPECT_EQ(player.time(), path.frames[20].t);
    EXPECT_EQ(player.frameAt(player.time()), 20u);
    player.setSpeed(-1.0);
    player.advance(10.0);
    EXPECT_EQ(player.time(), 0.0);
    EXPECT_TRUE(player.finished());
    player.setSpeed(1.0);
    player.seek(1e9);
    EXPECT_EQ(player.time(), 4.0);
    EXPECT_TRUE(player.finished());
    EXPECT_THROW(player.setSpeed(NAN), InputError);
    EXPECT_THROW(PathPlayer(Path{}), InputError);
}

TEST(Player, RecordsAFlightAndPlaysItBack) {
    // Record a flight of the camera in a box lumen, then play it at its recorded times.
    Mask lumen(Grid::uniform({30, 30, 60}, glm::dvec3(1.0), glm::dvec3(-515.0, -515.0, -530.0)), 0);
    for (int k = 2; k < 58; ++k)
        for (int j = 5; j < 25; ++j)
            for (int i = 5; i < 25; ++i) lumen.at(i, j, k) = 1;
    const ClearanceField field = ClearanceField::fromLumen(lumen);
    Path center;
    for (int k = 6; k <= 54; k += 4) center.frames.push_back({0.0, CameraPose{glm::dvec3(-500.5, -500.5, -530.0 + k)}});
    FlightCamera cam(field, center, center.frames.front().pose);
    cam.startAutopilotFromEnd(Direction::Antegrade, 20.0);
    int flushes = 0;
    PathRecorder rec([&](const Path&) { ++flushes; });
    double t = 0.0;
    rec.record(t, cam.pose());
    for (int f = 0; f < 60 * 3; ++f) {
        cam.update(1.0 / 60.0, {});
        t += 1.0 / 60.0;
        rec.record(t, cam.pose());
    }
    EXPECT_GE(flushes, 2);
    PathPlayer player(rec.path());
    player.seek(1.5);
    const std::size_t k = player.frameAt(1.5);
    EXPECT_LT(glm::length(player.pose().eye - rec.path().frames[k].pose.eye), 20.0 / 60.0 + 1e-9);
    // Every played pose (also between frames) keeps the clearance: a segment between two
    // certified eyes no longer than a frame's flight.
    for (double tt = 0.0; tt <= player.endTime(); tt += 0.003)
        ASSERT_GE(field.certified(player.poseAt(tt).eye), field.required() - 20.0 / 60.0 * 0.5);
}

} // namespace
