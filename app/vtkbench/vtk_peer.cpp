#include "vtkbench/vtk_peer.hpp"

#include "vcnav/engine/errors.hpp"

#include <X11/Xlib.h>
#include <vtkCamera.h>
#include <vtkColorTransferFunction.h>
#include <vtkFixedPointVolumeRayCastMapper.h>
#include <vtkImageData.h>
#include <vtkMatrix4x4.h>
#include <vtkNew.h>
#include <vtkPiecewiseFunction.h>
#include <vtkPointData.h>
#include <vtkRenderWindow.h>
#include <vtkRenderer.h>
#include <vtkShortArray.h>
#include <vtkSmartPointer.h>
#include <vtkUnsignedCharArray.h>
#include <vtkVolume.h>
#include <vtkVolumeProperty.h>

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdlib>
#include <limits>
#include <sstream>

namespace vcnav::vtkbench {

std::optional<std::string> unavailableReason() {
    const char* display = std::getenv("DISPLAY");
    if (display == nullptr || *display == '\0')
        return std::string("the vtk mode needs an X display (Debian's VTK 9.1 has no EGL/OSMesa "
                           "offscreen backend): run under `xvfb-run -a`");
    // VTK aborts the process when it cannot open the display, so try it here first.
    Display* dpy = XOpenDisplay(nullptr);
    if (dpy == nullptr)
        return "the vtk mode cannot open the X display '" + std::string(display) + "' (try `xvfb-run -a`)";
    XCloseDisplay(dpy);
    return std::nullopt;
}

namespace {

// vtkImageData holds a regular grid only. A rectilinear axis is resampled to its smallest gap
// (so no slice is lost), unless that would grow the volume more than 8-fold, then to its mean gap.
vtkSmartPointer<vtkImageData> toImageData(const Volume& volume, std::vector<std::string>& notes) {
    const Grid& g = volume.grid();
    std::array<int, 3> dims = g.dims();
    glm::dvec3 spacing = g.spacingVec();
    const bool rectilinear = g.kind() == GridKind::Rectilinear;
    if (rectilinear) {
        std::array<int, 3> fine = dims;
        glm::dvec3 fineSpacing = spacing;
        double growth = 1.0;
        for (int a = 0; a < 3; ++a) {
            if (g.axisUniform(a)) continue;
            const double extent = g.coord(a, g.dim(a) - 1) - g.coord(a, 0);
            fineSpacing[a] = g.minGap(a);
            fine[static_cast<std::size_t>(a)] = static_cast<int>(std::floor(extent / fineSpacing[a] + 1e-9)) + 1;
            growth *= static_cast<double>(fine[static_cast<std::size_t>(a)]) / g.dim(a);
        }
        std::ostringstream note;
        if (growth <= 8.0) {
            dims = fine;
            spacing = fineSpacing;
            note << "rectilinear grid resampled (trilinear) to its smallest gap per axis for VTK";
        } else {
            for (int a = 0; a < 3; ++a) {
                if (g.axisUniform(a)) continue;
                const double extent = g.coord(a, g.dim(a) - 1) - g.coord(a, 0);
                spacing[a] = g.spacing(a);
                dims[static_cast<std::size_t>(a)] = static_cast<int>(std::floor(extent / spacing[a] + 1e-9)) + 1;
            }
            note << "rectilinear grid resampled (trilinear) to its mean gap per axis for VTK "
                    "(the smallest gap would grow it "
                 << growth << "-fold)";
        }
        note << ": " << dims[0] << "x" << dims[1] << "x" << dims[2] << " voxels of " << spacing.x << " x "
             << spacing.y << " x " << spacing.z << " mm";
        notes.push_back(note.str());
    }

    vtkNew<vtkShortArray> scalars;
    const vtkIdType n = static_cast<vtkIdType>(dims[0]) * dims[1] * dims[2];
    scalars->SetNumberOfTuples(n);
    short* out = scalars->GetPointer(0);
    if (!rectilinear) {
        std::copy(volume.values().begin(), volume.values().end(), out);
    } else {
        vtkIdType idx = 0;
        for (int k = 0; k < dims[2]; ++k)
            for (int j = 0; j < dims[1]; ++j)
                for (int i = 0; i < dims[0]; ++i) {
                    const glm::dvec3 local(i * spacing.x, j * spacing.y, k * spacing.z);
                    const float v = sampleTrilinear(volume, g.localToIndex(local));
                    out[idx++] = static_cast<short>(std::lround(std::clamp(v, -32768.0f, 32767.0f)));
                }
    }
    scalars->SetName("HU");
    auto image = vtkSmartPointer<vtkImageData>::New();
    image->SetDimensions(dims[0], dims[1], dims[2]);
    image->SetSpacing(spacing.x, spacing.y, spacing.z);
    image->SetOrigin(0.0, 0.0, 0.0); // local space; origin and direction go into the prop's matrix
    image->GetPointData()->SetScalars(scalars);
    return image;
}

} // namespace

struct VtkPeer::Impl {
    PeerSettings settings;
    vtkSmartPointer<vtkImageData> image;
    vtkNew<vtkFixedPointVolumeRayCastMapper> mapper;
    vtkNew<vtkVolume> prop;
    vtkNew<vtkRenderer> renderer;
    vtkNew<vtkRenderWindow> window;
    std::array<glm::dvec3, 8> corners{}; // world corners of the volume box (clipping range)
    bool warm = false;
};

VtkPeer::VtkPeer(const Volume& volume, const TransferFunction& tf, const PeerSettings& settings)
    : impl_(std::make_unique<Impl>()) {
    if (auto why = unavailableReason()) throw InputError(*why);
    if (settings.width < 1 || settings.height < 1 || !(settings.stepMm > 0.0))
        throw InputError("vtk peer: image size and step must be positive");
    tf.validate();
    Impl& m = *impl_;
    m.settings = settings;
    m.image = toImageData(volume, notes_);

    vtkNew<vtkPiecewiseFunction> opacity;
    for (const auto& [hu, a] : tf.opacity) opacity->AddPoint(hu, a);
    vtkNew<vtkColorTransferFunction> color;
    for (const auto& [hu, c] : tf.color) color->AddRGBPoint(hu, c.r, c.g, c.b);
    vtkNew<vtkVolumeProperty> property;
    property->SetScalarOpacity(opacity);
    property->SetColor(color);
    // Opacity values are per opacity_unit_mm (DESIGN.md sec. 5); VTK corrects them to its
    // sample distance by the same rule, 1 - (1 - a)^(step / unit).
    property->SetScalarOpacityUnitDistance(tf.opacityUnitMm);
    property->SetInterpolationTypeToLinear();
    property->ShadeOn(); // gradient shading, like PRC, with the renderer's headlight
    property->IndependentComponentsOn();

    m.mapper->SetInputData(m.image);
    m.mapper->SetBlendModeToComposite();
    // Fixed quality: the step as the sample distance, one ray per pixel, nothing adapted to a
    // frame-rate target (VTK's default would coarsen both under an interactive time budget).
    m.mapper->AutoAdjustSampleDistancesOff();
    m.mapper->LockSampleDistanceToInputSpacingOff();
    m.mapper->SetSampleDistance(static_cast<float>(settings.stepMm));
    m.mapper->SetInteractiveSampleDistance(static_cast<float>(settings.stepMm));
    m.mapper->SetImageSampleDistance(1.0f);
    m.mapper->SetMinimumImageSampleDistance(1.0f);
    m.mapper->SetMaximumImageSampleDistance(1.0f);
    m.mapper->IntermixIntersectingGeometryOff();
    if (settings.threads > 0) m.mapper->SetNumberOfThreads(settings.threads);

    // world = origin + direction * local (DESIGN.md sec. 2): the prop's user matrix.
    const Grid& g = volume.grid();
    vtkNew<vtkMatrix4x4> placement;
    for (int r = 0; r < 3; ++r) {
        for (int c = 0; c < 3; ++c) placement->SetElement(r, c, g.direction()[c][r]); // glm: [column][row]
        placement->SetElement(r, 3, g.origin()[r]);
    }
    m.prop->SetMapper(m.mapper);
    m.prop->SetProperty(property);
    m.prop->SetUserMatrix(placement);

    const glm::dvec3 ext = g.extent();
    for (int c = 0; c < 8; ++c)
        m.corners[static_cast<std::size_t>(c)] =
            g.localToWorld({(c & 1) ? ext.x : 0.0, (c & 2) ? ext.y : 0.0, (c & 4) ? ext.z : 0.0});

    m.renderer->AddVolume(m.prop);
    m.renderer->SetBackground(0.0, 0.0, 0.0);
    m.window->SetOffScreenRendering(1);
    m.window->SetMultiSamples(0);
    m.window->SetSize(settings.width, settings.height);
    m.window->AddRenderer(m.renderer);
    // VTKKWRCHelper_CompositeColorAndCheckEarlyTermination (vtkFixedPointVolumeRayCastHelper.h)
    // stops a ray when its remaining opacity drops below 0xff / 0x7fff.
    notes_.push_back("VTK ends rays at a fixed accumulated opacity of 1 - 255/32767 = 0.992 and shades with "
                     "quantised precomputed gradient normals: time only, no pixel comparison");
}

VtkPeer::~VtkPeer() = default;

PeerTiming VtkPeer::render(const CameraPose& pose, double fovDeg) {
    Impl& m = *impl_;
    const CameraPose p = pose.orthonormalized();
    vtkCamera* cam = m.renderer->GetActiveCamera();
    cam->SetPosition(p.eye.x, p.eye.y, p.eye.z);
    const glm::dvec3 focal = p.eye + 100.0 * p.forward;
    cam->SetFocalPoint(focal.x, focal.y, focal.z);
    cam->SetViewUp(p.up.x, p.up.y, p.up.z);
    cam->UseHorizontalViewAngleOff(); // vertical field of view, as DESIGN.md sec. 3
    cam->SetViewAngle(fovDeg);
    // Rays start at the eye in vcnav; VTK starts them on the near plane, so keep it tiny. The
    // far plane lies beyond the farthest corner of the volume box.
    double far = 1.0;
    for (const auto& c : m.corners) far = std::max(far, glm::length(c - p.eye) + 1.0);
    cam->SetClippingRange(0.01, far);

    if (!m.warm) {
        m.window->Render();
        m.warm = true;
    }
    const auto t0 = std::chrono::steady_clock::now();
    m.window->Render();
    const auto t1 = std::chrono::steady_clock::now();
    PeerTiming out;
    out.mapperMs = m.mapper->GetTimeToDraw() * 1000.0;
    out.windowMs = std::chrono::duration<double, std::milli>(t1 - t0).count();
    return out;
}

std::vector<std::uint8_t> VtkPeer::lastImageRgba() const {
    const Impl& m = *impl_;
    const int w = m.settings.width, h = m.settings.height;
    vtkNew<vtkUnsignedCharArray> pixels;
    m.window->GetRGBACharPixelData(0, 0, w - 1, h - 1, 0, pixels);
    std::vector<std::uint8_t> out(static_cast<std::size_t>(w) * static_cast<std::size_t>(h) * 4u);
    if (pixels->GetNumberOfTuples() < static_cast<vtkIdType>(w) * h) return out;
    const unsigned char* src = pixels->GetPointer(0);
    for (int y = 0; y < h; ++y) // GL rows are bottom-up
        std::copy_n(src + static_cast<std::size_t>(h - 1 - y) * static_cast<std::size_t>(w) * 4u,
                    static_cast<std::size_t>(w) * 4u, out.begin() + static_cast<std::ptrdiff_t>(y) * w * 4);
    return out;
}

} // namespace vcnav::vtkbench
