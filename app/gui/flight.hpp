#pragma once
// Flight control, independent of widgets: autopilot, manual steering, recording and playback.
// The owner ticks it (a QTimer in the window; one fixed step per displayed frame in scripted
// runs, so that a script gives the same flight on every machine).
#include "backend.hpp"

#include <QObject>

#include <cstdint>
#include <functional>
#include <memory>

namespace vcnav::gui {

// Pose along a recorded path at a time: eye interpolated linearly between the two frames
// around t, forward and up normalised-lerped (frames of a flight are close together, so this
// is indistinguishable from slerp and keeps recorded poses exact at their own times).
class PathPlayer {
public:
    PathPlayer() = default;
    explicit PathPlayer(Path path);
    [[nodiscard]] bool empty() const { return path_.frames.empty(); }
    [[nodiscard]] const Path& path() const { return path_; }
    [[nodiscard]] double startTime() const;
    [[nodiscard]] double duration() const;   // last t - first t
    [[nodiscard]] int frameCount() const { return static_cast<int>(path_.frames.size()); }
    [[nodiscard]] CameraPose poseAt(double t) const; // t from the start, clamped
    [[nodiscard]] int frameAt(double t) const;       // index of the last frame at or before t
    [[nodiscard]] double timeOf(int frame) const;    // clamped index

private:
    Path path_;
};

class FlightController : public QObject {
    Q_OBJECT
public:
    enum class Mode { Manual, Autopilot, Playback };
    explicit FlightController(QObject* parent = nullptr);
    ~FlightController() override;

    // A new study (nullptr: none). The camera starts where startPose(Antegrade) says.
    void setCamera(std::unique_ptr<FlightCamera> camera);
    [[nodiscard]] bool hasCamera() const { return camera_ != nullptr; }
    [[nodiscard]] CameraPose pose() const;
    [[nodiscard]] Mode mode() const { return mode_; }
    [[nodiscard]] Autopilot autopilotDirection() const { return direction_; }
    [[nodiscard]] double clearanceMm() const;
    [[nodiscard]] std::string stopMessage() const { return camera_ ? camera_->stopMessage() : std::string(); }

    // Autopilot.
    void startAutopilot(Autopilot direction);
    void stopAutopilot();
    void toggleAutopilot(); // space: resume in the last direction, or stop
    void setSpeed(double mmPerS);
    [[nodiscard]] double speed() const { return speed_; }
    void goToStart(Autopilot direction);
    // After the autopilot stopped before a part too narrow for the clearance (a collapsed
    // segment): jump past it to the next passable segment and fly on. False if there is none.
    [[nodiscard]] bool canContinueInNextSegment() const { return camera_ && camera_->canContinueInNextSegment(); }
    bool continueInNextSegment();

    // Manual steering: held keys (forward -1..1, turn -1..1) and mouse-look angles.
    void setHeld(double forward, double turn);
    void look(double yawRad, double pitchRad);
    // Click in a view: the camera jumps to the valid place nearest to world, keeping its view
    // direction (or looking along lookAt - world when given).
    void moveTo(glm::dvec3 world);

    // Recording. The recording clock runs with the simulated flight time.
    void startRecording();
    void stopRecording();
    [[nodiscard]] bool recording() const { return recording_; }
    [[nodiscard]] const Path& recorded() const { return recorded_; }
    // Counts the recordings started: a sink that keeps state per recording tells them apart.
    [[nodiscard]] std::uint64_t recordingNumber() const { return recordingNumber_; }
    void setFovForRecording(double fovDeg) { recorded_.fovDeg = fovDeg; }
    // Called about once per second while recording, and at stop (the owner saves a recovery
    // copy so that a crash loses at most the last second).
    void setRecordingSink(std::function<void(const Path&)> sink) { sink_ = std::move(sink); }

    // Playback of a path (recorded or opened): the camera shows the path's poses exactly.
    void loadPlayback(Path path);
    [[nodiscard]] const PathPlayer& player() const { return player_; }
    void play();
    void pause();
    void togglePlay();
    [[nodiscard]] bool playing() const { return mode_ == Mode::Playback && playing_; }
    void stepFrames(int delta); // pauses and moves to the next/previous recorded frame
    void seek(double t);        // seconds from the start of the path
    void setPlaybackRate(double rate);
    [[nodiscard]] double playbackRate() const { return rate_; }
    [[nodiscard]] double playbackTime() const { return playT_; }
    void stopPlayback(); // back to manual flight from the pose shown

    // Advances the flight by dt seconds of simulated time.
    void tick(double dtSeconds);

signals:
    void poseChanged();
    void modeChanged();
    void recordingChanged(bool recording);
    void playbackChanged(); // time, frame, playing state or path
    void autopilotFinished();

private:
    void setMode(Mode m);
    void record();

    std::unique_ptr<FlightCamera> camera_;
    Mode mode_ = Mode::Manual;
    Autopilot direction_ = Autopilot::Antegrade;
    double speed_ = 20.0;
    double heldForward_ = 0.0, heldTurn_ = 0.0;
    double pendingYaw_ = 0.0, pendingPitch_ = 0.0;
    bool recording_ = false;
    std::uint64_t recordingNumber_ = 0;
    double recordT_ = 0.0, lastSink_ = 0.0;
    Path recorded_;
    std::function<void(const Path&)> sink_;
    PathPlayer player_;
    bool playing_ = false;
    double playT_ = 0.0;
    double rate_ = 1.0;
    CameraPose playPose_;
};

} // namespace vcnav::gui
