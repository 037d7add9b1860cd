#pragma once
// The frame rate the status bar shows: frames displayed over the time they took, across the
// last kFrames frames within the last kWindowNs (see fps() for a window just begun). It
// replaced an exponential average of single intervals, which one very short interval (two
// results delivered close together; about 0.03 ms gives it) drove to thousands of fps (seen as
// "7764.4 fps" after the autopilot stopped on the abdomen CT).
#include <cstdint>
#include <deque>

namespace vcnav::gui {

class FrameRate {
public:
    static constexpr std::size_t kFrames = 30;
    static constexpr std::int64_t kWindowNs = 2'000'000'000;

    // A frame displayed at t (nanoseconds, any monotonic clock). After a pause (a still camera
    // renders nothing) a new window begins: a gap longer than the window, or longer than
    // kStillNs and four times the window's mean interval (10 frames at 30 fps and then 1.9 s of
    // rest read 4.5 fps when only the first counted; frames that are slow to render, 600 ms
    // apart, are not a pause). fps() keeps the last window's rate until the new one holds
    // enough frames.
    static constexpr std::int64_t kStillNs = 500'000'000;
    void frameAt(std::int64_t tNs) {
        if (!times_.empty()) {
            const std::int64_t gap = tNs - times_.back();
            const std::int64_t meanInterval =
                times_.size() >= 2 ? (times_.back() - times_.front()) / static_cast<std::int64_t>(times_.size() - 1) : 0;
            if (gap > kWindowNs || (times_.size() >= 2 && gap > kStillNs && gap > 4 * meanInterval)) {
                last_ = fps();
                times_.clear();
            }
        }
        times_.push_back(tNs);
        while (times_.size() > kFrames || tNs - times_.front() > kWindowNs) times_.pop_front();
    }
    // Frames per second over the kept frames (see frameAt) once they span at least kMinSpanNs
    // (two frames of one pass of the event loop alone would read thousands); before that the
    // last window's rate, 0 at first. Two frames suffice: with 5, as until 2026-12-24, a render
    // slower than 2.5 frames/s (5 frames never fit the 2 s window) read 0 fps for good.
    static constexpr std::size_t kMinFrames = 2;
    static constexpr std::int64_t kMinSpanNs = 250'000'000;
    [[nodiscard]] double fps() const {
        if (times_.size() < kMinFrames || times_.back() - times_.front() < kMinSpanNs) return last_;
        return static_cast<double>(times_.size() - 1) * 1e9 / static_cast<double>(times_.back() - times_.front());
    }

private:
    std::deque<std::int64_t> times_;
    double last_ = 0.0;
};

} // namespace vcnav::gui
