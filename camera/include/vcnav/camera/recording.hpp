#pragma once
// Recording every rendered frame's pose into a Path (DESIGN.md sec. 5) and playing it back.
#include "vcnav/engine/path.hpp"

#include <functional>

namespace vcnav::camera {

// Appends frames and hands the whole path so far to a sink (the app passes io::writePath, which
// writes atomically) whenever flushInterval seconds of recorded time have passed since the last
// flush, so a crash loses at most that much. Times must not decrease (InputError otherwise).
class PathRecorder {
public:
    using Sink = std::function<void(const Path&)>;
    explicit PathRecorder(Sink sink = {}, double fovDeg = 90.0, double flushInterval = 1.0);

    void record(double t, const CameraPose& pose);
    // Hands the path to the sink now (at the end of a flight).
    void flush();
    [[nodiscard]] const Path& path() const { return path_; }
    [[nodiscard]] int flushes() const { return flushes_; }
    // Recorded time of the newest frame that the sink has seen (-inf before the first flush).
    [[nodiscard]] double flushedUpTo() const { return flushedT_; }

private:
    Sink sink_;
    Path path_;
    double interval_;
    double flushedT_;
    double lastFlushT_ = 0.0;
    int flushes_ = 0;
};

// Plays a path back at its recorded times: pausable, seekable, with a speed factor (negative
// plays backward). Poses between frames: eye linear, orientation by slerp.
class PathPlayer {
public:
    explicit PathPlayer(Path path); // InputError if it has no frame or its times decrease
    // Advances by a wall-clock interval (scaled by speed, nothing while paused); returns pose().
    CameraPose advance(double wallDt);
    void seek(double t);          // clamped to [startTime, endTime]
    void seekFrame(std::size_t k);
    void setPaused(bool paused) { paused_ = paused; }
    void setSpeed(double speed);  // finite
    [[nodiscard]] bool paused() const { return paused_; }
    [[nodiscard]] double speed() const { return speed_; }
    [[nodiscard]] double time() const { return t_; }
    [[nodiscard]] double startTime() const { return path_.frames.front().t; }
    [[nodiscard]] double endTime() const { return path_.frames.back().t; }
    [[nodiscard]] bool finished() const; // at the end in the direction of play
    [[nodiscard]] CameraPose pose() const { return poseAt(t_); }
    [[nodiscard]] CameraPose poseAt(double t) const;
    // Index of the last frame at or before t.
    [[nodiscard]] std::size_t frameAt(double t) const;
    [[nodiscard]] const Path& path() const { return path_; }

private:
    Path path_;
    double t_ = 0.0;
    double speed_ = 1.0;
    bool paused_ = false;
};

} // namespace vcnav::camera
