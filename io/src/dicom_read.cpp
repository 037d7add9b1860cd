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
#include "vcnav/io/dicom_assembly.hpp"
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
#include <optional>
#include <cerrno>
#include <cmath>
#include <cstdlib>
#include <cstring>
#include <csetjmp>
#include <csignal>
#include <fstream>
#include <functional>
#include <mutex>
#include <map>
#include <sstream>

namespace vcnav::io::detail {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kMaxFiles = 200000;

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
// The same walk guards GDCM: Debian's GDCM is built with assertions on, and a file cut inside
// its header makes gdcm::Reader abort the process; such a file never reaches GDCM.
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
        h.transferSyntax = ts;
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
                if (len != kUndefined) {
                    h.pixelValueOffset = static_cast<std::int64_t>(pos_);
                    h.pixelValueLength = len;
                }
            } else if (len != kUndefined && len < 65536 && pos_ + len <= size_) {
                capture(h, g, e, len);
            }
            if (!skip(len, 0)) return;
        }
        h.walked = true;
    }

private:
    static constexpr std::uint32_t kUndefined = 0xFFFFFFFFu;

    // The top-level header fields the reader uses, straight from the file (pos_ at the value).
    void capture(SliceHeader& h, std::uint16_t g, std::uint16_t e, std::uint32_t len) {
        const std::uint32_t t = static_cast<std::uint32_t>(g) << 16 | e;
        std::string* text = nullptr;
        std::string* us = nullptr;
        switch (t) {
        case 0x00080016: text = &h.sopClassUid; break;
        case 0x00080060: text = &h.modality; break;
        case 0x0020000D: text = &h.studyUid; break;
        case 0x0020000E: text = &h.seriesUid; break;
        case 0x00200011: text = &h.seriesNumber; break;
        case 0x0008103E: text = &h.seriesDescription; break;
        case 0x00200013: text = &h.instanceNumber; break;
        case 0x00200032: text = &h.imagePosition; break;
        case 0x00200037: text = &h.imageOrientation; break;
        case 0x00280030: text = &h.pixelSpacing; break;
        case 0x00180050: text = &h.sliceThickness; break;
        case 0x00185100: text = &h.patientPosition; break;
        case 0x00280008: text = &h.numberOfFrames; break;
        case 0x00281052: text = &h.rescaleIntercept; break;
        case 0x00281053: text = &h.rescaleSlope; break;
        case 0x00280010: us = &h.rows; break;
        case 0x00280011: us = &h.columns; break;
        case 0x00280002: us = &h.samplesPerPixel; break;
        case 0x00280100: us = &h.bitsAllocated; break;
        case 0x00280101: us = &h.bitsStored; break;
        case 0x00280102: us = &h.highBit; break;
        case 0x00280103: us = &h.pixelRepresentation; break;
        case 0x00280120: us = &h.pixelPadding; break;
        default: return;
        }
        std::string v(len, '\0');
        in_.clear();
        in_.seekg(static_cast<std::streamoff>(pos_));
        in_.read(v.data(), len);
        if (static_cast<std::uint32_t>(in_.gcount()) != len) return;
        if (text) {
            *text = trim(v);
        } else if (len == 2) {
            *us = std::to_string(u16(reinterpret_cast<const unsigned char*>(v.data()), little_));
        } else {
            *us = "invalid"; // a US value must be 2 bytes
        }
    }

    bool read(unsigned char* b, std::size_t n) {
        in_.clear();
        in_.seekg(static_cast<std::streamoff>(pos_));
        in_.read(reinterpret_cast<char*>(b), static_cast<std::streamsize>(n));
        if (static_cast<std::size_t>(in_.gcount()) != n) {
            truncated_ = true;
            return false;
        }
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
        if (!std::isupper(vr[0]) || !std::isupper(vr[1])) {
            // Not a VR: read it as implicit VR, as GDCM does with such files.
            pos_ -= 2;
            unsigned char b[4];
            if (!read(b, 4)) return false;
            len = u32(b, le);
            return true;
        }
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
            if (pos_ > size_) truncated_ = true;
            return pos_ <= size_;
        }
        if (depth > 32) {
            malformed_ = true;
            return false;
        }
        for (;;) { // items until the sequence delimiter (FFFE,E0DD)
            std::uint16_t g = 0, e = 0;
            unsigned char b[4];
            if (!tag(little_, g, e) || !read(b, 4)) return false;
            const std::uint32_t ilen = u32(b, little_);
            if (g == 0xFFFE && e == 0xE0DD) return true;
            if (g != 0xFFFE || e != 0xE000) {
                malformed_ = true;
                return false;
            }
            if (ilen != kUndefined) {
                pos_ += ilen;
                if (pos_ > size_) {
                    truncated_ = true;
                    return false;
                }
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

public:
    // True when an element's declared length runs past the end of the file.
    [[nodiscard]] bool truncated() const { return truncated_; }
    // True when the structure is not DICOM's (a sequence without items, nesting too deep).
    [[nodiscard]] bool malformed() const { return malformed_; }

private:
    bool truncated_ = false, malformed_ = false;
    std::ifstream in_;
    std::uint64_t pos_ = 0, size_ = 0;
    bool explicit_ = true, little_ = true;
};

bool hasDicmMagic(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    char b[132] = {};
    in.read(b, sizeof b);
    return in.gcount() == 132 && std::memcmp(b + 128, "DICM", 4) == 0;
}

std::optional<SliceHeader> readHeaderUnguarded(const fs::path& file) {
    if (!looksLikeDicom(file)) return std::nullopt;
    SliceHeader h;
    h.file = file.string();
    ElementWalker walker(file);
    walker.locate(h);
    if (walker.truncated() || walker.malformed()) {
        if (hasDicmMagic(file))
            throw DicomError(file.string() + (walker.truncated()
                                                  ? ": damaged DICOM file (an element runs past the end of the file: truncated?)"
                                                  : ": damaged DICOM file (malformed sequence structure)"));
        return std::nullopt;
    }
    if (h.walked) {
        // vcnav's walk read every field: GDCM never parses the header of such a file.
        if (h.rows.empty() && h.columns.empty()) return std::nullopt; // not an image
        return h;
    }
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
    h.patientPosition = str(0x0018, 0x5100);
    h.samplesPerPixel = str(0x0028, 0x0002);
    h.numberOfFrames = str(0x0028, 0x0008);
    h.bitsAllocated = str(0x0028, 0x0100);
    h.bitsStored = str(0x0028, 0x0101);
    h.highBit = str(0x0028, 0x0102);
    h.pixelRepresentation = str(0x0028, 0x0103);
    h.rescaleIntercept = str(0x0028, 0x1052);
    h.rescaleSlope = str(0x0028, 0x1053);
    h.pixelPadding = str(0x0028, 0x0120);
    return h;
}

std::string seriesLabel(const SeriesInfo& s) {
    std::ostringstream o;
    o << (s.uid.empty() ? std::string("(no series UID)") : s.uid) << " (" << (s.modality.empty() ? "?" : s.modality)
      << ", " << s.slices << " slices" << (s.description.empty() ? "" : ", \"" + s.description + "\"") << ")";
    return o.str();
}

} // namespace

// ---------------------------------------------------------------------------------------------

namespace {

// Decodes one slice's stored values and converts them to HU into dst (rows*columns values).
// Returns the number of values clamped to the int16 range.
struct PixelLayout {
    int alloc = 16, stored = 16, high = 15;
    bool isSigned = true;
    bool bigEndian = false;
};

void checkLayout(const SliceHeader& h, const PixelLayout& p) {
    if (!(p.alloc == 8 || p.alloc == 16 || p.alloc == 32) || p.stored < 1 || p.stored > p.alloc ||
        p.high < p.stored - 1 || p.high >= p.alloc)
        throw DicomError(h.file + ": unsupported pixel format (bits allocated " + std::to_string(p.alloc) + ", stored " +
                         std::to_string(p.stored) + ", high bit " + std::to_string(p.high) + ")");
}

// Stored values -> HU. Stored values sit in bits [high-stored+1, high] of each allocated word;
// the other bits may carry overlays or garbage and are masked off; signed values are
// sign-extended from bit 'high'. Returns the number of values clamped to the int16 range.
std::size_t storedToHu(const SliceHeader& h, const unsigned char* buf, std::size_t count, const PixelLayout& p,
                       std::int16_t* dst) {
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
    // The padding value as a stored value of this slice's signedness (vcnav's walk gives the
    // 16 bits unsigned, GDCM an SS value signed).
    std::optional<std::int64_t> padding;
    if (!h.pixelPadding.empty() && parseNumbers(h.pixelPadding, v) && v.size() == 1 && v[0] == std::floor(v[0]) &&
        v[0] >= -32768.0 && v[0] <= 65535.0) {
        auto pad = static_cast<std::int64_t>(v[0]);
        if (p.isSigned && pad > 32767) pad -= 65536;
        if (!p.isSigned && pad < 0) pad += 65536;
        padding = pad;
    }
    const int shift = p.high - p.stored + 1;
    const std::uint64_t mask = (1ull << p.stored) - 1;
    std::size_t clamped = 0;
    for (std::size_t i = 0; i < count; ++i) {
        std::uint32_t word = 0;
        if (p.alloc == 8) {
            word = buf[i];
        } else if (p.alloc == 16) {
            const unsigned char* q = buf + 2 * i;
            word = p.bigEndian ? (std::uint32_t(q[0]) << 8 | q[1]) : (std::uint32_t(q[1]) << 8 | q[0]);
        } else {
            const unsigned char* q = buf + 4 * i;
            word = p.bigEndian ? (std::uint32_t(q[0]) << 24 | std::uint32_t(q[1]) << 16 | std::uint32_t(q[2]) << 8 | q[3])
                               : (std::uint32_t(q[3]) << 24 | std::uint32_t(q[2]) << 16 | std::uint32_t(q[1]) << 8 | q[0]);
        }
        const std::uint64_t u = (static_cast<std::uint64_t>(word) >> shift) & mask;
        std::int64_t value = static_cast<std::int64_t>(u);
        if (p.isSigned && ((u >> (p.stored - 1)) & 1u)) value -= static_cast<std::int64_t>(1ull << p.stored);
        if (padding && value == *padding) { // outside the scanned field: the lowest HU, whatever the rescale
            dst[i] = -32768;
            ++clamped;
            continue;
        }
        const double hu = std::nearbyint(slope * static_cast<double>(value) + intercept);
        // Below the int16 range: padding (a Pixel Padding Value of -32768 with an intercept of
        // -1024 is common) and clamped to -32768, air. Above it: no CT value (the extended HU
        // scale ends at 30710): a rescale that lies, refused as MetaImage, raw and NIfTI are.
        if (!(hu <= 32767.0))
            throw DicomError(h.file + ": Rescale Slope " + (h.rescaleSlope.empty() ? "1" : h.rescaleSlope) +
                             " and Intercept " + (h.rescaleIntercept.empty() ? "0" : h.rescaleIntercept) + " give " +
                             formatDouble(slope * static_cast<double>(value) + intercept) +
                             " HU, which does not fit int16 HU (a lying header?)");
        if (hu < -32768.0) ++clamped;
        dst[i] = static_cast<std::int16_t>(std::clamp(hu, -32768.0, 32767.0));
    }
    return clamped;
}

bool isNativeSyntax(const std::string& ts) {
    return ts == "1.2.840.10008.1.2" || ts == "1.2.840.10008.1.2.1" || ts == "1.2.840.10008.1.2.2";
}

// Uncompressed pixel data, read straight from where the header walk found it.
std::size_t decodeNative(const SliceHeader& h, int rows, int columns, std::int16_t* dst) {
    if (!h.pixelDataPresent) throw DicomError(h.file + ": the slice has no pixel data (7FE0,0010)");
    if (h.pixelValueOffset < 0) throw DicomError(h.file + ": the pixel data has an undefined length in an uncompressed file");
    PixelLayout p;
    auto field = [&](const std::string& text, const char* name, int fallback) {
        return parseIntField(text, h, name, 0, 64, fallback, false);
    };
    p.alloc = field(h.bitsAllocated, "Bits Allocated (0028,0100)", 16);
    p.stored = field(h.bitsStored, "Bits Stored (0028,0101)", p.alloc);
    p.high = field(h.highBit, "High Bit (0028,0102)", p.stored - 1);
    p.isSigned = field(h.pixelRepresentation, "Pixel Representation (0028,0103)", 0) == 1;
    p.bigEndian = h.transferSyntax == "1.2.840.10008.1.2.2";
    checkLayout(h, p);
    const std::size_t count = static_cast<std::size_t>(rows) * static_cast<std::size_t>(columns);
    const std::size_t bytes = count * static_cast<std::size_t>(p.alloc / 8);
    if (static_cast<std::uint64_t>(h.pixelValueLength) < bytes)
        throw DicomError(h.file + ": the pixel data holds " + std::to_string(h.pixelValueLength) + " bytes, " +
                         std::to_string(bytes) + " are needed");
    std::vector<unsigned char> buf(bytes);
    std::ifstream in(h.file, std::ios::binary);
    in.seekg(static_cast<std::streamoff>(h.pixelValueOffset));
    in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(bytes));
    if (static_cast<std::size_t>(in.gcount()) != bytes)
        throw DicomError(h.file + ": the file ends inside the pixel data (truncated)");
    return storedToHu(h, buf.data(), count, p, dst);
}

// Compressed (encapsulated) pixel data and files the header walk could not follow: GDCM.
std::size_t decodeSliceUnguarded(const SliceHeader& h, int rows, int columns, std::int16_t* dst) {
    if (h.walked && isNativeSyntax(h.transferSyntax)) return decodeNative(h, rows, columns, dst);
    if (h.walked && !h.pixelDataPresent) throw DicomError(h.file + ": the slice has no pixel data (7FE0,0010)");
    gdcm::ImageReader reader;
    reader.SetFileName(h.file.c_str());
    if (!reader.Read()) throw DicomError(h.file + ": cannot read the image (pixel data missing or damaged)");
    const gdcm::DataSet& ds = reader.GetFile().GetDataSet();
    if (!ds.FindDataElement(gdcm::Tag(0x7fe0, 0x0010)))
        throw DicomError(h.file + ": the slice has no pixel data (7FE0,0010)");
    const gdcm::Image& image = reader.GetImage();
    const unsigned* dims = image.GetDimensions();
    if (dims[0] != static_cast<unsigned>(columns) || dims[1] != static_cast<unsigned>(rows))
        throw DicomError(h.file + ": the pixel data is " + std::to_string(dims[0]) + "x" + std::to_string(dims[1]) +
                         ", the header says " + std::to_string(columns) + "x" + std::to_string(rows));
    const gdcm::PixelFormat pf = image.GetPixelFormat();
    if (pf.GetSamplesPerPixel() != 1) throw DicomError(h.file + ": colour pixel data is not CT");
    PixelLayout p;
    p.alloc = pf.GetBitsAllocated();
    p.stored = pf.GetBitsStored();
    p.high = pf.GetHighBit();
    p.isSigned = pf.GetPixelRepresentation() == 1;
    checkLayout(h, p);
    const std::size_t count = static_cast<std::size_t>(rows) * static_cast<std::size_t>(columns);
    const std::size_t bytes = count * static_cast<std::size_t>(p.alloc / 8);
    const unsigned long len = image.GetBufferLength();
    if (len < bytes || len > 4 * bytes + 4096)
        throw DicomError(h.file + ": the decoded pixel data does not match " + std::to_string(rows) + "x" +
                         std::to_string(columns) + " pixels of " + std::to_string(p.alloc) + " bits");
    std::vector<unsigned char> buf(len);
    if (!image.GetBuffer(reinterpret_cast<char*>(buf.data())))
        throw DicomError(h.file + ": cannot decode the pixel data (transfer syntax " + h.transferSyntax + ")");
    return storedToHu(h, buf.data(), count, p, dst); // GDCM hands decoded values over in host byte order
}

// Debian's GDCM is built with assertions on: some malformed files make it call abort() (found
// by the corruption test in tests/io/test_dicom.cpp). While GDCM parses a file, SIGABRT jumps
// back here instead, and the file is reported as damaged. What GDCM had allocated then leaks,
// and no destructor of the abandoned frames runs; GDCM is not re-entered on the same objects.
// glibc's abort() releases its lock before raising the signal, so leaving the handler by
// siglongjmp leaves libc consistent. Calls are serialised: the handler is process-wide.
thread_local sigjmp_buf* tlsAbortJump = nullptr;
std::mutex gdcmMutex;

extern "C" void onGdcmAbort(int) {
    if (tlsAbortJump) siglongjmp(*tlsAbortJump, 1);
    std::signal(SIGABRT, SIG_DFL); // an abort elsewhere: keep its meaning
    std::raise(SIGABRT);
}

// Runs fn; false when GDCM aborted inside it. Exceptions from fn propagate.
bool runGuarded(const std::function<void()>& fn) {
    std::lock_guard<std::mutex> lock(gdcmMutex);
    struct sigaction act {}, old {};
    act.sa_handler = onGdcmAbort;
    sigemptyset(&act.sa_mask);
    act.sa_flags = SA_NODEFER;
    sigaction(SIGABRT, &act, &old);
    sigjmp_buf env;
    volatile bool ok = true;
    try {
        if (sigsetjmp(env, 1) == 0) {
            tlsAbortJump = &env;
            fn();
        } else {
            ok = false;
        }
    } catch (...) {
        tlsAbortJump = nullptr;
        sigaction(SIGABRT, &old, nullptr);
        throw;
    }
    tlsAbortJump = nullptr;
    sigaction(SIGABRT, &old, nullptr);
    return ok;
}

std::optional<SliceHeader> readHeader(const fs::path& file) {
    std::optional<SliceHeader> out;
    if (!runGuarded([&] { out = readHeaderUnguarded(file); })) {
        if (hasDicmMagic(file))
            throw DicomError(file.string() + ": damaged DICOM file (GDCM cannot parse its header)");
        return std::nullopt;
    }
    return out;
}

std::size_t decodeSlice(const SliceHeader& h, int rows, int columns, std::int16_t* dst) {
    std::size_t clamped = 0;
    if (!runGuarded([&] { clamped = decodeSliceUnguarded(h, rows, columns, dst); }))
        throw DicomError(h.file + ": damaged DICOM file (GDCM cannot decode its pixel data)");
    return clamped;
}

} // namespace

bool isDicomFile(const fs::path& file) { return hasDicmMagic(file); }

bool hasDicomExtension(const fs::path& file) {
    const std::string e = lowerExtension(file);
    return e == ".dcm" || e == ".dicom" || e == ".ima";
}

// One slice file given: the series it belongs to, from the files in its folder.
LoadedVolume loadDicomFile(const fs::path& file, const LoadOptions& options) {
    std::optional<SliceHeader> h;
    {
        StderrSilencer quiet;
        h = readHeader(file);
    }
    if (!h) throw DicomError(file.string() + ": a DICOM file, but not an image");
    LoadOptions opt = options;
    if (!opt.seriesUid && !h->seriesUid.empty()) opt.seriesUid = h->seriesUid;
    const fs::path dir = file.has_parent_path() ? file.parent_path() : fs::path(".");
    LoadedVolume out = loadDicomFolder(dir, opt);
    out.notes.push_back("loaded the series of " + file.filename().string() + " from its folder");
    return out;
}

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
    // Files that are named as DICOM files but are empty or lack the DICM magic: a slice of the
    // series that was cut to nothing or overwritten. Skipped like other files, the series would
    // load with a silent gap (a rectilinear z axis where a slice is missing), so they are an
    // error; files of any other name that are not DICOM are ignored (README.txt, thumbnails).
    std::vector<fs::path> damaged;
    {
        StderrSilencer quiet;
        for (const auto& f : files) {
            if (auto h = readHeader(f)) groups[groupKey(*h)].push_back(std::move(*h));
            else if (hasDicomExtension(f) && !hasDicmMagic(f)) damaged.push_back(f);
        }
    }
    if (!damaged.empty())
        throw DicomError(damaged.front().string() + ": named as a DICOM file but empty or not DICOM (truncated or damaged?)" +
                         (damaged.size() > 1 ? " and " + std::to_string(damaged.size() - 1) + " more such files" : std::string()) +
                         "; remove or replace it to load the folder");
    if (groups.empty())
        throw DicomError(dir.string() + ": no DICOM images found (" + std::to_string(files.size()) + " files looked at)");

    std::vector<std::pair<std::string, SeriesInfo>> infos;
    for (const auto& [key, sl] : groups) {
        SeriesInfo s;
        s.uid = sl.front().seriesUid;
        s.description = sl.front().seriesDescription;
        s.modality = sl.front().modality;
        s.patientPosition = sl.front().patientPosition;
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
    // The patient's position from the first slice along the normal; slices that disagree (no
    // scanner writes that, an edited series might) are named in a note.
    std::string position = slices[a.order.front()].patientPosition;
    for (const std::size_t q : a.order)
        if (slices[q].patientPosition != position) {
            a.notes.push_back("the slices disagree on Patient Position (" + position + ", " + slices[q].patientPosition +
                              "): the first slice's, " + (position.empty() ? "none" : position) + ", is used");
            break;
        }
    // Not a CT (an MR, a PET, chosen by --series or as the folder's only series): its values are
    // not Hounsfield units, which the segmentation's thresholds and the transfer functions
    // assume. Read all the same (a converted or secondary-capture CT may be labelled so), and said.
    if (!chosen->second.modality.empty() && chosen->second.modality != "CT")
        a.notes.push_back("the series is " + chosen->second.modality +
                          ", not CT: its values are read as Hounsfield units, which the segmentation and the "
                          "transfer functions assume");
    LoadedVolume out{Volume(grid), dir.string(), "dicom", chosen->second, {}, a.notes, position};
    out.series->patientPosition = position;
    for (const auto& e : infos)
        if (&e != chosen) out.otherSeries.push_back(e.second);
    const std::size_t sliceVoxels = static_cast<std::size_t>(a.rows) * static_cast<std::size_t>(a.columns);
    std::size_t clamped = 0;
    {
        StderrSilencer quiet;
        for (std::size_t k = 0; k < a.order.size(); ++k)
            clamped += decodeSlice(slices[a.order[k]], a.rows, a.columns, out.volume.data() + k * sliceVoxels);
    }
    if (clamped) out.notes.push_back(std::to_string(clamped) + " voxels below the int16 range (padding) were clamped to -32768");
    return out;
}

} // namespace vcnav::io::detail
