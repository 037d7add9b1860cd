#include "vtk_convert.hpp"

#include <vtkCellArray.h>
#include <vtkFlyingEdges3D.h>
#include <vtkFloatArray.h>
#include <vtkImageData.h>
#include <vtkPointData.h>
#include <vtkPoints.h>
#include <vtkPolyData.h>
#include <vtkPolyDataNormals.h>
#include <vtkShortArray.h>

#include <algorithm>
#include <cmath>

namespace vcnav::gui {

vtkSmartPointer<vtkImageData> toDisplayImage(const Volume& v) {
    const Grid& g = v.grid();
    auto img = vtkSmartPointer<vtkImageData>::New();
    std::array<int, 3> out = g.dims();
    glm::dvec3 spacing = g.spacingVec();
    for (int a = 0; a < 3; ++a) {
        if (g.axisUniform(a)) continue;
        const double ext = g.coord(a, g.dim(a) - 1);
        const double gap = std::max(g.minGap(a), ext / (4.0 * g.dim(a)));
        out[static_cast<std::size_t>(a)] = static_cast<int>(std::floor(ext / gap)) + 1;
        spacing[a] = ext / (out[static_cast<std::size_t>(a)] - 1);
    }
    img->SetDimensions(out[0], out[1], out[2]);
    img->SetSpacing(spacing.x, spacing.y, spacing.z);
    img->SetOrigin(0.0, 0.0, 0.0);
    auto arr = vtkSmartPointer<vtkShortArray>::New();
    arr->SetName("HU");
    if (out == g.dims()) {
        // Zero copy; save=1: VTK never frees the Study's memory.
        arr->SetArray(const_cast<short*>(v.data()), static_cast<vtkIdType>(v.size()), 1);
    } else {
        const std::size_t n = static_cast<std::size_t>(out[0]) * out[1] * out[2];
        arr->SetNumberOfValues(static_cast<vtkIdType>(n));
        std::array<std::vector<double>, 3> idx; // continuous source index per output line
        for (int a = 0; a < 3; ++a) {
            auto& l = idx[static_cast<std::size_t>(a)];
            l.resize(static_cast<std::size_t>(out[static_cast<std::size_t>(a)]));
            for (int i = 0; i < out[static_cast<std::size_t>(a)]; ++i)
                l[static_cast<std::size_t>(i)] = g.axisUniform(a) ? i : g.localToIndex(a, i * spacing[a]);
        }
        short* dst = arr->GetPointer(0);
#pragma omp parallel for schedule(static)
        for (int k = 0; k < out[2]; ++k)
            for (int j = 0; j < out[1]; ++j)
                for (int i = 0; i < out[0]; ++i) {
                    const glm::dvec3 s{idx[0][static_cast<std::size_t>(i)], idx[1][static_cast<std::size_t>(j)],
                                       idx[2][static_cast<std::size_t>(k)]};
                    dst[static_cast<std::size_t>(i) +
                        static_cast<std::size_t>(out[0]) *
                            (static_cast<std::size_t>(j) + static_cast<std::size_t>(out[1]) * static_cast<std::size_t>(k))] =
                        static_cast<short>(std::lround(sampleTrilinear(v, s)));
                }
    }
    img->GetPointData()->SetScalars(arr);
    return img;
}

vtkSmartPointer<vtkPolyData> lumenSurface(const Mask& lumen, int maxSide) {
    const Grid& g = lumen.grid();
    const auto& d = g.dims();
    const int side = *std::max_element(d.begin(), d.end());
    const int f = std::max(1, (side + maxSide - 1) / maxSide);
    // One voxel of zero padding on each side closes the surface where the lumen touches the
    // volume's border.
    std::array<int, 3> out{};
    for (int a = 0; a < 3; ++a) out[static_cast<std::size_t>(a)] = (d[static_cast<std::size_t>(a)] + f - 1) / f + 2;
    auto img = vtkSmartPointer<vtkImageData>::New();
    img->SetDimensions(out[0], out[1], out[2]);
    auto arr = vtkSmartPointer<vtkFloatArray>::New();
    arr->SetNumberOfValues(static_cast<vtkIdType>(out[0]) * out[1] * out[2]);
    float* dst = arr->GetPointer(0);
    std::fill_n(dst, arr->GetNumberOfValues(), 0.0f);
#pragma omp parallel for schedule(static)
    for (int K = 1; K < out[2] - 1; ++K)
        for (int J = 1; J < out[1] - 1; ++J)
            for (int I = 1; I < out[0] - 1; ++I) {
                int n = 0, sum = 0;
                for (int k = (K - 1) * f; k < std::min(d[2], K * f); ++k)
                    for (int j = (J - 1) * f; j < std::min(d[1], J * f); ++j)
                        for (int i = (I - 1) * f; i < std::min(d[0], I * f); ++i) {
                            sum += lumen.at(i, j, k) ? 1 : 0;
                            ++n;
                        }
                dst[static_cast<std::size_t>(I) +
                    static_cast<std::size_t>(out[0]) *
                        (static_cast<std::size_t>(J) + static_cast<std::size_t>(out[1]) * static_cast<std::size_t>(K))] =
                    n ? static_cast<float>(sum) / static_cast<float>(n) : 0.0f;
            }
    img->GetPointData()->SetScalars(arr);
    auto fe = vtkSmartPointer<vtkFlyingEdges3D>::New();
    fe->SetInputData(img);
    fe->SetValue(0, 0.5);
    fe->ComputeNormalsOff();
    fe->ComputeGradientsOff();
    fe->ComputeScalarsOff();
    fe->Update();
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    poly->DeepCopy(fe->GetOutput());
    // Block I (padded) covers source indices [(I-1) f, I f - 1]: its centre is (I-1) f + (f-1)/2.
    vtkPoints* pts = poly->GetPoints();
    if (pts) {
        for (vtkIdType p = 0; p < pts->GetNumberOfPoints(); ++p) {
            double x[3];
            pts->GetPoint(p, x);
            glm::dvec3 idx;
            for (int a = 0; a < 3; ++a) idx[a] = (x[a] - 1.0) * f + (f - 1) * 0.5;
            const glm::dvec3 local = g.indexToLocal(idx);
            pts->SetPoint(p, local.x, local.y, local.z);
        }
    }
    auto normals = vtkSmartPointer<vtkPolyDataNormals>::New();
    normals->SetInputData(poly);
    normals->SplittingOff();
    normals->ConsistencyOn();
    normals->Update();
    auto result = vtkSmartPointer<vtkPolyData>::New();
    result->DeepCopy(normals->GetOutput());
    return result;
}

vtkSmartPointer<vtkPolyData> pathPolyline(const Path& path, const Grid& grid, double breakAboveMm) {
    auto pts = vtkSmartPointer<vtkPoints>::New();
    auto lines = vtkSmartPointer<vtkCellArray>::New();
    const std::size_t n = path.frames.size();
    for (std::size_t first = 0; first < n;) {
        std::size_t last = first; // the piece [first, last]
        while (last + 1 < n &&
               glm::length(path.frames[last + 1].pose.eye - path.frames[last].pose.eye) <= breakAboveMm)
            ++last;
        if (last > first) {
            lines->InsertNextCell(static_cast<vtkIdType>(last - first + 1));
            for (std::size_t i = first; i <= last; ++i) {
                const glm::dvec3 l = grid.worldToLocal(path.frames[i].pose.eye);
                lines->InsertCellPoint(pts->InsertNextPoint(l.x, l.y, l.z));
            }
        }
        first = last + 1;
    }
    auto poly = vtkSmartPointer<vtkPolyData>::New();
    poly->SetPoints(pts);
    poly->SetLines(lines);
    return poly;
}

} // namespace vcnav::gui
