// The real wiring: the libraries behind the Backend interface.
#include "backend.hpp"
#include "study.hpp"

#include "vcnav/engine/distance_transform.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/json_files.hpp"
#include "vcnav/camera/camera.hpp"


#include <algorithm>
#include <cmath>

namespace vcnav::gui {
namespace {

class EngineRenderer final : public ViewRenderer {
public:
    EngineRenderer(const Volume& v, const FloatField& d, const TransferFunction& tf)
        : renderer_(Scene{&v, &d, tf}) {}
    void render(const ViewParams& view, const RenderSettings& settings, Frame& out,
                const std::atomic<bool>* cancel) noexcept override {
        renderer_.render(view, settings, out, cancel);
    }
    void resetHistory() noexcept override { renderer_.resetHistory(); }

private:
    Renderer renderer_;
};


// The physically based camera of vcnav_camera (issue 6) behind the GUI's FlightCamera.
class LibraryCamera final : public FlightCamera {
public:
    explicit LibraryCamera(const Study& s)
        : field_(s.pre.navDistance), camera_(field_, s.pre.centerline, initialPose(s), {}) {}

    CameraPose pose() const override { return camera_.pose(); }
    // The camera throws InputError where a request cannot be met (no valid place, no
    // centerline); these calls come from clicks and keys, so the reason is kept for the status
    // bar and the camera stays where it was.
    void teleport(const CameraPose& p) override {
        guard([&] { camera_.place(p); });
    }
    void setAutopilot(Autopilot mode, double speed) override {
        if (mode == Autopilot::Off) {
            camera_.setManual();
        } else {
            direction_ = mode;
            guard([&] { camera_.startAutopilot(dir(mode), speed); });
        }
    }
    Autopilot autopilot() const override {
        return camera_.mode() == camera::Mode::Autopilot ? direction_ : Autopilot::Off;
    }
    bool atEnd() const override {
        if (!error_.empty()) return true;
        const auto st = camera_.autopilotState();
        return st == camera::AutopilotState::Arrived || st == camera::AutopilotState::Blocked;
    }
    void step(double dt, const SteerInput& in, double speed) override {
        camera_.setSpeed(speed);
        const auto& prm = camera_.params();
        camera::Controls c;
        // Held keys are rates; the manual thrust is scaled so that full thrust flies at the
        // chosen speed.
        c.thrust = std::clamp(in.forward * speed / prm.manualSpeed, -1.0, 1.0);
        c.yaw = -in.turn;
        if (camera_.mode() == camera::Mode::Autopilot) {
            // Looking around while the autopilot flies: the view returns when the drag ends.
            c.lookYaw = std::clamp(dt > 0.0 ? -in.yawRad / (dt * prm.lookSpeed) : 0.0, -1.0, 1.0);
            c.lookPitch = std::clamp(dt > 0.0 ? in.pitchRad / (dt * prm.lookSpeed) : 0.0, -1.0, 1.0);
        } else if (in.yawRad != 0.0 || in.pitchRad != 0.0) {
            camera_.turn(-in.yawRad, in.pitchRad); // a drag turns the travel direction by its angle
        }
        camera_.update(dt, c);
    }
    double clearanceMm() const override { return field_.certified(camera_.eye()); }
    void goToStart(Autopilot direction, bool fly, double speed) override {
        if (direction == Autopilot::Off) direction = Autopilot::Antegrade;
        direction_ = direction;
        if (!camera_.track()) return;
        guard([&] { camera_.startAutopilotFromEnd(dir(direction), speed); });
        if (!fly) camera_.setManual();
    }
    std::string stopMessage() const override {
        return error_.empty() ? camera_.stop().message : error_;
    }
    bool canContinueInNextSegment() const override { return camera_.canContinueInNextSegment(); }
    bool continueInNextSegment(double speed) override {
        bool ok = false;
        guard([&] {
            camera_.setSpeed(speed);
            ok = camera_.continueInNextSegment();
        });
        return ok;
    }

private:
    template <class F> void guard(F&& f) {
        try {
            error_.clear();
            f();
        } catch (const std::exception& e) {
            error_ = e.what();
        }
    }
    static camera::Direction dir(Autopilot a) {
        return a == Autopilot::Retrograde ? camera::Direction::Retrograde : camera::Direction::Antegrade;
    }
    static CameraPose initialPose(const Study& s) {
        CameraPose p;
        if (!s.pre.centerline.frames.empty()) return s.pre.centerline.frames.front().pose;
        const auto& g = s.ct.grid();
        p.eye = g.localToWorld(g.extent() * 0.5);
        return p;
    }
    camera::ClearanceField field_;
    camera::FlightCamera camera_;
    Autopilot direction_ = Autopilot::Antegrade;
    std::string error_;
};

class EngineBackend final : public Backend {
public:
    io::LoadedVolume load(const std::filesystem::path& path, const io::LoadOptions& options) override {
        return io::loadVolume(path, options);
    }
    Volume builtInPhantom() override {
        return makeColonPhantom().volume;
    }
    PreprocessResult preprocess(const Volume& ct, const PreprocessOptions& options, Progress* progress) override {
        return vcnav::preprocess(ct, options, progress);
    }
    FloatField renderDistanceFor(const Volume& renderVolume, const TransferFunction& tf, Progress* progress) override {
        // The render field is the distance to the nearest voxel the renderer may not skip
        // (DESIGN.md sec. 4), i.e. to the non-empty voxels for this transfer function.
        tf.validate();
        Mask nonEmpty = computeEmptyMask(renderVolume, tf);
        for (auto& v : nonEmpty.values()) v = v ? 0 : 1;
        return distanceTransform(nonEmpty, progress);
    }
    std::unique_ptr<ViewRenderer> makeRenderer(const Volume& volume, const FloatField& renderDistance,
                                               const TransferFunction& tf) override {
        return std::make_unique<EngineRenderer>(volume, renderDistance, tf);
    }
    std::unique_ptr<FlightCamera> makeCamera(const Study& study) override {
        return std::make_unique<LibraryCamera>(study);
    }
    Path readPath(const std::filesystem::path& file) override {
        return io::readPath(file);
    }
    void writePath(const std::filesystem::path& file, const Path& path) override {
        io::writePath(file, path);
    }
    TransferFunction parseTransferFunction(const std::string& json) override {
        return io::parseTransferFunction(json);
    }
    void writePng(const std::filesystem::path& file, const std::vector<std::uint8_t>& rgba, int w, int h) override {
        io::writePng(file, rgba, w, h);
    }
};

} // namespace

std::unique_ptr<Backend> engineBackend() { return std::make_unique<EngineBackend>(); }

} // namespace vcnav::gui
