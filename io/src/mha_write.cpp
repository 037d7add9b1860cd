// MetaImage (.mha) writers. The header is written here rather than through ITK so that the
// rectilinear coordinates travel in an extra field (internal.hpp) and the voxels are streamed
// straight from the caller's buffer without a copy into an itk::Image.
#include "internal.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/errors.hpp"

#include <cmath>
#include <cstdio>
#include <cstring>
#include <sstream>

namespace vcnav::io {
namespace fs = std::filesystem;

namespace detail {
std::string formatDouble(double v) {
    char buf[64];
    std::snprintf(buf, sizeof buf, "%.17g", v);
    return buf;
}
} // namespace detail

namespace {

template <class T> const char* metaType();
template <> const char* metaType<std::int16_t>() { return "MET_SHORT"; }
template <> const char* metaType<std::uint8_t>() { return "MET_UCHAR"; }
template <> const char* metaType<float>() { return "MET_FLOAT"; }

// Little-endian hosts only (x86-64, aarch64): MetaImage data is written as BinaryDataByteOrderMSB
// False. The header and the voxels straight from the caller's buffer, through writeFileAtomic's
// checked writes (every write, fsync and close checked: a full disk that delayed allocation
// reports only at fsync is an error too).
void writeHeaderAndData(const fs::path& path, const std::string& header, const void* data, std::size_t bytes) {
    writeFileAtomic(path, {std::string_view(header), std::string_view(static_cast<const char*>(data), bytes)});
}

template <class T> void writeImage3(const fs::path& path, const Image3<T>& img) {
    const Grid& g = img.grid();
    if (img.empty() || img.size() != g.voxelCount())
        throw FileError("cannot write " + path.string() + ": the image is empty");
    std::ostringstream h;
    h << "ObjectType = Image\nNDims = 3\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
         "CompressedData = False\nTransformMatrix =";
    // MetaImage lists the direction of axis 0 first, then axis 1, then axis 2 (ITK's
    // MetaImageIO: TransformMatrix[i*3+j] = GetDirection(i)[j]); glm stores columns, the same order.
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r) h << ' ' << detail::formatDouble(g.direction()[c][r]);
    h << "\nOffset =";
    for (int a = 0; a < 3; ++a) h << ' ' << detail::formatDouble(g.origin()[a]);
    h << "\nCenterOfRotation = 0 0 0\nAnatomicalOrientation = RAI\nElementSpacing =";
    for (int a = 0; a < 3; ++a) h << ' ' << detail::formatDouble(g.spacing(a));
    h << "\nDimSize = " << g.dim(0) << ' ' << g.dim(1) << ' ' << g.dim(2) << '\n';
    for (int a = 0; a < 3; ++a) {
        if (g.axisUniform(a)) continue;
        h << detail::rectilinearFieldName(a) << " =";
        for (double c : g.coords(a)) h << ' ' << detail::formatDouble(c);
        h << '\n';
    }
    h << "ElementType = " << metaType<T>() << "\nElementDataFile = LOCAL\n";
    const std::string header = h.str();
    writeHeaderAndData(path, header, img.data(), img.size() * sizeof(T));
}

} // namespace

void writeMha(const fs::path& path, const Volume& volume) { writeImage3(path, volume); }
void writeMha(const fs::path& path, const Mask& mask) { writeImage3(path, mask); }
void writeMha(const fs::path& path, const FloatField& field) { writeImage3(path, field); }

void writeMha2D(const fs::path& path, const std::vector<float>& pixels, int width, int height) {
    if (width <= 0 || height <= 0 ||
        pixels.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height))
        throw FileError("cannot write " + path.string() + ": image size does not match its pixel count");
    std::ostringstream h;
    h << "ObjectType = Image\nNDims = 2\nBinaryData = True\nBinaryDataByteOrderMSB = False\n"
         "CompressedData = False\nTransformMatrix = 1 0 0 1\nOffset = 0 0\nCenterOfRotation = 0 0\n"
         "ElementSpacing = 1 1\nDimSize = "
      << width << ' ' << height << "\nElementType = MET_FLOAT\nElementDataFile = LOCAL\n";
    const std::string header = h.str();
    writeHeaderAndData(path, header, pixels.data(), pixels.size() * sizeof(float));
}

} // namespace vcnav::io
