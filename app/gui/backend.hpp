#pragma once
// What the GUI needs from the libraries, as small interfaces (ownership: every object returned
// is owned by the caller through unique_ptr; borrowed references are documented per method).
//
// The GUI only wires the libraries together. These interfaces exist so that the controllers
// can be tested with test doubles (a slow renderer to prove the event loop keeps running, a
// preprocessing stage that waits for cancellation) and so that the frame loop does not depend
// on one camera implementation. engineBackend() (engine_backend.cpp) is the real wiring.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/phantom.hpp"
#include "vcnav/engine/preprocess.hpp"
#include "vcnav/engine/progress.hpp"
#include "vcnav/engine/renderer.hpp"
#include "vcnav/io/volume_io.hpp"

#include <atomic>
#include <filesystem>
#include <memory>
#include <optional>
#include <string>

namespace vcnav::gui {

struct Study;

// Renders endoluminal frames of one study. One instance per view stream (LEAP keeps the
// previous frame between calls); used from one thread at a time.
class ViewRenderer {
public:
    virtual ~ViewRenderer() = default;
    virtual void render(const ViewParams& view, const RenderSettings& settings, Frame& out,
                        const std::atomic<bool>* cancel) noexcept = 0;
    virtual void resetHistory() noexcept = 0;
};

enum class Autopilot { Off, Antegrade, Retrograde };
[[nodiscard]] const char* toString(Autopilot a);

// Manual steering since the last step: held keys give rates, mouse drags give angles.
struct SteerInput {
    double forward = 0.0;  // held: -1 (back) .. +1 (forward), fraction of the flight speed
    double turn = 0.0;     // held: -1 (left) .. +1 (right)
    double yawRad = 0.0;   // mouse: turned right (+) since the last step
    double pitchRad = 0.0; // mouse: looked up (+) since the last step
};

// The camera that flies through a study: clearance-keeping, autopilot along the centerline,
// manual steering. Borrowed: the Study it was made for must outlive it.
class FlightCamera {
public:
    virtual ~FlightCamera() = default;
    [[nodiscard]] virtual CameraPose pose() const = 0;
    // Moves the camera to the valid place nearest to pose.eye (looking along pose.forward).
    virtual void teleport(const CameraPose& pose) = 0;
    virtual void setAutopilot(Autopilot mode, double speedMmPerS) = 0;
    [[nodiscard]] virtual Autopilot autopilot() const = 0;
    // True when the autopilot reached the end of the centerline (it then stops).
    [[nodiscard]] virtual bool atEnd() const = 0;
    virtual void step(double dtSeconds, const SteerInput& input, double speedMmPerS) = 0;
    // Distance (mm) from the eye to the nearest wall (navigation distance field).
    [[nodiscard]] virtual double clearanceMm() const = 0;
    // To the start of a flight in a direction (an end of the centerline, looking along it);
    // the autopilot then flies when fly is set.
    virtual void goToStart(Autopilot direction, bool fly, double speedMmPerS) = 0;
    // Why the autopilot stopped ("" while flying or when it reached the end).
    [[nodiscard]] virtual std::string stopMessage() const { return {}; }
    // After the autopilot stopped before a part too narrow for the clearance: may it go on in
    // the next passable segment, and then do so (false: nothing changes).
    [[nodiscard]] virtual bool canContinueInNextSegment() const { return false; }
    virtual bool continueInNextSegment(double /*speedMmPerS*/) { return false; }
};

// The libraries, as the GUI uses them. All methods may throw vcnav::InputError (user-readable
// message) and preprocess() throws vcnav::Cancelled when progress says so.
class Backend {
public:
    virtual ~Backend() = default;
    [[nodiscard]] virtual io::LoadedVolume load(const std::filesystem::path& path,
                                                const io::LoadOptions& options) = 0;
    [[nodiscard]] virtual Volume builtInPhantom() = 0;
    [[nodiscard]] virtual PreprocessResult preprocess(const Volume& ct, const PreprocessOptions& options,
                                                      Progress* progress) = 0;
    // The render distance field for another transfer function on the same render volume.
    [[nodiscard]] virtual FloatField renderDistanceFor(const Volume& renderVolume,
                                                       const TransferFunction& tf, Progress* progress) = 0;
    // Borrowed: volume and renderDistance must outlive the renderer.
    [[nodiscard]] virtual std::unique_ptr<ViewRenderer> makeRenderer(const Volume& volume,
                                                                     const FloatField& renderDistance,
                                                                     const TransferFunction& tf) = 0;
    // Borrowed: study must outlive the camera.
    [[nodiscard]] virtual std::unique_ptr<FlightCamera> makeCamera(const Study& study) = 0;
    // Path and image files (atomic writers). readPath and writePath run on a worker thread
    // (AppController's file jobs), at the same time as the other methods: keep them stateless.
    [[nodiscard]] virtual Path readPath(const std::filesystem::path& file) = 0;
    virtual void writePath(const std::filesystem::path& file, const Path& path) = 0;
    [[nodiscard]] virtual TransferFunction parseTransferFunction(const std::string& json) = 0;
    virtual void writePng(const std::filesystem::path& file, const std::vector<std::uint8_t>& rgba, int width,
                          int height) = 0;
};

// The real libraries (engine_backend.cpp).
[[nodiscard]] std::unique_ptr<Backend> engineBackend();

} // namespace vcnav::gui
