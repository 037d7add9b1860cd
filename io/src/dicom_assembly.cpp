// DICOM series assembly from header strings (dicom_assembly.hpp): no file access and no GDCM,
// so that it is part of vcnav_io_formats and can be fuzzed (tests/fuzz/fuzz_dicom_assembly.cpp).
#include "vcnav/io/dicom_assembly.hpp"

#include "vcnav/io/errors.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>

namespace vcnav::io::detail {

std::string trim(std::string s) {
    while (!s.empty() && (std::isspace(static_cast<unsigned char>(s.back())) || s.back() == '\0')) s.pop_back();
    std::size_t b = 0;
    while (b < s.size() && std::isspace(static_cast<unsigned char>(s[b]))) ++b;
    return s.substr(b);
}

// Numbers of a DS/IS multi-value ("1.5\-2\3"); false when any is not a finite number.
bool parseNumbers(const std::string& text, std::vector<double>& out) {
    out.clear();
    std::size_t start = 0;
    const std::string t = trim(text);
    if (t.empty()) return false;
    while (start <= t.size()) {
        auto end = t.find('\\', start);
        if (end == std::string::npos) end = t.size();
        const std::string item = trim(t.substr(start, end - start));
        char* e = nullptr;
        errno = 0;
        const double v = std::strtod(item.c_str(), &e);
        if (item.empty() || e != item.c_str() + item.size() || errno == ERANGE || !std::isfinite(v)) return false;
        out.push_back(v);
        start = end + 1;
    }
    return true;
}

int parseIntField(const std::string& text, const SliceHeader& h, const char* name, int lo, int hi, int fallback,
                  bool required) {
    if (text.empty()) {
        if (required) throw DicomError(h.file + ": " + name + " is missing");
        return fallback;
    }
    std::vector<double> v;
    if (!parseNumbers(text, v) || v.size() != 1 || v[0] != std::floor(v[0]) || v[0] < lo || v[0] > hi)
        throw DicomError(h.file + ": " + name + " '" + text + "' is not a valid value");
    return static_cast<int>(v[0]);
}

std::vector<double> parseVector(const std::string& text, const SliceHeader& h, const char* name, std::size_t n) {
    std::vector<double> v;
    if (text.empty()) throw DicomError(h.file + ": " + name + " is missing");
    if (!parseNumbers(text, v) || v.size() != n)
        throw DicomError(h.file + ": " + name + " '" + text + "' must be " + std::to_string(n) + " finite numbers");
    return v;
}

// ---------------------------------------------------------------------------------------------
// Pure assembly: headers in, geometry and order out (no file access; a fuzz target).

std::string groupKey(const SliceHeader& h) {
    if (!h.seriesUid.empty()) return "uid:" + h.seriesUid;
    // No Series Instance UID: group by what a series shares. Orientation rounded so that
    // printing noise does not split a series.
    std::string iop;
    std::vector<double> v;
    if (parseNumbers(h.imageOrientation, v))
        for (double x : v) {
            char b[32];
            std::snprintf(b, sizeof b, "%.3f,", x + 0.0);
            iop += b;
        }
    return "nouid:" + h.studyUid + "|" + h.seriesNumber + "|" + iop + "|" + h.rows + "x" + h.columns;
}

AssembledSeries assembleSeries(const std::vector<SliceHeader>& slices) {
    if (slices.empty()) throw DicomError("the series has no slices");
    AssembledSeries out;
    const SliceHeader& h0 = slices.front();
    out.rows = parseIntField(h0.rows, h0, "Rows (0028,0010)", 1, 65535, 0, true);
    out.columns = parseIntField(h0.columns, h0, "Columns (0028,0011)", 1, 65535, 0, true);
    const std::vector<double> iop0 = parseVector(h0.imageOrientation, h0, "Image Orientation (Patient) (0020,0037)", 6);
    glm::dvec3 row(iop0[0], iop0[1], iop0[2]), col(iop0[3], iop0[4], iop0[5]);
    if (glm::length(row) < 0.5 || glm::length(col) < 0.5 || glm::length(row) > 1.5 || glm::length(col) > 1.5)
        throw DicomError(h0.file + ": Image Orientation (Patient) does not hold unit vectors");
    row = glm::normalize(row);
    col = glm::normalize(col);
    if (std::abs(glm::dot(row, col)) > 1e-3)
        throw DicomError(h0.file + ": Image Orientation (Patient) row and column directions are not perpendicular");
    // Re-orthogonalise the column against the row (printing noise), so the direction is orthonormal.
    col = glm::normalize(col - glm::dot(col, row) * row);
    const glm::dvec3 normal = glm::cross(row, col);
    std::vector<double> ps = {1.0, 1.0};
    if (h0.pixelSpacing.empty()) {
        out.notes.push_back("no Pixel Spacing (0028,0030): assumed 1 mm");
    } else {
        ps = parseVector(h0.pixelSpacing, h0, "Pixel Spacing (0028,0030)", 2);
        if (!(ps[0] > 0.0 && ps[1] > 0.0)) throw DicomError(h0.file + ": Pixel Spacing must be positive");
    }

    struct Pos {
        std::size_t index;
        glm::dvec3 ipp;
        double d;
    };
    std::vector<Pos> pos;
    pos.reserve(slices.size());
    for (std::size_t i = 0; i < slices.size(); ++i) {
        const SliceHeader& h = slices[i];
        const int r = parseIntField(h.rows, h, "Rows (0028,0010)", 1, 65535, 0, true);
        const int c = parseIntField(h.columns, h, "Columns (0028,0011)", 1, 65535, 0, true);
        if (r != out.rows || c != out.columns)
            throw DicomError("mixed image sizes in the series: " + std::to_string(out.columns) + "x" +
                             std::to_string(out.rows) + " in " + h0.file + ", " + std::to_string(c) + "x" +
                             std::to_string(r) + " in " + h.file);
        const auto iop = parseVector(h.imageOrientation, h, "Image Orientation (Patient) (0020,0037)", 6);
        for (int k = 0; k < 6; ++k)
            if (std::abs(iop[static_cast<std::size_t>(k)] - iop0[static_cast<std::size_t>(k)]) > 1e-4)
                throw DicomError("mixed orientations in the series: " + h0.file + " and " + h.file +
                                 " have different Image Orientation (Patient)");
        if (!h.pixelSpacing.empty() || !h0.pixelSpacing.empty()) {
            const auto p = h.pixelSpacing.empty() ? std::vector<double>{-1, -1}
                                                  : parseVector(h.pixelSpacing, h, "Pixel Spacing (0028,0030)", 2);
            if (std::abs(p[0] - ps[0]) > 1e-4 * ps[0] || std::abs(p[1] - ps[1]) > 1e-4 * ps[1])
                throw DicomError("mixed pixel spacings in the series: " + h0.file + " and " + h.file);
        }
        const int frames = parseIntField(h.numberOfFrames, h, "Number of Frames (0028,0008)", 1, 1 << 20, 1, false);
        if (frames != 1)
            throw DicomError(h.file + ": multi-frame images (" + std::to_string(frames) +
                             " frames in one file) are not supported; export the series as single-frame slices");
        const int spp = parseIntField(h.samplesPerPixel, h, "Samples per Pixel (0028,0002)", 1, 4, 1, false);
        if (spp != 1) throw DicomError(h.file + ": colour images (" + std::to_string(spp) + " samples per pixel) are not CT");
        const auto ipp = parseVector(h.imagePosition, h, "Image Position (Patient) (0020,0032)", 3);
        const glm::dvec3 p(ipp[0], ipp[1], ipp[2]);
        pos.push_back({i, p, glm::dot(p, normal)});
    }
    std::stable_sort(pos.begin(), pos.end(), [](const Pos& a, const Pos& b) { return a.d < b.d; });
    for (std::size_t i = 1; i < pos.size(); ++i)
        if (pos[i].d - pos[i - 1].d < 1e-3) {
            char b[64];
            std::snprintf(b, sizeof b, "%.3f", pos[i].d);
            throw DicomError(std::string("duplicate slice position (") + b + " mm along the slice normal) in " +
                             slices[pos[i - 1].index].file + " and " + slices[pos[i].index].file);
        }
    // Gantry tilt (or a sheared series): the slice origins must lie on the line through the first
    // one along the normal. Tolerance: printing noise, well below a tenth of a pixel.
    const double tol = std::max(0.01, 0.05 * std::min(ps[0], ps[1]));
    for (std::size_t i = 1; i < pos.size(); ++i) {
        const glm::dvec3 off = (pos[i].ipp - pos[0].ipp) - normal * (pos[i].d - pos[0].d);
        const double o = glm::length(off);
        if (o > tol) {
            const double deg = std::atan2(o, pos[i].d - pos[0].d) * 180.0 / M_PI;
            char b[160];
            std::snprintf(b, sizeof b,
                          "gantry tilt or sheared series: slice positions are %.2f mm off the slice normal at "
                          "slice %zu (about %.1f deg); tilted series are not supported",
                          o, i, deg);
            throw DicomError(b);
        }
    }
    out.order.reserve(pos.size());
    for (const auto& p : pos) out.order.push_back(p.index);
    out.origin = pos[0].ipp;
    out.direction = glm::dmat3(row, col, normal);
    out.spacingX = ps[1]; // DICOM Pixel Spacing: between rows (along a column) first, then between columns
    out.spacingY = ps[0];
    out.z.reserve(pos.size());
    for (const auto& p : pos) out.z.push_back(p.d - pos[0].d);
    if (pos.size() == 1) {
        double t = 1.0;
        std::vector<double> v;
        if (parseNumbers(slices[pos[0].index].sliceThickness, v) && v.size() == 1 && v[0] > 0.0) t = v[0];
        out.z = {0.0};
        out.singleSliceThickness = t;
    } else {
        // Even gaps (every position within 0.01 mm of the uniform fit) -> uniform spacing.
        const double step = out.z.back() / static_cast<double>(out.z.size() - 1);
        double dev = 0.0;
        double gmin = 1e300, gmax = 0.0;
        for (std::size_t i = 0; i < out.z.size(); ++i) {
            dev = std::max(dev, std::abs(out.z[i] - step * static_cast<double>(i)));
            if (i) {
                gmin = std::min(gmin, out.z[i] - out.z[i - 1]);
                gmax = std::max(gmax, out.z[i] - out.z[i - 1]);
            }
        }
        out.uniformZ = dev <= 0.01;
        if (out.uniformZ) {
            for (std::size_t i = 0; i < out.z.size(); ++i) out.z[i] = step * static_cast<double>(i);
        } else {
            char b[160];
            std::snprintf(b, sizeof b, "uneven slice gaps (%.3f to %.3f mm): the z axis is rectilinear with the exact positions",
                          gmin, gmax);
            out.notes.push_back(b);
        }
    }
    return out;
}

} // namespace vcnav::io::detail
