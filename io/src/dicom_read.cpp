// DICOM folders: discover every image series among any files (recursively; other files are
// ignored), group the slices, pick one, and assemble a volume from the slices' own geometry.
//
// Grouping: by Series Instance UID. Files without one (anonymisers remove it; see the data
// README's dicom-j2k) are grouped by Study Instance UID + Series Number + orientation + image
// size instead.
// Choice: the CT series with the most slices (any modality when there is no CT), unless
// LoadOptions::seriesUid names one.
// Order: by position along the slice normal n = row x column (IOP), never by instance number
// or file name. Geometry: origin = IPP of the first slice, direction columns = row, column, n
// (LPS, DICOM's patient space, which is also ITK's). Even gaps -> uniform z spacing; uneven
// gaps -> a rectilinear z axis with the exact positions (no resampling).
// Refused with a DicomError naming the problem: duplicate positions, mixed image sizes, pixel
// spacings or orientations within a series, gantry tilt (slice positions off the normal; not
// resampled), missing geometry, missing or undecodable pixel data, multi-frame and colour images.
#include "dicom_assembly.hpp"
#include "internal.hpp"
#include "vcnav/io/errors.hpp"

#include <gdcmDataElement.h>
#include <gdcmDataSet.h>
#include <gdcmFile.h>
#include <gdcmImage.h>
#include <gdcmImageReader.h>
#include <gdcmPixelFormat.h>
#include <gdcmReader.h>
#include <gdcmStringFilter.h>
#include <gdcmTag.h>
#include <gdcmTrace.h>

#include <algorithm>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <fstream>
#include <map>
#include <sstream>

namespace vcnav::io::detail {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxFiles = 200000;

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

// A cheap test before GDCM parses a file: the DICM magic after the 128-byte preamble, or a raw
// data set starting with a group 0002/0008 tag (old files without preamble).
bool looksLikeDicom(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    unsigned char b[132] = {};
    in.read(reinterpret_cast<char*>(b), sizeof b);
    const auto n = in.gcount();
    if (n >= 132 && std::memcmp(b + 128, "DICM", 4) == 0) return true;
    return n >= 8 && b[1] == 0x00 && (b[0] == 0x02 || b[0] == 0x08);
}

// Walks the top-level elements of a DICOM file to find where the Pixel Data value lies.
// GDCM pads a value that a truncated file cut short and reports success, so the reader checks
// the declared length against the file size itself. Native data only; encapsulated
// (compressed) data and deflated data sets are left to GDCM.
class ElementWalker {
public:
    explicit ElementWalker(const fs::path& file) : in_(file, std::ios::binary) {}

    void locate(SliceHeader& h) {
        std::error_code ec;
        const auto size = fs::file_size(h.file, ec);
        if (ec || !in_) return;
        size_ = static_cast<std::uint64_t>(size);
        h.fileSize = static_cast<std::int64_t>(size);
        char magic[4] = {};
        in_.seekg(128);
        in_.read(magic, 4);
        pos_ = (in_.gcount() == 4 && std::memcmp(magic, "DICM", 4) == 0) ? 132 : 0;
        in_.clear();
        // File meta information: always explicit VR little endian, group 0002.
        std::string ts = "1.2.840.10008.1.2.1";
        for (;;) {
            const std::uint64_t start = pos_;
            std::uint16_t g = 0, e = 0;
            if (!tag(true, g, e) || g != 0x0002) {
                pos_ = start;
                break;
            }
            std::uint32_t len = 0;
            if (!header(true, true, len)) return;
            if (e == 0x0010 && len < 128) {
                std::string v(len, '\0');
                in_.seekg(static_cast<std::streamoff>(pos_));
                in_.read(v.data(), len);
                ts = trim(v);
            }
            if (len == kUndefined) return;
            pos_ += len;
        }
        if (ts == "1.2.840.10008.1.2.1.99") return; // deflated
        explicit_ = ts != "1.2.840.10008.1.2";
        little_ = ts != "1.2.840.10008.1.2.2";
        while (pos_ + 8 <= size_) {
            std::uint16_t g = 0, e = 0;
            if (!tag(little_, g, e)) return;
            std::uint32_t len = 0;
            if (!header(explicit_, little_, len)) return;
            if (g == 0x7FE0 && e == 0x0010) {
                h.pixelDataPresent = true;
                if (len == kUndefined) return;
                h.pixelValueOffset = static_cast<std::int64_t>(pos_);
                h.pixelValueLength = len;
                return;
            }
            if (!skip(len, 0)) return;
        }
    }

private:
    static constexpr std::uint32_t kUndefined = 0xFFFFFFFFu;

    bool read(unsigned char* b, std::size_t n) {
        in_.clear();
        in_.seekg(static_cast<std::streamoff>(pos_));
        in_.read(reinterpret_cast<char*>(b), static_cast<std::streamsize>(n));
        if (static_cast<std::size_t>(in_.gcount()) != n) return false;
        pos_ += n;
        return true;
    }
    static std::uint16_t u16(const unsigned char* b, bool le) {
        return le ? static_cast<std::uint16_t>(b[0] | b[1] << 8) : static_cast<std::uint16_t>(b[1] | b[0] << 8);
    }
    static std::uint32_t u32(const unsigned char* b, bool le) {
        return le ? (std::uint32_t(b[0]) | std::uint32_t(b[1]) << 8 | std::uint32_t(b[2]) << 16 | std::uint32_t(b[3]) << 24)
                  : (std::uint32_t(b[3]) | std::uint32_t(b[2]) << 8 | std::uint32_t(b[1]) << 16 | std::uint32_t(b[0]) << 24);
    }
    bool tag(bool le, std::uint16_t& g, std::uint16_t& e) {
        unsigned char b[4];
        if (!read(b, 4)) return false;
        g = u16(b, le);
        e = u16(b + 2, le);
        return true;
    }
    // After the tag: VR (explicit) and length.
    bool header(bool ex, bool le, std::uint32_t& len) {
        if (!ex) {
            unsigned char b[4];
            if (!read(b, 4)) return false;
            len = u32(b, le);
            return true;
        }
        unsigned char vr[2];
        if (!read(vr, 2)) return false;
        static const char* longForms[] = {"OB", "OW", "OF", "SQ", "UT", "UN", "OD", "OL", "OV", "UC", "UR", "SV", "UV"};
        bool isLong = false;
        for (const char* l : longForms)
            if (vr[0] == l[0] && vr[1] == l[1]) isLong = true;
        if (isLong) {
            unsigned char b[6];
            if (!read(b, 6)) return false;
            len = u32(b + 2, le);
        } else {
            unsigned char b[2];
            if (!read(b, 2)) return false;
            len = u16(b, le);
        }
        return true;
    }
    // Skips a value; undefined length means a sequence of items up to its delimiter.
    bool skip(std::uint32_t len, int depth) {
        if (len != kUndefined) {
            pos_ += len;
            return pos_ <= size_;
        }
        if (depth > 32) return false;
        for (;;) { // items until the sequence delimiter (FFFE,E0DD)
            std::uint16_t g = 0, e = 0;
            unsigned char b[4];
            if (!tag(little_, g, e) || !read(b, 4)) return false;
            const std::uint32_t ilen = u32(b, little_);
            if (g == 0xFFFE && e == 0xE0DD) return true;
            if (g != 0xFFFE || e != 0xE000) return false;
            if (ilen != kUndefined) {
                pos_ += ilen;
                if (pos_ > size_) return false;
                continue;
            }
            for (;;) { // elements until the item delimiter (FFFE,E00D)
                if (!tag(little_, g, e)) return false;
                if (g == 0xFFFE && e == 0xE00D) {
                    if (!read(b, 4)) return false;
                    break;
                }
                std::uint32_t elen = 0;
                if (!header(explicit_, little_, elen) || !skip(elen, depth + 1)) return false;
            }
        }
    }

    std::ifstream in_;
    std::uint64_t pos_ = 0, size_ = 0;
    bool explicit_ = true, little_ = true;
};

std::optional<SliceHeader> readHeader(const fs::path& file) {
    if (!looksLikeDicom(file)) return std::nullopt;
    gdcm::Reader reader;
    reader.SetFileName(file.string().c_str());
    if (!reader.ReadUpToTag(gdcm::Tag(0x7fe0, 0x0010))) return std::nullopt;
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    gdcm::StringFilter sf;
    sf.SetFile(reader.GetFile());
    auto str = [&](std::uint16_t g, std::uint16_t e) -> std::string {
        const gdcm::Tag t(g, e);
        if (!ds.FindDataElement(t)) return {};
        const gdcm::DataElement& de = ds.GetDataElement(t);
        if (de.IsEmpty() || de.IsUndefinedLength() || !de.GetByteValue()) return {};
        return trim(sf.ToString(t));
    };
    SliceHeader h;
    h.file = file.string();
    h.rows = str(0x0028, 0x0010);
    h.columns = str(0x0028, 0x0011);
    if (h.rows.empty() && h.columns.empty()) return std::nullopt; // not an image (SR, RT, DICOMDIR...)
    h.sopClassUid = str(0x0008, 0x0016);
    h.modality = str(0x0008, 0x0060);
    h.studyUid = str(0x0020, 0x000D);
    h.seriesUid = str(0x0020, 0x000E);
    h.seriesNumber = str(0x0020, 0x0011);
    h.seriesDescription = str(0x0008, 0x103E);
    h.instanceNumber = str(0x0020, 0x0013);
    h.imagePosition = str(0x0020, 0x0032);
    h.imageOrientation = str(0x0020, 0x0037);
    h.pixelSpacing = str(0x0028, 0x0030);
    h.sliceThickness = str(0x0018, 0x0050);
    h.samplesPerPixel = str(0x0028, 0x0002);
    h.numberOfFrames = str(0x0028, 0x0008);
    h.bitsAllocated = str(0x0028, 0x0100);
    h.bitsStored = str(0x0028, 0x0101);
    h.highBit = str(0x0028, 0x0102);
    h.pixelRepresentation = str(0x0028, 0x0103);
    h.rescaleIntercept = str(0x0028, 0x1052);
    h.rescaleSlope = str(0x0028, 0x1053);
    ElementWalker(file).locate(h);
    return h;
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

std::string seriesLabel(const SeriesInfo& s) {
    std::ostringstream o;
    o << (s.uid.empty() ? std::string("(no series UID)") : s.uid) << " (" << (s.modality.empty() ? "?" : s.modality)
      << ", " << s.slices << " slices" << (s.description.empty() ? "" : ", \"" + s.description + "\"") << ")";
    return o.str();
}

} // namespace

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

// ---------------------------------------------------------------------------------------------

namespace {

// Decodes one slice's stored values and converts them to HU into dst (rows*columns values).
// Returns the number of values clamped to the int16 range.
std::size_t decodeSlice(const SliceHeader& h, int rows, int columns, std::int16_t* dst) {
    gdcm::ImageReader reader;
    reader.SetFileName(h.file.c_str());
    if (!reader.Read()) throw DicomError(h.file + ": cannot read the image (pixel data missing or damaged)");
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    if (!ds.FindDataElement(gdcm::Tag(0x7fe0, 0x0010)))
        throw DicomError(h.file + ": the slice has no pixel data (7FE0,0010)");
    if (h.pixelValueOffset >= 0 && h.fileSize >= 0 && h.pixelValueOffset + h.pixelValueLength > h.fileSize)
        throw DicomError(h.file + ": the file ends inside the pixel data (truncated)");
    // Native (uncompressed) pixel data must hold every pixel; GDCM would pad a short value.
    const gdcm::DataElement& pxde = ds.GetDataElement(gdcm::Tag(0x7fe0, 0x0010));
    const bool native = pxde.GetSequenceOfFragments() == nullptr;
    if (native) {
        const gdcm::ByteValue* bv = pxde.GetByteValue();
        if (!bv || bv->GetLength() == 0) throw DicomError(h.file + ": the slice has empty pixel data (7FE0,0010)");
        const std::uint64_t needBits = static_cast<std::uint64_t>(rows) * static_cast<std::uint64_t>(columns) *
                                       static_cast<std::uint64_t>(reader.GetImage().GetPixelFormat().GetBitsAllocated());
        if (static_cast<std::uint64_t>(bv->GetLength()) * 8u < needBits)
            throw DicomError(h.file + ": the pixel data holds " + std::to_string(bv->GetLength()) + " bytes, " +
                             std::to_string(needBits / 8u) + " are needed (truncated file?)");
    }
    const gdcm::Image& image = reader.GetImage();
    const unsigned* dims = image.GetDimensions();
    if (dims[0] != static_cast<unsigned>(columns) || dims[1] != static_cast<unsigned>(rows))
        throw DicomError(h.file + ": the pixel data is " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) +
                         ", the header says " + std::to_string(columns) + "x" + std::to_string(rows));
    const gdcm::PixelFormat pf = image.GetPixelFormat();
    if (pf.GetSamplesPerPixel() != 1) throw DicomError(h.file + ": colour pixel data is not CT");
    const int alloc = pf.GetBitsAllocated();
    const int stored = pf.GetBitsStored();
    const int high = pf.GetHighBit();
    const bool isSigned = pf.GetPixelRepresentation() == 1;
    if (!(alloc == 8 || alloc == 16 || alloc == 32) || stored < 1 || stored > alloc || high < stored - 1 || high >= alloc)
        throw DicomError(h.file + ": unsupported pixel format (bits allocated " + std::to_string(alloc) + ", stored " +
                         std::to_string(stored) + ", high bit " + std::to_string(high) + ")");
    const std::size_t count = static_cast<std::size_t>(rows) * static_cast<std::size_t>(columns);
    const std::size_t bytes = count * static_cast<std::size_t>(alloc / 8);
    const unsigned long len = image.GetBufferLength();
    if (len < bytes)
        throw DicomError(h.file + ": the pixel data is shorter than " + std::to_string(rows) + "x" +
                         std::to_string(columns) + " pixels of " + std::to_string(alloc) + " bits");
    std::vector<char> buf(len);
    if (!image.GetBuffer(buf.data())) throw DicomError(h.file + ": cannot decode the pixel data (" +
                                                       std::string(reader.GetFile().GetHeader().GetDataSetTransferSyntax().GetString() ? reader.GetFile().GetHeader().GetDataSetTransferSyntax().GetString() : "?") + ")");
    std::vector<double> v;
    double slope = 1.0, intercept = 0.0;
    if (!h.rescaleSlope.empty()) {
        if (!parseNumbers(h.rescaleSlope, v) || v.size() != 1 || v[0] == 0.0)
            throw DicomError(h.file + ": Rescale Slope '" + h.rescaleSlope + "' is not a valid number");
        slope = v[0];
    }
    if (!h.rescaleIntercept.empty()) {
        if (!parseNumbers(h.rescaleIntercept, v) || v.size() != 1)
            throw DicomError(h.file + ": Rescale Intercept '" + h.rescaleIntercept + "' is not a valid number");
        intercept = v[0];
    }
    // Stored values sit in bits [high-stored+1, high] of each allocated word; the other bits may
    // carry overlays or garbage and are masked off, signed values are sign-extended from bit 'high'.
    const int shift = high - stored + 1;
    const std::uint64_t mask = stored >= 64 ? ~0ull : ((1ull << stored) - 1);
    std::size_t clamped = 0;
    for (std::size_t i = 0; i < count; ++i) {
        std::uint32_t word = 0;
        if (alloc == 8) word = static_cast<unsigned char>(buf[i]);
        else if (alloc == 16) {
            std::uint16_t w;
            std::memcpy(&w, buf.data() + 2 * i, 2);
            word = w;
        } else std::memcpy(&word, buf.data() + 4 * i, 4);
        std::uint64_t u = (static_cast<std::uint64_t>(word) >> shift) & mask;
        std::int64_t value = static_cast<std::int64_t>(u);
        if (isSigned && stored < 64 && (u >> (stored - 1)) & 1u) value -= static_cast<std::int64_t>(1ull << stored);
        const double hu = std::nearbyint(slope * static_cast<double>(value) + intercept);
        if (hu < -32768.0 || hu > 32767.0) ++clamped;
        dst[i] = static_cast<std::int16_t>(std::clamp(hu, -32768.0, 32767.0));
    }
    return clamped;
}

} // namespace

LoadedVolume loadDicomFolder(const fs::path& dir, const LoadOptions& options) {
    gdcm::Trace::SetWarning(false);
    gdcm::Trace::SetError(false);
    gdcm::Trace::SetDebug(false);
    std::vector<fs::path> files;
    std::error_code ec;
    for (fs::recursive_directory_iterator it(dir, fs::directory_options::skip_permission_denied, ec), end;
         !ec && it != end; it.increment(ec)) {
        std::error_code ec2;
        if (!it->is_regular_file(ec2)) continue;
        files.push_back(it->path());
        if (files.size() > kMaxFiles)
            throw DicomError(dir.string() + ": more than " + std::to_string(kMaxFiles) + " files; point to the series folder");
    }
    if (ec) throw FileError("cannot read the folder " + dir.string() + ": " + ec.message());
    std::sort(files.begin(), files.end());

    std::map<std::string, std::vector<SliceHeader>> groups;
    {
        StderrSilencer quiet;
        for (const auto& f : files)
            if (auto h = readHeader(f)) groups[groupKey(*h)].push_back(std::move(*h));
    }
    if (groups.empty())
        throw DicomError(dir.string() + ": no DICOM images found (" + std::to_string(files.size()) + " files looked at)");

    std::vector<std::pair<std::string, SeriesInfo>> infos;
    for (const auto& [key, sl] : groups) {
        SeriesInfo s;
        s.uid = sl.front().seriesUid;
        s.description = sl.front().seriesDescription;
        s.modality = sl.front().modality;
        s.slices = static_cast<int>(sl.size());
        infos.emplace_back(key, s);
    }
    const std::pair<std::string, SeriesInfo>* chosen = nullptr;
    if (options.seriesUid) {
        for (const auto& e : infos)
            if (e.second.uid == *options.seriesUid) chosen = &e;
        if (!chosen) {
            std::string avail;
            for (const auto& e : infos) avail += (avail.empty() ? "" : ", ") + seriesLabel(e.second);
            throw DicomError(dir.string() + ": no series with UID " + *options.seriesUid + "; found " + avail);
        }
    } else {
        const bool anyCt = std::any_of(infos.begin(), infos.end(), [](const auto& e) { return e.second.modality == "CT"; });
        for (const auto& e : infos) {
            if (anyCt && e.second.modality != "CT") continue;
            if (!chosen || e.second.slices > chosen->second.slices) chosen = &e;
        }
    }

    const std::vector<SliceHeader>& slices = groups[chosen->first];
    AssembledSeries a;
    try {
        a = assembleSeries(slices);
    } catch (const DicomError& e) {
        throw DicomError(dir.string() + ": series " + seriesLabel(chosen->second) + ": " + e.what());
    }
    try {
        checkVolumeSize({a.columns, a.rows, static_cast<std::int64_t>(a.z.size())}, sizeof(std::int16_t));
    } catch (const InputError& e) {
        throw DicomError(dir.string() + ": " + e.what());
    }
    Grid grid;
    try {
        if (a.uniformZ || a.z.size() == 1) {
            const double sz = a.z.size() == 1 ? a.singleSliceThickness : a.z.back() / static_cast<double>(a.z.size() - 1);
            grid = Grid::uniform({a.columns, a.rows, static_cast<int>(a.z.size())}, {a.spacingX, a.spacingY, sz}, a.origin,
                                 a.direction);
        } else {
            std::vector<double> x(static_cast<std::size_t>(a.columns)), y(static_cast<std::size_t>(a.rows));
            for (std::size_t i = 0; i < x.size(); ++i) x[i] = static_cast<double>(i) * a.spacingX;
            for (std::size_t i = 0; i < y.size(); ++i) y[i] = static_cast<double>(i) * a.spacingY;
            grid = Grid::rectilinear({x, y, a.z}, a.origin, a.direction);
        }
    } catch (const InputError& e) {
        throw DicomError(dir.string() + ": " + e.what());
    }
    LoadedVolume out{Volume(grid), dir.string(), "dicom", chosen->second, {}, a.notes};
    for (const auto& e : infos)
        if (&e != chosen) out.otherSeries.push_back(e.second);
    const std::size_t sliceVoxels = static_cast<std::size_t>(a.rows) * static_cast<std::size_t>(a.columns);
    std::size_t clamped = 0;
    {
        StderrSilencer quiet;
        for (std::size_t k = 0; k < a.order.size(); ++k)
            clamped += decodeSlice(slices[a.order[k]], a.rows, a.columns, out.volume.data() + k * sliceVoxels);
    }
    if (clamped) out.notes.push_back(std::to_string(clamped) + " voxels outside the int16 range were clamped");
    return out;
}

} // namespace vcnav::io::detail
