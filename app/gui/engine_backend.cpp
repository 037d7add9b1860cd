// The real wiring: the libraries behind the Backend interface.
//
// Transitional (while the module branches land): app/gui/CMakeLists.txt defines
// VCNAV_HAVE_<PART> for each library part whose definition is present in the source tree;
// a part that is missing reports a clear error instead of failing to link. Once every
// module is merged all of them are 1 and these guards are dead code to remove.
#include "backend.hpp"
#include "study.hpp"

#include "vcnav/engine/distance_transform.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/json_files.hpp"
#if VCNAV_HAVE_CAMERA
#include "vcnav/camera/camera.hpp"
#endif

#include <QImage>
#include <QSaveFile>
#include <QString>

#include <algorithm>
#include <cmath>

namespace vcnav::gui {
namespace {

[[noreturn, maybe_unused]] void missing(const char* what) {
    throw InputError(std::string("this build of vcnav has no ") + what + " yet (its module is not merged)");
}

#if VCNAV_HAVE_RENDERER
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
#endif

#if !VCNAV_HAVE_CAMERA
// Interim camera until vcnav_camera lands (issue 6): follows the centerline by arc length
// on autopilot and moves freely by hand, refusing any position closer to the wall than two
// voxel widths (DESIGN.md sec. 2) according to the navigation distance field.
class CenterlineCamera final : public FlightCamera {
public:
    explicit CenterlineCamera(const Study& s) : study_(s) {
        const auto& f = s.pre.centerline.frames;
        arc_.reserve(f.size());
        double acc = 0.0;
        for (std::size_t i = 0; i < f.size(); ++i) {
            if (i > 0) acc += glm::length(f[i].pose.eye - f[i - 1].pose.eye);
            arc_.push_back(acc);
        }
        pose_ = startPose(Autopilot::Antegrade);
    }
    CameraPose pose() const override { return pose_; }
    void teleport(const CameraPose& p) override {
        CameraPose q = p.orthonormalized();
        q.eye = nearestValid(q.eye);
        pose_ = q;
        s_ = nearestArc(pose_.eye);
    }
    void setAutopilot(Autopilot mode, double) override {
        mode_ = mode;
        if (mode != Autopilot::Off) s_ = nearestArc(pose_.eye);
    }
    Autopilot autopilot() const override { return mode_; }
    bool atEnd() const override {
        if (arc_.empty()) return true;
        return mode_ == Autopilot::Antegrade ? s_ >= arc_.back() : mode_ == Autopilot::Retrograde ? s_ <= 0.0 : false;
    }
    void step(double dt, const SteerInput& in, double speed) override {
        CameraPose p = pose_;
        const glm::dvec3 right = p.right();
        const double yaw = in.yawRad + in.turn * dt * (M_PI / 3.0); // held keys: 60 deg/s
        if (yaw != 0.0) p.forward = rotate(p.forward, p.up, -yaw);
        if (in.pitchRad != 0.0) {
            p.forward = rotate(p.forward, right, in.pitchRad);
            p.up = rotate(p.up, right, in.pitchRad);
        }
        p = p.orthonormalized();
        if (mode_ != Autopilot::Off && !arc_.empty()) {
            s_ = std::clamp(s_ + (mode_ == Autopilot::Antegrade ? 1.0 : -1.0) * speed * dt, 0.0, arc_.back());
            const glm::dvec3 eye = at(s_);
            const glm::dvec3 ahead = at(std::clamp(s_ + (mode_ == Autopilot::Antegrade ? 15.0 : -15.0), 0.0, arc_.back()));
            if (glm::length(ahead - eye) > 1e-6) {
                // Turn smoothly towards the centerline ahead (time constant 0.3 s).
                const glm::dvec3 want = glm::normalize(ahead - eye);
                const double k = 1.0 - std::exp(-dt / 0.3);
                p.forward = glm::normalize(glm::mix(p.forward, want, k));
                p = p.orthonormalized();
            }
            if (valid(eye)) p.eye = eye;
        } else if (in.forward != 0.0) {
            const glm::dvec3 eye = p.eye + p.forward * (in.forward * speed * dt);
            if (valid(eye)) p.eye = eye;
        }
        pose_ = p;
    }
    double clearanceMm() const override {
        const auto& nav = study_.pre.navDistance;
        if (nav.empty()) return 0.0;
        const glm::dvec3 idx = nav.grid().worldToIndex(pose_.eye);
        if (!nav.grid().containsIndex(idx)) return 0.0;
        return sampleTrilinear(nav, idx);
    }
    void goToStart(Autopilot direction, bool fly, double speed) override {
        teleport(startPose(direction));
        setAutopilot(fly ? direction : Autopilot::Off, speed);
    }

private:
    CameraPose startPose(Autopilot direction) const {
        CameraPose p;
        const auto& f = study_.pre.centerline.frames;
        if (f.empty()) {
            const auto& g = study_.ct.grid();
            p.eye = g.localToWorld(g.extent() * 0.5);
            return p;
        }
        const double s = direction == Autopilot::Retrograde ? arc_.back() : 0.0;
        p.eye = at(s);
        const glm::dvec3 ahead = at(std::clamp(s + (direction == Autopilot::Retrograde ? -15.0 : 15.0), 0.0, arc_.back()));
        if (glm::length(ahead - p.eye) > 1e-6) p.forward = glm::normalize(ahead - p.eye);
        p.up = f.front().pose.up;
        return p.orthonormalized();
    }

    static glm::dvec3 rotate(glm::dvec3 v, glm::dvec3 axis, double angle) {
        axis = glm::normalize(axis);
        return v * std::cos(angle) + glm::cross(axis, v) * std::sin(angle) +
               axis * glm::dot(axis, v) * (1.0 - std::cos(angle));
    }
    glm::dvec3 at(double s) const {
        const auto& f = study_.pre.centerline.frames;
        auto it = std::upper_bound(arc_.begin(), arc_.end(), s);
        const std::size_t i = static_cast<std::size_t>(std::max<std::ptrdiff_t>(0, it - arc_.begin() - 1));
        if (i + 1 >= f.size()) return f[i].pose.eye;
        const double span = arc_[i + 1] - arc_[i];
        const double w = span > 0 ? (s - arc_[i]) / span : 0.0;
        return glm::mix(f[i].pose.eye, f[i + 1].pose.eye, std::clamp(w, 0.0, 1.0));
    }
    double nearestArc(glm::dvec3 p) const {
        const auto& f = study_.pre.centerline.frames;
        double best = 1e300, s = 0.0;
        for (std::size_t i = 0; i < f.size(); ++i) {
            const double d = glm::length(f[i].pose.eye - p);
            if (d < best) {
                best = d;
                s = arc_[i];
            }
        }
        return s;
    }
    bool valid(glm::dvec3 world) const {
        const auto& nav = study_.pre.navDistance;
        if (nav.empty()) return false;
        const glm::dvec3 idx = nav.grid().worldToIndex(world);
        if (!nav.grid().containsIndex(idx)) return false;
        return sampleTrilinear(nav, idx) >= 2.0 * nav.grid().voxelWidthAt(idx);
    }
    // The valid voxel nearest to p within 20 voxels, else the nearest centerline point.
    glm::dvec3 nearestValid(glm::dvec3 p) const {
        if (valid(p)) return p;
        const auto& nav = study_.pre.navDistance;
        if (!nav.empty()) {
            const auto& g = nav.grid();
            const glm::dvec3 c = g.worldToIndex(p);
            double best = 1e300;
            glm::dvec3 bestW{0.0};
            const int r = 20;
            for (int k = -r; k <= r; ++k)
                for (int j = -r; j <= r; ++j)
                    for (int i = -r; i <= r; ++i) {
                        const glm::dvec3 idx = glm::round(c) + glm::dvec3(i, j, k);
                        if (!g.containsIndex(idx)) continue;
                        const glm::dvec3 w = g.indexToWorld(idx);
                        const double d = glm::length(w - p);
                        if (d < best && valid(w)) {
                            best = d;
                            bestW = w;
                        }
                    }
            if (best < 1e300) return bestW;
        }
        if (!arc_.empty()) return at(nearestArc(p));
        return p;
    }

    const Study& study_;
    std::vector<double> arc_;
    CameraPose pose_;
    Autopilot mode_ = Autopilot::Off;
    double s_ = 0.0;
};
#endif

#if VCNAV_HAVE_CAMERA
// The physically based camera of vcnav_camera (issue 6) behind the GUI's FlightCamera.
class LibraryCamera final : public FlightCamera {
public:
    explicit LibraryCamera(const Study& s)
        : field_(s.pre.navDistance), camera_(field_, s.pre.centerline, initialPose(s), {}) {}

    CameraPose pose() const override { return camera_.pose(); }
    void teleport(const CameraPose& p) override { camera_.place(p); }
    void setAutopilot(Autopilot mode, double speed) override {
        if (mode == Autopilot::Off) {
            camera_.setManual();
        } else {
            direction_ = mode;
            camera_.startAutopilot(dir(mode), speed);
        }
    }
    Autopilot autopilot() const override {
        return camera_.mode() == camera::Mode::Autopilot ? direction_ : Autopilot::Off;
    }
    bool atEnd() const override {
        const auto st = camera_.autopilotState();
        return st == camera::AutopilotState::Arrived || st == camera::AutopilotState::Blocked;
    }
    void step(double dt, const SteerInput& in, double speed) override {
        camera_.setSpeed(speed);
        const auto& prm = camera_.params();
        camera::Controls c;
        // Held keys are rates; the manual thrust is scaled so that full thrust flies at the
        // chosen speed. Mouse drags are angles: turned into the rate that covers them in dt
        // (the camera then turns smoothly, at most at its own rate limit).
        c.thrust = std::clamp(in.forward * speed / prm.manualSpeed, -1.0, 1.0);
        const double mouseYaw = dt > 0.0 ? -in.yawRad / (dt * prm.manualTurnSpeed) : 0.0;
        const double mousePitch = dt > 0.0 ? in.pitchRad / (dt * prm.manualTurnSpeed) : 0.0;
        if (camera_.mode() == camera::Mode::Autopilot) {
            c.yaw = -in.turn;
            c.lookYaw = std::clamp(dt > 0.0 ? -in.yawRad / (dt * prm.lookSpeed) : 0.0, -1.0, 1.0);
            c.lookPitch = std::clamp(dt > 0.0 ? in.pitchRad / (dt * prm.lookSpeed) : 0.0, -1.0, 1.0);
        } else {
            c.yaw = std::clamp(-in.turn + mouseYaw, -1.0, 1.0);
            c.pitch = std::clamp(mousePitch, -1.0, 1.0);
        }
        camera_.update(dt, c);
    }
    double clearanceMm() const override { return field_.certified(camera_.eye()); }
    void goToStart(Autopilot direction, bool fly, double speed) override {
        if (direction == Autopilot::Off) direction = Autopilot::Antegrade;
        direction_ = direction;
        if (!camera_.track()) return;
        camera_.startAutopilotFromEnd(dir(direction), speed);
        if (!fly) camera_.setManual();
    }
    std::string stopMessage() const override { return camera_.stop().message; }

private:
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
};
#endif

class EngineBackend final : public Backend {
public:
    io::LoadedVolume load(const std::filesystem::path& path, const io::LoadOptions& options) override {
#if VCNAV_HAVE_IO_LOAD
        return io::loadVolume(path, options);
#else
        (void)path;
        (void)options;
        missing("volume reader");
#endif
    }
    Volume builtInPhantom() override {
#if VCNAV_HAVE_PHANTOM
        return makeColonPhantom().volume;
#else
        missing("built-in phantom");
#endif
    }
    PreprocessResult preprocess(const Volume& ct, const PreprocessOptions& options, Progress* progress) override {
#if VCNAV_HAVE_PREPROCESS
        return vcnav::preprocess(ct, options, progress);
#else
        (void)ct;
        (void)options;
        (void)progress;
        missing("preprocessing");
#endif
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
#if VCNAV_HAVE_RENDERER
        return std::make_unique<EngineRenderer>(volume, renderDistance, tf);
#else
        (void)volume;
        (void)renderDistance;
        (void)tf;
        missing("renderer");
#endif
    }
    std::unique_ptr<FlightCamera> makeCamera(const Study& study) override {
#if VCNAV_HAVE_CAMERA
        return std::make_unique<LibraryCamera>(study);
#else
        return std::make_unique<CenterlineCamera>(study);
#endif
    }
    Path readPath(const std::filesystem::path& file) override {
#if VCNAV_HAVE_IO_JSON
        return io::readPath(file);
#else
        (void)file;
        missing("path file reader");
#endif
    }
    void writePath(const std::filesystem::path& file, const Path& path) override {
#if VCNAV_HAVE_IO_JSON
        io::writePath(file, path);
#else
        (void)file;
        (void)path;
        missing("path file writer");
#endif
    }
    TransferFunction parseTransferFunction(const std::string& json) override {
#if VCNAV_HAVE_IO_JSON
        return io::parseTransferFunction(json);
#else
        (void)json;
        missing("transfer-function reader");
#endif
    }
    void writePng(const std::filesystem::path& file, const std::vector<std::uint8_t>& rgba, int w, int h) override {
#if VCNAV_HAVE_IO_PNG
        io::writePng(file, rgba, w, h);
#else
        (void)file;
        (void)rgba;
        (void)w;
        (void)h;
        missing("PNG writer");
#endif
    }
};

} // namespace

std::unique_ptr<Backend> engineBackend() { return std::make_unique<EngineBackend>(); }

} // namespace vcnav::gui
