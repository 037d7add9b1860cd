// Checks of NIfTI files and compressed MetaImage data made before ITK reads them (see
// internal.hpp). Why: ITK's readers take some damage silently or fatally. Measured with the
// corrupted files of a bad-input audit (2026-12-21): niftilib fills a truncated .nii or a
// truncated or corrupted .nii.gz with zeros (exit 0, wrong voxels), ITK aborts the process
// (vnl_svd's assertion) on a NaN or infinite sform, NaN voxels of a float NIfTI came back as
// 0 HU, and MetaIO handed back uninitialised memory for CompressedData = True over data that
// is not a zlib stream. Every case now ends in a FormatError naming the file and the field.
#include "internal.hpp"
#include "vcnav/io/errors.hpp"

#include <zlib.h>

#include <algorithm>
#include <bit>
#include <cctype>
#include <cmath>
#include <cstring>
#include <fstream>
#include <functional>
#include <limits>
#include <sstream>
#include <vector>

namespace vcnav::io::detail {
namespace fs = std::filesystem;

namespace {

constexpr std::size_t kChunk = 1u << 20;

// Calls sink(bytes, n) with the file's bytes from `offset` on, in chunks: inflated when the
// bytes are a gzip (or, with zlibToo, a zlib) stream, as they are. Returns the byte count
// handed over. Concatenated gzip members are read one after another, as gzread does; bytes
// after the last member that do not start another one are ignored (gzread ignores them too).
// A stream that ends early or fails its check (CRC-32, Adler-32, the length) is a FormatError.
std::uint64_t streamBytes(const fs::path& path, std::uint64_t offset, bool inflateIt, bool zlibToo,
                          const std::function<void(const unsigned char*, std::size_t)>& sink) {
    std::ifstream in(path, std::ios::binary);
    if (!in) throw FileError("cannot read " + path.string());
    in.seekg(static_cast<std::streamoff>(offset));
    if (!in) throw FormatError(path.string() + ": the voxel data starts past the end of the file");
    std::vector<unsigned char> inBuf(kChunk), outBuf(kChunk);
    std::uint64_t total = 0;
    auto readSome = [&]() -> std::size_t {
        in.read(reinterpret_cast<char*>(inBuf.data()), static_cast<std::streamsize>(inBuf.size()));
        return static_cast<std::size_t>(in.gcount());
    };
    if (!inflateIt) {
        for (std::size_t n; (n = readSome()) > 0;) {
            sink(inBuf.data(), n);
            total += n;
        }
        return total;
    }
    z_stream z{};
    // 32 + 15: a zlib or gzip header, detected (MetaIO inflates with the same); 16 + 15: gzip only.
    if (inflateInit2(&z, zlibToo ? 32 + MAX_WBITS : 16 + MAX_WBITS) != Z_OK)
        throw std::runtime_error("zlib: inflateInit2 failed");
    struct End {
        z_stream* z;
        ~End() { inflateEnd(z); }
    } end{&z};
    bool ended = false; // the current member reached its end (and passed its check)
    bool eof = false;
    // More of the file behind the z.avail_in bytes not yet consumed (moved to the buffer's start).
    auto refill = [&] {
        if (z.avail_in > 0) std::memmove(inBuf.data(), z.next_in, z.avail_in);
        in.read(reinterpret_cast<char*>(inBuf.data()) + z.avail_in, static_cast<std::streamsize>(inBuf.size() - z.avail_in));
        const auto n = static_cast<std::size_t>(in.gcount());
        eof = n == 0;
        z.next_in = inBuf.data();
        z.avail_in += static_cast<uInt>(n);
    };
    for (;;) {
        if (z.avail_in == 0 && !eof) refill();
        if (z.avail_in == 0 && eof) break;
        if (ended) {
            // Another member follows only if the next two bytes are gzip's magic.
            if (z.avail_in < 2 && !eof) {
                refill();
                continue;
            }
            if (z.avail_in < 2 || z.next_in[0] != 0x1f || z.next_in[1] != 0x8b) break;
            inflateReset(&z);
            ended = false;
        }
        z.next_out = outBuf.data();
        z.avail_out = static_cast<uInt>(outBuf.size());
        const int rc = inflate(&z, Z_NO_FLUSH);
        const std::size_t got = outBuf.size() - z.avail_out;
        if (got > 0) {
            sink(outBuf.data(), got);
            total += got;
        }
        if (rc == Z_STREAM_END) {
            ended = true;
            continue;
        }
        if (rc == Z_BUF_ERROR && z.avail_in == 0 && eof) break; // input ran out mid-stream
        if (rc != Z_OK && rc != Z_BUF_ERROR)
            throw FormatError(path.string() + ": the compressed data is damaged (zlib: " +
                              (z.msg ? std::string(z.msg) : std::to_string(rc)) + ")");
    }
    if (!ended) throw FormatError(path.string() + ": the compressed data ends early (truncated file?)");
    return total;
}

bool isGzip(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    unsigned char m[2] = {0, 0};
    in.read(reinterpret_cast<char*>(m), 2);
    return in.gcount() == 2 && m[0] == 0x1f && m[1] == 0x8b;
}

// Little helpers over the header bytes, in the file's byte order.
struct HeaderBytes {
    const unsigned char* p;
    bool swap;
    template <class T>
    T get(std::size_t at) const {
        unsigned char b[sizeof(T)];
        std::memcpy(b, p + at, sizeof(T));
        if (swap) std::reverse(b, b + sizeof(T));
        T v;
        std::memcpy(&v, b, sizeof(T));
        return v;
    }
};

std::string num(double v) {
    std::ostringstream s;
    s << v;
    return s.str();
}

} // namespace

void checkNrrdGeometry(const fs::path& path) {
    std::ifstream in(path, std::ios::binary);
    std::string line;
    std::size_t total = 0;
    while (std::getline(in, line) && !line.empty() && line != "\r" && total < (1u << 20)) {
        total += line.size() + 1;
        std::string lower = line;
        for (char& c : lower) c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
        const auto colon = lower.find(':');
        if (colon == std::string::npos) continue;
        const std::string key = lower.substr(0, colon);
        // Not "thicknesses": NRRD writes nan there for an unknown thickness, and vcnav does not use it.
        if (key != "spacings" && key != "space directions" && key != "space origin") continue;
        const std::string value = lower.substr(colon + 1);
        if (value.find("nan") != std::string::npos || value.find("inf") != std::string::npos)
            throw FormatError(path.string() + ": NRRD field '" + line.substr(0, colon) + "' holds a value that is not a finite number");
    }
}

void checkNifti(const fs::path& path) {
    const std::string name = path.string();
    const bool gz = isGzip(path);
    // The header (NIfTI-1: 348 bytes, NIfTI-2: 540) and then the voxels, checked as they stream by.
    std::vector<unsigned char> head;
    head.reserve(540);
    bool parsed = false;
    bool swap = false;
    bool floatData = false;
    std::size_t voxelBytes = 0;
    std::uint64_t voxOffset = 0, need = 0, seen = 0;
    // The float voxels' bytes, in the file's byte order, split across chunks.
    unsigned char partial[8];
    std::size_t partialN = 0;
    std::uint64_t voxelIndex = 0;
    auto parse = [&]() {
        HeaderBytes h{head.data(), false};
        int nifti = 0;
        for (const bool sw : {false, true}) {
            h.swap = sw;
            const auto size = h.get<std::int32_t>(0);
            if (size == 348 || size == 540) {
                nifti = size == 348 ? 1 : 2;
                swap = sw;
                break;
            }
        }
        if (nifti == 0)
            throw FormatError(name + ": not a NIfTI file (its first four bytes give a header size of " +
                              std::to_string(HeaderBytes{head.data(), false}.get<std::int32_t>(0)) +
                              ", not 348 or 540)");
        h.swap = swap;
        const bool one = nifti == 1;
        const std::size_t hdrSize = one ? 348 : 540;
        const char* magic = reinterpret_cast<const char*>(head.data() + (one ? 344 : 4));
        if (std::memcmp(magic, one ? "n+1" : "n+2", 4) != 0) {
            if (std::memcmp(magic, one ? "ni1" : "ni2", 4) == 0)
                throw FormatError(name + ": a two-file NIfTI header (.hdr/.img pair) is not supported; "
                                         "convert it to a single .nii");
            throw FormatError(name + ": NIfTI header without the magic 'n+" + std::to_string(nifti) +
                              "' (an Analyze file, or a damaged header)");
        }
        std::int64_t dim[8];
        double pixdim[8];
        for (int i = 0; i < 8; ++i) {
            dim[i] = one ? h.get<std::int16_t>(40 + 2 * static_cast<std::size_t>(i))
                         : h.get<std::int64_t>(16 + 8 * static_cast<std::size_t>(i));
            pixdim[i] = one ? h.get<float>(76 + 4 * static_cast<std::size_t>(i))
                            : h.get<double>(104 + 8 * static_cast<std::size_t>(i));
        }
        if (dim[0] < 1 || dim[0] > 7)
            throw FormatError(name + ": NIfTI dim[0] = " + std::to_string(dim[0]) + " is not between 1 and 7");
        std::uint64_t count = 1;
        for (int i = 1; i <= dim[0]; ++i) {
            if (dim[i] < 1)
                throw FormatError(name + ": NIfTI dim[" + std::to_string(i) + "] = " + std::to_string(dim[i]) +
                                  " is not a positive size");
            if (dim[i] > 65536)
                throw FormatError(name + ": NIfTI dim[" + std::to_string(i) + "] = " + std::to_string(dim[i]) +
                                  " exceeds the supported maximum of 65536");
            count *= static_cast<std::uint64_t>(dim[i]);
        }
        for (int i = 1; i <= std::min<std::int64_t>(dim[0], 3); ++i)
            if (!(std::isfinite(pixdim[i]) && pixdim[i] > 0.0))
                throw FormatError(name + ": NIfTI pixdim[" + std::to_string(i) + "] = " + num(pixdim[i]) +
                                  " is not a positive voxel size");
        const int datatype = h.get<std::int16_t>(one ? 70 : 12);
        switch (datatype) {
        case 2: case 256: voxelBytes = 1; break;         // uint8, int8
        case 4: case 512: voxelBytes = 2; break;         // int16, uint16
        case 8: case 768: voxelBytes = 4; break;         // int32, uint32
        case 1024: case 1280: voxelBytes = 8; break;     // int64, uint64
        case 16: voxelBytes = 4; floatData = true; break; // float32
        case 64: voxelBytes = 8; floatData = true; break; // float64
        default:
            throw FormatError(name + ": NIfTI datatype " + std::to_string(datatype) +
                              " is not a scalar CT pixel type (integers, float32, float64)");
        }
        const double off = one ? static_cast<double>(h.get<float>(108)) : static_cast<double>(h.get<std::int64_t>(168));
        if (!(std::isfinite(off) && off >= static_cast<double>(hdrSize) && off < 1e15))
            throw FormatError(name + ": NIfTI vox_offset = " + num(off) + " is not a byte offset past the header");
        voxOffset = static_cast<std::uint64_t>(off);
        // Geometry: the fields ITK reads for the orientation must be finite (a NaN sform makes
        // ITK's SVD abort the process), the sform's matrix must be invertible.
        const int qcode = one ? h.get<std::int16_t>(252) : h.get<std::int32_t>(344);
        const int scode = one ? h.get<std::int16_t>(254) : h.get<std::int32_t>(348);
        auto f = [&](std::size_t at1, std::size_t at2) {
            return one ? static_cast<double>(h.get<float>(at1)) : h.get<double>(at2);
        };
        if (qcode > 0) {
            const char* names[6] = {"quatern_b", "quatern_c", "quatern_d", "qoffset_x", "qoffset_y", "qoffset_z"};
            for (std::size_t i = 0; i < 6; ++i) {
                const double v = f(256 + 4 * i, 352 + 8 * i);
                if (!std::isfinite(v))
                    throw FormatError(name + ": NIfTI " + names[i] + " = " + num(v) + " is not a finite number");
            }
        }
        if (scode > 0) {
            double m[3][4];
            for (std::size_t r = 0; r < 3; ++r)
                for (std::size_t c = 0; c < 4; ++c) {
                    m[r][c] = f(280 + 16 * r + 4 * c, 400 + 32 * r + 8 * c);
                    if (!std::isfinite(m[r][c]))
                        throw FormatError(name + ": NIfTI srow_" + std::string(1, "xyz"[r]) + "[" + std::to_string(c) +
                                          "] = " + num(m[r][c]) + " is not a finite number");
                }
            const double det = m[0][0] * (m[1][1] * m[2][2] - m[1][2] * m[2][1]) -
                               m[0][1] * (m[1][0] * m[2][2] - m[1][2] * m[2][0]) +
                               m[0][2] * (m[1][0] * m[2][1] - m[1][1] * m[2][0]);
            if (!(std::abs(det) > 0.0)) throw FormatError(name + ": the NIfTI sform matrix is singular");
        }
        if (count > std::numeric_limits<std::uint64_t>::max() / voxelBytes)
            throw FormatError(name + ": NIfTI dimensions overflow");
        need = count * static_cast<std::uint64_t>(voxelBytes);
        parsed = true;
    };
    auto checkFloat = [&](const unsigned char* b) {
        double v;
        if (voxelBytes == 4) {
            v = static_cast<double>(HeaderBytes{b, swap}.get<float>(0));
        } else {
            v = HeaderBytes{b, swap}.get<double>(0);
        }
        if (!std::isfinite(v))
            throw FormatError(name + ": voxel " + std::to_string(voxelIndex) + " is not finite (" + num(v) + ")");
        ++voxelIndex;
    };
    auto sink = [&](const unsigned char* p, std::size_t n) {
        const std::uint64_t start = seen;
        seen += n;
        if (!parsed) {
            const std::size_t take = std::min(n, 540 - head.size());
            head.insert(head.end(), p, p + take);
            if (head.size() >= 348) {
                const HeaderBytes h0{head.data(), false};
                const auto s0 = h0.get<std::int32_t>(0);
                const bool is540 = s0 == 540 || HeaderBytes{head.data(), true}.get<std::int32_t>(0) == 540;
                if (!is540 || head.size() >= 540) parse();
            }
            if (!parsed) return;
        }
        if (!floatData) return;
        // The voxel bytes of this chunk: [voxOffset, voxOffset + need) within [start, start + n).
        const std::uint64_t lo = std::max<std::uint64_t>(start, voxOffset);
        const std::uint64_t hi = std::min<std::uint64_t>(start + n, voxOffset + need);
        if (lo >= hi) return; // no voxel bytes in this chunk
        // A voxel split between two chunks is put together in `partial`; the others are read
        // where they lie.
        const unsigned char* q = p + (lo - start);
        const unsigned char* const qEnd = p + (hi - start);
        while (partialN > 0 && q < qEnd) {
            partial[partialN++] = *q++;
            if (partialN == voxelBytes) {
                checkFloat(partial);
                partialN = 0;
            }
        }
        for (; qEnd - q >= static_cast<std::ptrdiff_t>(voxelBytes); q += voxelBytes) checkFloat(q);
        while (q < qEnd) partial[partialN++] = *q++;
    };
    if (gz) {
        streamBytes(path, 0, true, false, sink);
    } else {
        // Uncompressed: the header, the file's size, and the voxels only where they are floats.
        const std::uint64_t size = fileSizeOrThrow(path);
        std::ifstream in(path, std::ios::binary);
        unsigned char b[540];
        in.read(reinterpret_cast<char*>(b), sizeof b);
        const auto n = static_cast<std::size_t>(in.gcount());
        sink(b, n);
        if (!parsed && head.size() >= 348) parse();
        if (parsed && size >= voxOffset + need && floatData) {
            seen = voxOffset; // the voxels again, from their start (the first bytes may have been seen above)
            partialN = 0;
            voxelIndex = 0;
            streamBytes(path, voxOffset, false, false, sink);
        }
        seen = size;
    }
    if (!parsed) {
        if (head.size() >= 348) parse(); // a NIfTI-1 header in a file shorter than 540 bytes
        if (!parsed)
            throw FormatError(name + ": the file ends inside the NIfTI header (" + std::to_string(seen) + " bytes)");
    }
    if (seen < voxOffset + need)
        throw FormatError(name + ": the header promises " + std::to_string(need) + " bytes of voxels from byte " +
                          std::to_string(voxOffset) + " but the " + (gz ? "uncompressed " : "") + "file holds " +
                          std::to_string(seen) + " bytes (truncated or lying header)");
}

void checkCompressedMeta(const fs::path& dataFile, std::uint64_t offset, std::uint64_t need) {
    const std::uint64_t got = streamBytes(dataFile, offset, true, true, [](const unsigned char*, std::size_t) {});
    if (got != need)
        throw FormatError(dataFile.string() + ": the compressed voxel data inflates to " + std::to_string(got) +
                          " bytes, the header promises " + std::to_string(need));
}

} // namespace vcnav::io::detail
