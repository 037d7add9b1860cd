#include "vtk_views.hpp"

#include "study.hpp"
#include "vtk_convert.hpp"

#include "vcnav/engine/centerline.hpp"

#include <QMouseEvent>
#include <vtkActor.h>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkCellPicker.h>
#include <vtkGenericOpenGLRenderWindow.h>
#include <vtkImageData.h>
#include <vtkImageProperty.h>
#include <vtkImageSlice.h>
#include <vtkImageSliceMapper.h>
#include <vtkInteractorStyleImage.h>
#include <vtkInteractorStyleTrackballCamera.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataMapper.h>
#include <vtkProperty.h>
#include <vtkRenderWindowInteractor.h>
#include <vtkRenderer.h>
#include <vtkSphereSource.h>

#include <algorithm>
#include <cmath>

namespace vcnav::gui {

VtkView::VtkView(QWidget* parent) : QVTKOpenGLNativeWidget(parent) {
    auto win = vtkSmartPointer<vtkGenericOpenGLRenderWindow>::New();
    setRenderWindow(win);
    auto ren = vtkSmartPointer<vtkRenderer>::New();
    ren->SetBackground(0.08, 0.08, 0.10);
    win->AddRenderer(ren);
    renderer_ = ren;
    repaint_.setSingleShot(true);
    repaint_.setInterval(40);
    connect(&repaint_, &QTimer::timeout, this, [this] {
        if (isVisible()) renderWindow()->Render();
    });
    setMinimumSize(160, 160);
}

void VtkView::scheduleRender() {
    if (!repaint_.isActive()) repaint_.start();
}

void VtkView::mousePressEvent(QMouseEvent* e) {
    pressPos_ = e->pos();
    QVTKOpenGLNativeWidget::mousePressEvent(e);
}

void VtkView::mouseReleaseEvent(QMouseEvent* e) {
    QVTKOpenGLNativeWidget::mouseReleaseEvent(e);
    if (e->button() == Qt::LeftButton && (e->pos() - pressPos_).manhattanLength() <= 4) {
        const double r = devicePixelRatioF();
        clickAt(e->pos().x() * r, (height() - 1 - e->pos().y()) * r);
    }
}

// ---------------------------------------------------------------------------------------------
namespace {
// Screen axes of each slice in the grid's local space. The slices are grid planes; their screen
// axes follow the radiological convention in patient (LPS) space and are mapped into the grid
// through its direction matrix, each snapped to the nearest grid axis in the slice plane:
// axial seen from the feet (patient's left on screen right, anterior up), coronal from the
// front (head up), sagittal from the patient's left (posterior on screen right). So a volume
// stored flipped (a NIfTI in RAS order, say) is shown the right way round.
glm::dvec3 snapToAxis(glm::dvec3 v, int normalAxis, glm::dvec3 fallback) {
    v[normalAxis] = 0.0;
    int best = -1;
    for (int a = 0; a < 3; ++a)
        if (a != normalAxis && (best < 0 || std::abs(v[a]) > std::abs(v[best]))) best = a;
    if (std::abs(v[best]) < 1e-6) return fallback;
    glm::dvec3 out{0.0};
    out[best] = v[best] > 0 ? 1.0 : -1.0;
    return out;
}

void sliceAxes(int axis, const glm::dmat3& direction, glm::dvec3* right, glm::dvec3* up) {
    glm::dvec3 r, u;
    switch (axis) {
    case 2: r = {1, 0, 0}, u = {0, -1, 0}; break;
    case 1: r = {1, 0, 0}, u = {0, 0, 1}; break;
    default: r = {0, 1, 0}, u = {0, 0, 1}; break;
    }
    const glm::dmat3 toLocal = glm::transpose(direction);
    *right = snapToAxis(toLocal * r, axis, r);
    *up = snapToAxis(toLocal * u, axis, u);
    if (glm::dot(*right, *up) != 0.0) { // both snapped onto one axis: keep the grid's own
        *right = r;
        *up = u;
    }
}
} // namespace

MprView::MprView(int axis, QWidget* parent) : VtkView(parent), axis_(axis) {
    auto style = vtkSmartPointer<vtkInteractorStyleImage>::New();
    interactor()->SetInteractorStyle(style);
    mapper_ = vtkSmartPointer<vtkImageSliceMapper>::New();
    mapper_->SetOrientation(axis_);
    slice_ = vtkSmartPointer<vtkImageSlice>::New();
    slice_->SetMapper(mapper_);
    // A CT colonography window: air black, soft tissue light grey, bone white.
    slice_->GetProperty()->SetColorWindow(1500.0);
    slice_->GetProperty()->SetColorLevel(-250.0);
    slice_->GetProperty()->SetInterpolationTypeToLinear();
    marker_ = vtkSmartPointer<vtkPolyData>::New();
    auto mm = vtkSmartPointer<vtkPolyDataMapper>::New();
    mm->SetInputData(marker_);
    markerActor_ = vtkSmartPointer<vtkActor>::New();
    markerActor_->SetMapper(mm);
    markerActor_->GetProperty()->SetColor(1.0, 0.85, 0.1);
    markerActor_->GetProperty()->SetLineWidth(2.0);
    markerActor_->GetProperty()->SetLighting(false);
}

void MprView::setStudy(std::shared_ptr<const Study> study, vtkSmartPointer<vtkImageData> image) {
    study_ = std::move(study);
    image_ = std::move(image);
    renderer_->RemoveAllViewProps();
    if (image_) {
        mapper_->SetInputData(image_);
        renderer_->AddViewProp(slice_);
        renderer_->AddActor(markerActor_);
        resetCamera();
    }
    scheduleRender();
}

void MprView::resetCamera() {
    glm::dvec3 right, up;
    sliceAxes(axis_, study_->ct.grid().direction(), &right, &up);
    const glm::dvec3 forward = glm::cross(up, right);
    double b[6];
    image_->GetBounds(b);
    const glm::dvec3 c{(b[0] + b[1]) / 2, (b[2] + b[3]) / 2, (b[4] + b[5]) / 2};
    const glm::dvec3 size{b[1] - b[0], b[3] - b[2], b[5] - b[4]};
    vtkCamera* cam = renderer_->GetActiveCamera();
    cam->ParallelProjectionOn();
    cam->SetFocalPoint(c.x, c.y, c.z);
    const glm::dvec3 pos = c - forward * (glm::length(size) + 100.0);
    cam->SetPosition(pos.x, pos.y, pos.z);
    cam->SetViewUp(up.x, up.y, up.z);
    cam->SetParallelScale(0.5 * std::max(glm::dot(glm::abs(up), size), glm::dot(glm::abs(right), size)) * 1.05);
    renderer_->ResetCameraClippingRange();
}

int MprView::sliceNumber() const { return mapper_->GetSliceNumber(); }

void MprView::setCamera(const CameraPose& pose, double fovDeg) {
    if (!study_ || !image_) return;
    const Grid& g = study_->ct.grid();
    const glm::dvec3 eye = g.worldToLocal(pose.eye);
    const glm::dvec3 fwd = glm::transpose(g.direction()) * pose.forward;
    double sp[3];
    image_->GetSpacing(sp);
    int dims[3];
    image_->GetDimensions(dims);
    const int k = std::clamp(static_cast<int>(std::lround(eye[axis_] / sp[axis_])), 0, dims[axis_] - 1);
    mapper_->SetSliceNumber(k);
    slicePos_ = k * sp[axis_];

    // The eye (a small cross), its view direction and the edges of the view cone, projected
    // into the slice plane and drawn just in front of it.
    glm::dvec3 right, up;
    sliceAxes(axis_, g.direction(), &right, &up);
    const glm::dvec3 towardViewer = -glm::cross(up, right);
    auto inPlane = [&](glm::dvec3 p) {
        p[axis_] = slicePos_;
        return p + towardViewer * 0.5;
    };
    double b[6];
    image_->GetBounds(b);
    const double len = 0.08 * std::max({b[1] - b[0], b[3] - b[2], b[5] - b[4]});
    glm::dvec3 f2 = fwd;
    f2[axis_] = 0.0;
    auto pts = vtkSmartPointer<vtkPoints>::New();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    auto seg = [&](glm::dvec3 a, glm::dvec3 c) {
        const auto pa = inPlane(a), pc = inPlane(c);
        const vtkIdType ia = pts->InsertNextPoint(pa.x, pa.y, pa.z);
        const vtkIdType ic = pts->InsertNextPoint(pc.x, pc.y, pc.z);
        const vtkIdType ids[2] = {ia, ic};
        lines->InsertNextCell(2, ids);
    };
    const double cross = 0.25 * len;
    seg(eye - right * cross, eye + right * cross);
    seg(eye - up * cross, eye + up * cross);
    if (glm::length(f2) > 1e-3) {
        f2 = glm::normalize(f2);
        seg(eye, eye + f2 * len);
        const glm::dvec3 side = glm::normalize(glm::cross(towardViewer, f2));
        const double h = std::tan(glm::radians(fovDeg / 2.0));
        seg(eye, eye + (f2 + side * h) * (0.7 * len));
        seg(eye, eye + (f2 - side * h) * (0.7 * len));
    }
    marker_->SetPoints(pts);
    marker_->SetLines(lines);
    marker_->Modified();
    renderer_->ResetCameraClippingRange();
    scheduleRender();
}

void MprView::clickAt(double x, double y) {
    if (!study_ || !image_) return;
    renderer_->SetDisplayPoint(x, y, 0.0);
    renderer_->DisplayToWorld();
    double w[4];
    renderer_->GetWorldPoint(w);
    if (w[3] == 0.0) return;
    glm::dvec3 p{w[0] / w[3], w[1] / w[3], w[2] / w[3]};
    p[axis_] = slicePos_;
    double b[6];
    image_->GetBounds(b);
    for (int a = 0; a < 3; ++a)
        if (p[a] < b[2 * a] || p[a] > b[2 * a + 1]) return; // outside the image
    emit clickedLocal(p);
}

// ---------------------------------------------------------------------------------------------
OverviewView::OverviewView(QWidget* parent) : VtkView(parent) {
    auto style = vtkSmartPointer<vtkInteractorStyleTrackballCamera>::New();
    interactor()->SetInteractorStyle(style);
    auto make = [](vtkPolyData* input, double r, double g, double b) {
        auto m = vtkSmartPointer<vtkPolyDataMapper>::New();
        if (input) m->SetInputData(input);
        auto a = vtkSmartPointer<vtkActor>::New();
        a->SetMapper(m);
        a->GetProperty()->SetColor(r, g, b);
        return a;
    };
    surface_ = make(nullptr, 0.85, 0.55, 0.50);
    surface_->GetProperty()->SetOpacity(0.35);
    centerline_ = make(nullptr, 0.2, 0.8, 1.0);
    centerline_->GetProperty()->SetLineWidth(2.0);
    centerline_->GetProperty()->SetLighting(false);
    centerline_->PickableOff();
    auto sphere = vtkSmartPointer<vtkSphereSource>::New();
    sphere->SetRadius(3.0);
    sphere->Update();
    auto sp = vtkSmartPointer<vtkPolyData>::New();
    sp->DeepCopy(sphere->GetOutput());
    eye_ = make(sp, 1.0, 0.85, 0.1);
    eye_->PickableOff();
    conePoly_ = vtkSmartPointer<vtkPolyData>::New();
    cone_ = make(conePoly_, 1.0, 0.85, 0.1);
    cone_->GetProperty()->SetOpacity(0.5);
    cone_->GetProperty()->SetLighting(false);
    cone_->PickableOff();
}

void OverviewView::setStudy(std::shared_ptr<const Study> study, vtkSmartPointer<vtkPolyData> surface) {
    study_ = std::move(study);
    renderer_->RemoveAllViewProps();
    if (!study_) {
        scheduleRender();
        return;
    }
    vtkPolyDataMapper::SafeDownCast(surface_->GetMapper())->SetInputData(surface);
    vtkPolyDataMapper::SafeDownCast(centerline_->GetMapper())
        ->SetInputData(pathPolyline(study_->pre.centerline, study_->ct.grid(),
                                    kCenterlineJumpVoxels * study_->ct.grid().maxVoxelWidth()));
    for (auto* a : {surface_.Get(), centerline_.Get(), eye_.Get(), cone_.Get()}) renderer_->AddActor(a);
    // Seen from the front (patient space -y is anterior), head (+z) up, mapped into the grid.
    const Grid& grid = study_->ct.grid();
    const glm::dvec3 ext = grid.extent();
    const glm::dmat3 toLocal = glm::transpose(grid.direction());
    const glm::dvec3 towardFront = toLocal * glm::dvec3(0, -1, 0), head = toLocal * glm::dvec3(0, 0, 1);
    vtkCamera* cam = renderer_->GetActiveCamera();
    const glm::dvec3 c = ext * 0.5, pos = c + towardFront * (3.0 * glm::length(ext));
    cam->SetFocalPoint(c.x, c.y, c.z);
    cam->SetPosition(pos.x, pos.y, pos.z);
    cam->SetViewUp(head.x, head.y, head.z);
    // Framed on the lumen's surface (the whole volume if it has none), not on every actor: the
    // eye's marker still stands at the grid's corner until the first pose arrives, and framing
    // that as well put a trachea small in a corner of the view (seen on the real chest CT).
    double b[6] = {0.0, ext.x, 0.0, ext.y, 0.0, ext.z};
    if (surface && surface->GetNumberOfPoints() > 0) surface->GetBounds(b);
    renderer_->ResetCamera(b);
    // The camera's markers in proportion to what is framed: a tenth of its diagonal, 5 to 25 mm
    // (the view pyramid's depth; 25 mm hid the stomach gas of a 20-slice series).
    const double diag = std::sqrt((b[1] - b[0]) * (b[1] - b[0]) + (b[3] - b[2]) * (b[3] - b[2]) + (b[5] - b[4]) * (b[5] - b[4]));
    markerMm_ = std::clamp(0.1 * diag, 5.0, 25.0);
    eye_->SetScale(markerMm_ / 25.0);
    scheduleRender();
}

void OverviewView::setCamera(const CameraPose& pose, double fovDeg) {
    if (!study_) return;
    const Grid& g = study_->ct.grid();
    const CameraPose p = pose.orthonormalized();
    const glm::dvec3 eye = g.worldToLocal(p.eye);
    const glm::dmat3 rt = glm::transpose(g.direction());
    const glm::dvec3 f = rt * p.forward, u = rt * p.up, r = glm::cross(f, u);
    eye_->SetPosition(eye.x, eye.y, eye.z);
    // The view pyramid, markerMm_ deep: four side triangles.
    const double depth = markerMm_, h = depth * std::tan(glm::radians(fovDeg / 2.0));
    auto pts = vtkSmartPointer<vtkPoints>::New();
    pts->InsertNextPoint(eye.x, eye.y, eye.z);
    for (auto [sx, sy] : {std::pair{-1, -1}, {1, -1}, {1, 1}, {-1, 1}}) {
        const glm::dvec3 c = eye + f * depth + r * (sx * h) + u * (sy * h);
        pts->InsertNextPoint(c.x, c.y, c.z);
    }
    auto tris = vtkSmartPointer<vtkCellArray>::New();
    for (vtkIdType i = 0; i < 4; ++i) {
        const vtkIdType ids[3] = {0, 1 + i, 1 + (i + 1) % 4};
        tris->InsertNextCell(3, ids);
    }
    conePoly_->SetPoints(pts);
    conePoly_->SetPolys(tris);
    conePoly_->Modified();
    renderer_->ResetCameraClippingRange();
    scheduleRender();
}

void OverviewView::clickAt(double x, double y) {
    if (!study_) return;
    auto picker = vtkSmartPointer<vtkCellPicker>::New();
    picker->SetTolerance(0.002);
    if (!picker->Pick(x, y, 0.0, renderer_)) return;
    double p[3];
    picker->GetPickPosition(p);
    emit clickedLocal({p[0], p[1], p[2]});
}

} // namespace vcnav::gui
