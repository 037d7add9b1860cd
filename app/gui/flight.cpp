#include "flight.hpp"

#include "vcnav/camera/flight_camera.hpp" // CameraParams::maxSpeed, the speed cap

#include <algorithm>
#include <cmath>

namespace vcnav::gui {

const char* toString(Autopilot a) {
    switch (a) {
    case Autopilot::Off: return "off";
    case Autopilot::Antegrade: return "antegrade";
    case Autopilot::Retrograde: return "retrograde";
    }
    return "?";
}

// ---------------------------------------------------------------------------------------------
PathPlayer::PathPlayer(Path path) : path_(std::move(path)) {
    // Times must not decrease for the search below; io validates files, recordings are
    // monotonic by construction, so a violation is only clamped, never reordered.
    for (std::size_t i = 1; i < path_.frames.size(); ++i)
        path_.frames[i].t = std::max(path_.frames[i].t, path_.frames[i - 1].t);
}

double PathPlayer::startTime() const { return path_.frames.empty() ? 0.0 : path_.frames.front().t; }

double PathPlayer::duration() const {
    return path_.frames.empty() ? 0.0 : path_.frames.back().t - path_.frames.front().t;
}

int PathPlayer::frameAt(double t) const {
    if (path_.frames.empty()) return -1;
    const double abs = startTime() + t;
    auto it = std::upper_bound(path_.frames.begin(), path_.frames.end(), abs,
                               [](double v, const PathFrame& f) { return v < f.t; });
    return std::max(0, static_cast<int>(it - path_.frames.begin()) - 1);
}

double PathPlayer::timeOf(int frame) const {
    if (path_.frames.empty()) return 0.0;
    frame = std::clamp(frame, 0, frameCount() - 1);
    return path_.frames[static_cast<std::size_t>(frame)].t - startTime();
}

CameraPose PathPlayer::poseAt(double t) const {
    if (path_.frames.empty()) return {};
    const int i = frameAt(std::clamp(t, 0.0, duration()));
    const auto& a = path_.frames[static_cast<std::size_t>(i)];
    if (i + 1 >= frameCount()) return a.pose.orthonormalized();
    const auto& b = path_.frames[static_cast<std::size_t>(i) + 1];
    const double span = b.t - a.t;
    const double w = span > 0.0 ? std::clamp((startTime() + t - a.t) / span, 0.0, 1.0) : 0.0;
    CameraPose p;
    const CameraPose pa = a.pose.orthonormalized(), pb = b.pose.orthonormalized();
    p.eye = glm::mix(pa.eye, pb.eye, w);
    p.forward = glm::mix(pa.forward, pb.forward, w);
    p.up = glm::mix(pa.up, pb.up, w);
    return p.orthonormalized();
}

// ---------------------------------------------------------------------------------------------
FlightController::FlightController(QObject* parent) : QObject(parent) {}
FlightController::~FlightController() = default;

void FlightController::setCamera(std::unique_ptr<FlightCamera> camera) {
    if (recording_) stopRecording();
    camera_ = std::move(camera);
    player_ = PathPlayer();
    playing_ = false;
    setMode(Mode::Manual);
    if (camera_) camera_->goToStart(Autopilot::Antegrade, false, speed_);
    emit playbackChanged();
    emit poseChanged();
}

CameraPose FlightController::pose() const {
    if (mode_ == Mode::Playback) return playPose_;
    return camera_ ? camera_->pose() : CameraPose{};
}

double FlightController::clearanceMm() const { return camera_ ? camera_->clearanceMm() : 0.0; }

void FlightController::setMode(Mode m) {
    if (m == mode_) return;
    mode_ = m;
    emit modeChanged();
}

void FlightController::startAutopilot(Autopilot direction) {
    if (!camera_ || direction == Autopilot::Off) return;
    if (mode_ == Mode::Playback) stopPlayback();
    direction_ = direction;
    camera_->setAutopilot(direction, speed_);
    setMode(Mode::Autopilot);
}

void FlightController::stopAutopilot() {
    if (camera_) camera_->setAutopilot(Autopilot::Off, speed_);
    if (mode_ == Mode::Autopilot) setMode(Mode::Manual);
}

bool FlightController::continueInNextSegment() {
    if (!camera_ || mode_ == Mode::Playback || !camera_->continueInNextSegment(speed_)) return false;
    setMode(Mode::Autopilot);
    emit poseChanged();
    return true;
}

void FlightController::toggleAutopilot() {
    if (mode_ == Mode::Autopilot)
        stopAutopilot();
    else
        startAutopilot(direction_);
}

void FlightController::setSpeed(double mmPerS) {
    // 1 mm/s up to the camera's own hard cap, so that the status bar never shows a speed the
    // camera does not fly.
    speed_ = std::clamp(mmPerS, 1.0, vcnav::camera::CameraParams{}.maxSpeed);
    if (camera_ && mode_ == Mode::Autopilot) camera_->setAutopilot(direction_, speed_);
}

void FlightController::goToStart(Autopilot direction) {
    if (!camera_) return;
    if (mode_ == Mode::Playback) stopPlayback();
    direction_ = direction == Autopilot::Off ? Autopilot::Antegrade : direction;
    camera_->goToStart(direction_, mode_ == Mode::Autopilot, speed_);
    emit poseChanged();
}

void FlightController::setHeld(double forward, double turn) {
    heldForward_ = std::clamp(forward, -1.0, 1.0);
    heldTurn_ = std::clamp(turn, -1.0, 1.0);
}

void FlightController::look(double yawRad, double pitchRad) {
    pendingYaw_ += yawRad;
    pendingPitch_ += pitchRad;
}

void FlightController::moveTo(glm::dvec3 world) {
    if (!camera_) return;
    if (mode_ == Mode::Playback) stopPlayback();
    stopAutopilot();
    CameraPose p = camera_->pose();
    p.eye = world;
    camera_->teleport(p);
    record();
    emit poseChanged();
}

void FlightController::startRecording() {
    recorded_.frames.clear();
    ++recordingNumber_;
    recordT_ = 0.0;
    lastSink_ = 0.0;
    recording_ = true;
    record();
    emit recordingChanged(true);
}

void FlightController::stopRecording() {
    if (!recording_) return;
    recording_ = false;
    if (sink_) sink_(recorded_);
    emit recordingChanged(false);
}

void FlightController::record() {
    if (!recording_ || !camera_ || mode_ == Mode::Playback) return;
    const CameraPose p = camera_->pose();
    // One frame per tick; a second change within the same tick (a click) replaces it.
    if (!recorded_.frames.empty() && recorded_.frames.back().t == recordT_) {
        recorded_.frames.back().pose = p;
        return;
    }
    recorded_.frames.push_back({recordT_, p});
    if (sink_ && recordT_ - lastSink_ >= 1.0) {
        lastSink_ = recordT_;
        sink_(recorded_);
    }
}

void FlightController::loadPlayback(Path path) {
    if (recording_) stopRecording();
    stopAutopilot();
    player_ = PathPlayer(std::move(path));
    playT_ = 0.0;
    playing_ = false;
    if (!player_.empty()) {
        playPose_ = player_.poseAt(0.0);
        setMode(Mode::Playback);
    }
    emit playbackChanged();
    emit poseChanged();
}

void FlightController::play() {
    if (player_.empty()) return;
    if (mode_ != Mode::Playback) {
        stopAutopilot();
        setMode(Mode::Playback);
    }
    if (playT_ >= player_.duration()) playT_ = 0.0; // play again from the start
    playing_ = true;
    emit playbackChanged();
}

void FlightController::pause() {
    if (!playing_) return;
    playing_ = false;
    emit playbackChanged();
}

void FlightController::togglePlay() {
    if (playing())
        pause();
    else
        play();
}

void FlightController::stepFrames(int delta) {
    if (player_.empty()) return;
    if (mode_ != Mode::Playback) setMode(Mode::Playback);
    playing_ = false;
    int f = player_.frameAt(playT_);
    // frameAt gives the frame at or before t; stepping back from between two frames lands on
    // the earlier one.
    if (delta < 0 && player_.timeOf(f) < playT_) ++f;
    seek(player_.timeOf(f + delta));
}

void FlightController::seek(double t) {
    if (player_.empty()) return;
    if (mode_ != Mode::Playback) {
        stopAutopilot();
        setMode(Mode::Playback);
    }
    playT_ = std::clamp(t, 0.0, player_.duration());
    playPose_ = player_.poseAt(playT_);
    emit playbackChanged();
    emit poseChanged();
}

void FlightController::setPlaybackRate(double rate) {
    rate_ = std::clamp(rate, 0.125, 8.0);
    emit playbackChanged();
}

void FlightController::stopPlayback() {
    if (mode_ != Mode::Playback) return;
    playing_ = false;
    if (camera_) camera_->teleport(playPose_);
    setMode(Mode::Manual);
    emit playbackChanged();
    emit poseChanged();
}

void FlightController::tick(double dt) {
    if (!(dt > 0.0)) return;
    if (mode_ == Mode::Playback) {
        if (!playing_) return;
        playT_ = std::min(playT_ + dt * rate_, player_.duration());
        playPose_ = player_.poseAt(playT_);
        if (playT_ >= player_.duration()) playing_ = false;
        emit playbackChanged();
        emit poseChanged();
        return;
    }
    if (!camera_) return;
    SteerInput in;
    in.forward = heldForward_;
    in.turn = heldTurn_;
    in.yawRad = pendingYaw_;
    in.pitchRad = pendingPitch_;
    pendingYaw_ = pendingPitch_ = 0.0;
    const bool moving = mode_ == Mode::Autopilot || in.forward != 0.0 || in.turn != 0.0 || in.yawRad != 0.0 ||
                        in.pitchRad != 0.0;
    if (!moving && !recording_) return;
    camera_->step(dt, in, speed_);
    if (recording_) recordT_ += dt;
    record();
    if (mode_ == Mode::Autopilot && camera_->atEnd()) {
        stopAutopilot();
        emit autopilotFinished();
    }
    if (moving) emit poseChanged();
}

} // namespace vcnav::gui
