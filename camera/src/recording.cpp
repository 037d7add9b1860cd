#include "vcnav/camera/recording.hpp"

#include "vcnav/camera/orientation.hpp"
#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace vcnav::camera {

PathRecorder::PathRecorder(Sink sink, double fovDeg, double flushInterval)
    : sink_(std::move(sink)), interval_(flushInterval), flushedT_(-std::numeric_limits<double>::infinity()) {
    if (!(flushInterval > 0.0) || !std::isfinite(flushInterval)) throw InputError("flush interval must be positive");
    path_.fovDeg = fovDeg;
}

void PathRecorder::record(double t, const CameraPose& pose) {
    if (!std::isfinite(t) || (!path_.frames.empty() && t < path_.frames.back().t)) {
        std::ostringstream s;
        s << "recorded time " << t << " goes backward (frame " << path_.frames.size() << ")";
        throw InputError(s.str());
    }
    if (path_.frames.empty()) lastFlushT_ = t;
    path_.frames.push_back({t, pose});
    if (t - lastFlushT_ >= interval_) flush();
}

void PathRecorder::flush() {
    if (path_.frames.empty()) return;
    if (sink_) sink_(path_);
    ++flushes_;
    flushedT_ = path_.frames.back().t;
    lastFlushT_ = flushedT_;
}

PathPlayer::PathPlayer(Path path) : path_(std::move(path)) {
    if (path_.frames.empty()) throw InputError("the path has no frame to play");
    for (std::size_t i = 0; i < path_.frames.size(); ++i) {
        if (!std::isfinite(path_.frames[i].t) || (i > 0 && path_.frames[i].t < path_.frames[i - 1].t)) {
            std::ostringstream s;
            s << "frame " << i << ": 't' must be finite and not below the previous frame's";
            throw InputError(s.str());
        }
    }
    t_ = startTime();
}

void PathPlayer::setSpeed(double speed) {
    if (!std::isfinite(speed)) throw InputError("playback speed must be finite");
    speed_ = speed;
}

CameraPose PathPlayer::advance(double wallDt) {
    if (!paused_ && std::isfinite(wallDt) && wallDt > 0) t_ = std::clamp(t_ + wallDt * speed_, startTime(), endTime());
    return pose();
}

void PathPlayer::seek(double t) {
    if (std::isfinite(t)) t_ = std::clamp(t, startTime(), endTime());
}

void PathPlayer::seekFrame(std::size_t k) { t_ = path_.frames[std::min(k, path_.frames.size() - 1)].t; }

bool PathPlayer::finished() const { return speed_ >= 0 ? t_ >= endTime() : t_ <= startTime(); }

std::size_t PathPlayer::frameAt(double t) const {
    const auto& f = path_.frames;
    const auto it = std::upper_bound(f.begin(), f.end(), t, [](double v, const PathFrame& fr) { return v < fr.t; });
    if (it == f.begin()) return 0;
    return static_cast<std::size_t>(it - f.begin()) - 1;
}

CameraPose PathPlayer::poseAt(double t) const {
    const auto& f = path_.frames;
    const std::size_t i = frameAt(t);
    if (i + 1 >= f.size() || f[i + 1].t <= f[i].t || t <= f[i].t) return f[i].pose.orthonormalized();
    const double a = std::clamp((t - f[i].t) / (f[i + 1].t - f[i].t), 0.0, 1.0);
    const glm::dquat q0 = orientationOf(f[i].pose);
    glm::dquat q1 = orientationOf(f[i + 1].pose);
    if (glm::dot(q0, q1) < 0) q1 = -q1; // the short way round
    return poseOf(f[i].pose.eye + (f[i + 1].pose.eye - f[i].pose.eye) * a, normalizedRotation(glm::slerp(q0, q1, a)));
}

} // namespace vcnav::camera
