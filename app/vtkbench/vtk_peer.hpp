#pragma once
// The benchmark peer (DESIGN.md sec. 6): VTK's CPU ray caster, vtkFixedPointVolumeRayCastMapper,
// set up to render what vcnav's renderer renders: the same HU volume and grid placement, the
// same transfer function (opacity per the same unit distance), the same camera (eye, forward,
// up, vertical field of view), sample distance = step, image size and thread count.
//
// Only its time is comparable: VTK shades with quantised precomputed gradient normals and its
// own lighting, composites in fixed point and ends rays at its own opacity threshold (not
// configurable), so its pixels are not compared against PRC.
//
// No VTK header is included here; VTK is a private dependency of vcnav_vtkbench.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/transfer_function.hpp"
#include "vcnav/engine/volume.hpp"

#include <cstdint>
#include <memory>
#include <optional>
#include <string>
#include <vector>

namespace vcnav::vtkbench {

struct PeerSettings {
    int width = 256;
    int height = 256;
    double stepMm = 0.5; // the mapper's SampleDistance (world mm), never auto-adjusted
    int threads = 0;     // 0: VTK's default (one per core)
};

struct PeerTiming {
    double mapperMs = 0.0; // the mapper's own render time (vtkAbstractMapper::GetTimeToDraw)
    double windowMs = 0.0; // wall time of the whole vtkRenderWindow::Render() call
};

// Why the peer cannot run here (no X display), or nullopt when it can. VTK 9.1 as packaged by
// Debian 12 has neither EGL nor OSMesa, so its offscreen window still needs an X server: run
// under `xvfb-run -a` on a headless machine.
[[nodiscard]] std::optional<std::string> unavailableReason();

class VtkPeer {
public:
    // Copies the volume into VTK image data. A rectilinear grid (which vtkImageData cannot
    // represent) is resampled trilinearly to a regular grid with the smallest gap of each
    // rectilinear axis (see notes()). Throws InputError if unavailableReason() is set.
    VtkPeer(const Volume& volume, const TransferFunction& tf, const PeerSettings& settings);
    ~VtkPeer();
    VtkPeer(const VtkPeer&) = delete;
    VtkPeer& operator=(const VtkPeer&) = delete;

    // Renders one frame. The first call after construction also renders an untimed warm-up
    // frame, so that VTK's one-time work (gradient normals, space-leaping min-max tables) is
    // not counted, as vcnav's render field is computed once before its frames too.
    [[nodiscard]] PeerTiming render(const CameraPose& pose, double fovDeg);
    // The last frame's image, RGBA8, top row first (for inspection).
    [[nodiscard]] std::vector<std::uint8_t> lastImageRgba() const;
    // What differs from vcnav's set-up (resampling, fixed early termination).
    [[nodiscard]] const std::vector<std::string>& notes() const { return notes_; }

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
    std::vector<std::string> notes_;
};

} // namespace vcnav::vtkbench
