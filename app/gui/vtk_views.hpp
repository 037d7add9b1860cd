#pragma once
// The VTK views beside the endoluminal view: MPR slices through the camera and the 3-D
// overview of the colon. Thin: they show a study and a camera pose, and report clicks as
// points in the grid's local space (see vtk_convert.hpp), which the window turns into a
// camera move.
#include "vcnav/engine/path.hpp"

#include <QVTKOpenGLNativeWidget.h>
#include <QPoint>
#include <QTimer>
#include <glm/glm.hpp>
#include <memory>
#include <vtkSmartPointer.h>

class vtkActor;
class vtkImageData;
class vtkImageSlice;
class vtkImageSliceMapper;
class vtkPolyData;
class vtkRenderer;

namespace vcnav::gui {

struct Study;

// Shared by the views: repaints coalesced to at most one per 40 ms, and a click told apart
// from a drag (press and release within 4 pixels).
class VtkView : public QVTKOpenGLNativeWidget {
    Q_OBJECT
public:
    explicit VtkView(QWidget* parent = nullptr);
    void scheduleRender();
    [[nodiscard]] vtkRenderer* renderer() const { return renderer_; }

signals:
    void clickedLocal(glm::dvec3 local);

protected:
    void mousePressEvent(QMouseEvent* e) override;
    void mouseReleaseEvent(QMouseEvent* e) override;
    // A click at display coordinates (VTK convention: origin bottom-left, device pixels).
    virtual void clickAt(double x, double y) = 0;

    vtkRenderer* renderer_ = nullptr; // owned by the render window
    QTimer repaint_;
    QPoint pressPos_;
};

class MprView final : public VtkView {
    Q_OBJECT
public:
    // axis: the grid axis normal to the slice (2: axial, 1: coronal, 0: sagittal for a
    // standard axial CT).
    MprView(int axis, QWidget* parent = nullptr);
    void setStudy(std::shared_ptr<const Study> study, vtkSmartPointer<vtkImageData> image);
    void setCamera(const CameraPose& pose, double fovDeg);
    [[nodiscard]] int axis() const { return axis_; }
    [[nodiscard]] int sliceNumber() const;

protected:
    void clickAt(double x, double y) override;

private:
    void resetCamera();
    int axis_;
    std::shared_ptr<const Study> study_;
    vtkSmartPointer<vtkImageData> image_;
    vtkSmartPointer<vtkImageSliceMapper> mapper_;
    vtkSmartPointer<vtkImageSlice> slice_;
    vtkSmartPointer<vtkPolyData> marker_;
    vtkSmartPointer<vtkActor> markerActor_;
    double slicePos_ = 0.0; // local mm of the slice plane along axis_
};

class OverviewView final : public VtkView {
    Q_OBJECT
public:
    explicit OverviewView(QWidget* parent = nullptr);
    // surface: the lumen surface in local mm (computed once per study by the owner).
    void setStudy(std::shared_ptr<const Study> study, vtkSmartPointer<vtkPolyData> surface);
    void setCamera(const CameraPose& pose, double fovDeg);
    // The depth of the view pyramid drawn (mm): a tenth of the framed lumen's diagonal, 5 to 25.
    [[nodiscard]] double markerSizeMm() const { return markerMm_; }

protected:
    void clickAt(double x, double y) override;

private:
    std::shared_ptr<const Study> study_;
    vtkSmartPointer<vtkActor> surface_, centerline_, eye_, cone_;
    vtkSmartPointer<vtkPolyData> conePoly_;
    double markerMm_ = 25.0;
};

} // namespace vcnav::gui
