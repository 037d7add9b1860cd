// 8-bit RGBA PNG, encoded here (zlib for the image data and the chunk CRCs) and written with
// writeFileAtomic. ITK's PNGImageIO, used before, ignored failed writes: on a full disk it
// returned with a truncated file, or corrupted the heap in libpng's error path.
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/volume_io.hpp"

#include <zlib.h>

#include <array>
#include <cstdlib>
#include <string>
#include <string_view>

namespace vcnav::io {
namespace fs = std::filesystem;

namespace {

void putBigEndian32(std::string& out, std::uint32_t v) {
    for (int shift = 24; shift >= 0; shift -= 8) out += static_cast<char>((v >> shift) & 0xffu);
}

// A chunk: length, type, data, CRC-32 of type and data (PNG spec sec. 5.3).
void putChunk(std::string& out, const char (&type)[5], std::string_view data) {
    putBigEndian32(out, static_cast<std::uint32_t>(data.size()));
    const std::size_t typeAt = out.size();
    out.append(type, 4);
    out.append(data);
    const auto* p = reinterpret_cast<const Bytef*>(out.data() + typeAt);
    putBigEndian32(out, static_cast<std::uint32_t>(::crc32(0L, p, static_cast<uInt>(4 + data.size()))));
}

int paeth(int a, int b, int c) { // PNG spec sec. 9.4
    const int p = a + b - c, pa = std::abs(p - a), pb = std::abs(p - b), pc = std::abs(p - c);
    return pa <= pb && pa <= pc ? a : (pb <= pc ? b : c);
}

// The filtered scanlines: per row the filter (None, Sub, Up, Average, Paeth) whose output has the
// smallest sum of absolute values as signed bytes, libpng's default heuristic.
std::string filteredRows(const std::vector<std::uint8_t>& rgba, int width, int height) {
    const std::size_t stride = static_cast<std::size_t>(width) * 4u;
    std::string out;
    out.reserve((stride + 1) * static_cast<std::size_t>(height));
    std::array<std::string, 5> candidate;
    for (auto& c : candidate) c.resize(stride);
    for (int y = 0; y < height; ++y) {
        const std::uint8_t* row = rgba.data() + static_cast<std::size_t>(y) * stride;
        const std::uint8_t* up = y > 0 ? row - stride : nullptr;
        std::array<long, 5> cost{};
        for (std::size_t i = 0; i < stride; ++i) {
            const int x = row[i], a = i >= 4 ? row[i - 4] : 0, b = up ? up[i] : 0, c = (up && i >= 4) ? up[i - 4] : 0;
            const std::array<int, 5> predicted{0, a, b, (a + b) / 2, paeth(a, b, c)};
            for (std::size_t f = 0; f < 5; ++f) {
                const auto v = static_cast<std::uint8_t>(x - predicted[f]);
                candidate[f][i] = static_cast<char>(v);
                cost[f] += v < 128 ? v : 256 - v;
            }
        }
        std::size_t best = 0;
        for (std::size_t f = 1; f < 5; ++f)
            if (cost[f] < cost[best]) best = f;
        out += static_cast<char>(best);
        out += candidate[best];
    }
    return out;
}

} // namespace

void writePng(const fs::path& path, const std::vector<std::uint8_t>& rgba, int width, int height) {
    if (width <= 0 || height <= 0 || width > 65535 || height > 65535 ||
        rgba.size() != static_cast<std::size_t>(width) * static_cast<std::size_t>(height) * 4u)
        throw FileError("cannot write " + path.string() + ": image size does not match its pixel count");
    const std::string raw = filteredRows(rgba, width, height);
    uLongf packedSize = ::compressBound(static_cast<uLong>(raw.size()));
    std::string packed(packedSize, '\0');
    if (::compress2(reinterpret_cast<Bytef*>(packed.data()), &packedSize, reinterpret_cast<const Bytef*>(raw.data()),
                    static_cast<uLong>(raw.size()), 6) != Z_OK)
        throw FileError("cannot write " + path.string() + ": zlib could not compress the image");
    packed.resize(packedSize);

    std::string ihdr;
    putBigEndian32(ihdr, static_cast<std::uint32_t>(width));
    putBigEndian32(ihdr, static_cast<std::uint32_t>(height));
    ihdr += std::string("\x08\x06\x00\x00\x00", 5); // 8 bits, RGBA, deflate, adaptive filters, no interlace
    std::string png("\x89PNG\r\n\x1a\n", 8);
    putChunk(png, "IHDR", ihdr);
    // Chunk lengths are below 2^31 (PNG spec sec. 5.3): large images take several IDAT chunks.
    constexpr std::size_t kMaxIdat = std::size_t{1} << 30;
    for (std::size_t at = 0; at < packed.size(); at += kMaxIdat)
        putChunk(png, "IDAT", std::string_view(packed).substr(at, kMaxIdat));
    putChunk(png, "IEND", {});
    writeFileAtomic(path, png);
}

} // namespace vcnav::io
