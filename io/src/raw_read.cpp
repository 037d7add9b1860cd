// Raw voxels with a JSON sidecar (X.raw + X.raw.json or X.json). The sidecar:
//   { "dims": [nx, ny, nz], "spacing": [sx, sy, sz], "type": "int16",
//     "byte_order": "little",                          (or "big"; optional for 1-byte types)
//     "origin": [x, y, z],                             (optional, default 0; LPS mm)
//     "direction": [[r0], [r1], [r2]],                 (optional, rows of the 3x3 matrix whose
//                                                       columns are the axis directions, as ITK)
//     "header_bytes": 0,                               (optional: bytes to skip before the voxels)
//     "rescale_slope": 1, "rescale_intercept": 0 }     (optional: HU = slope * value + intercept)
// Types: int8 uint8 int16 uint16 int32 uint32 float32 float64. The file size must equal
// header_bytes + voxels * bytes per voxel exactly; every size is computed without overflow.
#include "internal.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/json_files.hpp"
#include "vcnav/io/raw_sidecar.hpp"

#include <nlohmann/json.hpp>

#include <cmath>
#include <cstring>
#include <fstream>
#include <limits>
#include <sstream>

namespace vcnav::io {
namespace detail {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

enum class RawType { I8, U8, I16, U16, I32, U32, F32, F64 };

struct TypeInfo {
    const char* name;
    RawType type;
    std::size_t bytes;
};
constexpr TypeInfo kTypes[] = {
    {"int8", RawType::I8, 1},    {"uint8", RawType::U8, 1},   {"int16", RawType::I16, 2},
    {"uint16", RawType::U16, 2}, {"int32", RawType::I32, 4},  {"uint32", RawType::U32, 4},
    {"float32", RawType::F32, 4}, {"float64", RawType::F64, 8},
};

template <class T> double decode(const unsigned char* p, bool swap) {
    unsigned char b[sizeof(T)];
    if (swap)
        for (std::size_t i = 0; i < sizeof(T); ++i) b[i] = p[sizeof(T) - 1 - i];
    else
        std::memcpy(b, p, sizeof(T));
    T v;
    std::memcpy(&v, b, sizeof(T));
    return static_cast<double>(v);
}

double decodeAny(RawType t, const unsigned char* p, bool swap) {
    switch (t) {
    case RawType::I8: return decode<std::int8_t>(p, false);
    case RawType::U8: return decode<std::uint8_t>(p, false);
    case RawType::I16: return decode<std::int16_t>(p, swap);
    case RawType::U16: return decode<std::uint16_t>(p, swap);
    case RawType::I32: return decode<std::int32_t>(p, swap);
    case RawType::U32: return decode<std::uint32_t>(p, swap);
    case RawType::F32: return decode<float>(p, swap);
    case RawType::F64: return decode<double>(p, swap);
    }
    return 0.0;
}

std::array<double, 3> numbers3(const json& root, const char* key, const std::string& where, bool positive) {
    const auto it = root.find(key);
    if (it == root.end()) throw JsonError(where + "'" + key + "' is missing");
    if (!it->is_array() || it->size() != 3)
        throw JsonError(where + "'" + key + "' must be an array of 3 numbers");
    std::array<double, 3> v{};
    for (std::size_t i = 0; i < 3; ++i) {
        const json& e = (*it)[i];
        if (!e.is_number()) throw JsonError(where + "'" + key + "' must be an array of 3 numbers");
        v[i] = e.get<double>();
        if (!std::isfinite(v[i])) throw JsonError(where + "'" + key + "' holds a non-finite number");
        if (positive && !(v[i] > 0.0)) throw JsonError(where + "'" + key + "' must be positive");
    }
    return v;
}

double optionalNumber(const json& root, const char* key, double fallback, const std::string& where) {
    const auto it = root.find(key);
    if (it == root.end()) return fallback;
    if (!it->is_number()) throw JsonError(where + "'" + key + "' must be a number");
    const double v = it->get<double>();
    if (!std::isfinite(v)) throw JsonError(where + "'" + key + "' must be finite");
    return v;
}

} // namespace

} // namespace detail

RawSidecar parseRawSidecar(std::string_view text, const std::string& where) {
    using namespace detail;
    // The same parser guards as the other JSON files (depth pre-scan in parsePath's helpers is
    // not reachable from here, so check nesting the simple way: a sidecar is flat).
    int depth = 0, maxDepth = 0;
    bool inStr = false, esc = false;
    for (char c : text) {
        if (inStr) {
            if (esc) esc = false;
            else if (c == '\\') esc = true;
            else if (c == '"') inStr = false;
        } else if (c == '"') inStr = true;
        else if (c == '[' || c == '{') maxDepth = std::max(maxDepth, ++depth);
        else if (c == ']' || c == '}') --depth;
        if (maxDepth > 8) throw JsonError(where + "nesting too deep for a raw sidecar");
    }
    json root;
    try {
        root = json::parse(text.begin(), text.end());
    } catch (const json::exception& e) {
        std::string msg = e.what();
        if (const auto p = msg.find("] "); p != std::string::npos) msg = msg.substr(p + 2);
        throw JsonError(where + "invalid JSON: " + msg);
    }
    if (!root.is_object()) throw JsonError(where + "the top level must be an object");

    // dims: integers, refused when absurd before anything is allocated.
    const auto dit = root.find("dims");
    if (dit == root.end()) throw JsonError(where + "'dims' is missing");
    if (!dit->is_array() || dit->size() != 3) throw JsonError(where + "'dims' must be an array of 3 integers");
    std::array<std::int64_t, 3> dims64{};
    for (std::size_t i = 0; i < 3; ++i) {
        const json& e = (*dit)[i];
        if (e.is_number_unsigned()) {
            const auto u = e.get<std::uint64_t>();
            dims64[i] = u > static_cast<std::uint64_t>(std::numeric_limits<std::int64_t>::max())
                            ? std::numeric_limits<std::int64_t>::max()
                            : static_cast<std::int64_t>(u);
        } else if (e.is_number_integer()) {
            dims64[i] = e.get<std::int64_t>();
        } else {
            throw JsonError(where + "'dims' must be an array of 3 integers");
        }
    }
    std::size_t count = 0;
    try {
        count = checkVolumeSize(dims64, sizeof(std::int16_t));
    } catch (const InputError& e) {
        throw FormatError(where + e.what());
    }
    const auto spacing = numbers3(root, "spacing", where, true);
    std::array<double, 3> origin{0, 0, 0};
    if (root.contains("origin")) origin = numbers3(root, "origin", where, false);
    glm::dmat3 dir(1.0);
    if (const auto it = root.find("direction"); it != root.end()) {
        if (!it->is_array() || it->size() != 3) throw JsonError(where + "'direction' must be 3 rows of 3 numbers");
        for (std::size_t r = 0; r < 3; ++r) {
            const json& row = (*it)[r];
            if (!row.is_array() || row.size() != 3) throw JsonError(where + "'direction' must be 3 rows of 3 numbers");
            for (std::size_t c = 0; c < 3; ++c) {
                if (!row[c].is_number()) throw JsonError(where + "'direction' must be 3 rows of 3 numbers");
                const double v = row[c].get<double>();
                if (!std::isfinite(v)) throw JsonError(where + "'direction' holds a non-finite number");
                dir[static_cast<int>(c)][static_cast<int>(r)] = v;
            }
        }
    }
    const auto tit = root.find("type");
    if (tit == root.end()) throw JsonError(where + "'type' is missing");
    if (!tit->is_string()) throw JsonError(where + "'type' must be a string");
    const std::string typeName = tit->get<std::string>();
    const TypeInfo* type = nullptr;
    for (const auto& t : kTypes)
        if (typeName == t.name) type = &t;
    if (!type)
        throw JsonError(where + "'type' \"" + typeName +
                        "\" is not one of int8, uint8, int16, uint16, int32, uint32, float32, float64");
    bool swap = false;
    if (const auto it = root.find("byte_order"); it != root.end()) {
        if (!it->is_string()) throw JsonError(where + "'byte_order' must be \"little\" or \"big\"");
        const std::string bo = it->get<std::string>();
        if (bo == "big") swap = true;
        else if (bo != "little") throw JsonError(where + "'byte_order' must be \"little\" or \"big\"");
    } else if (type->bytes > 1) {
        throw JsonError(where + "'byte_order' is missing (\"little\" or \"big\")");
    }
    std::uint64_t headerBytes = 0;
    if (const auto it = root.find("header_bytes"); it != root.end()) {
        if (it->is_number_unsigned()) headerBytes = it->get<std::uint64_t>();
        else if (it->is_number_integer() && it->get<std::int64_t>() >= 0)
            headerBytes = static_cast<std::uint64_t>(it->get<std::int64_t>());
        else throw JsonError(where + "'header_bytes' must be a non-negative integer");
    }
    const double slope = optionalNumber(root, "rescale_slope", 1.0, where);
    const double intercept = optionalNumber(root, "rescale_intercept", 0.0, where);
    if (slope == 0.0) throw JsonError(where + "'rescale_slope' must not be 0");

    // count <= 2^48 and bytes <= 8, so the product fits; the sum with header_bytes may not.
    const std::uint64_t dataBytes = static_cast<std::uint64_t>(count) * type->bytes;
    std::uint64_t need = 0;
    if (__builtin_add_overflow(dataBytes, headerBytes, &need))
        throw FormatError(where + "'header_bytes' is absurdly large");
    RawSidecar sc;
    sc.dims = {static_cast<int>(dims64[0]), static_cast<int>(dims64[1]), static_cast<int>(dims64[2])};
    sc.spacing = {spacing[0], spacing[1], spacing[2]};
    sc.origin = {origin[0], origin[1], origin[2]};
    sc.direction = dir;
    sc.type = typeName;
    sc.bytesPerVoxel = type->bytes;
    sc.bigEndian = swap;
    sc.headerBytes = headerBytes;
    sc.slope = slope;
    sc.intercept = intercept;
    sc.expectedFileBytes = need;
    try {
        (void)Grid::uniform(sc.dims, sc.spacing, sc.origin, sc.direction); // orthonormal direction
    } catch (const InputError& e) {
        throw FormatError(where + e.what());
    }
    return sc;
}

namespace detail {

LoadedVolume loadRawVolume(const fs::path& data, const fs::path& sidecar) {
    const std::string where = sidecar.string() + ": ";
    const RawSidecar sc = parseRawSidecar(readTextFile(sidecar, 1u << 20), where);
    const std::array<std::int64_t, 3> dims64{sc.dims[0], sc.dims[1], sc.dims[2]};
    const std::size_t count = static_cast<std::size_t>(dims64[0] * dims64[1] * dims64[2]);
    const std::uint64_t need = sc.expectedFileBytes, headerBytes = sc.headerBytes;
    const std::string& typeName = sc.type;
    const bool swap = sc.bigEndian;
    const double slope = sc.slope, intercept = sc.intercept;
    RawType rawType = RawType::I16;
    for (const auto& t : kTypes)
        if (sc.type == t.name) rawType = t.type;
    const std::size_t typeBytes = sc.bytesPerVoxel;
    const auto have = fileSizeOrThrow(data);
    if (have != need) {
        std::ostringstream s;
        s << data.string() << ": the file has " << have << " bytes, but the sidecar describes " << need << " ("
          << dims64[0] << "x" << dims64[1] << "x" << dims64[2] << " " << typeName;
        if (headerBytes) s << " after " << headerBytes << " header bytes";
        s << ")";
        throw FormatError(s.str());
    }

    Grid grid;
    try {
        grid = Grid::uniform(sc.dims, sc.spacing, sc.origin, sc.direction);
    } catch (const InputError& e) {
        throw FormatError(where + e.what());
    }
    LoadedVolume out{Volume(grid), data.string(), "raw", std::nullopt, {}, {}, {}};
    std::ifstream in(data, std::ios::binary);
    if (!in) throw FileError("cannot read " + data.string());
    in.seekg(static_cast<std::streamoff>(headerBytes));
    std::int16_t* dst = out.volume.data();
    std::vector<unsigned char> buf(std::size_t{1} << 20);
    const std::size_t perChunk = buf.size() / typeBytes;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t done = 0; done < count;) {
        const std::size_t n = std::min(perChunk, count - done);
        in.read(reinterpret_cast<char*>(buf.data()), static_cast<std::streamsize>(n * typeBytes));
        if (static_cast<std::size_t>(in.gcount()) != n * typeBytes)
            throw FileError("cannot read " + data.string() + ": the file ended early (changed while reading?)");
        for (std::size_t i = 0; i < n; ++i) {
            const double raw = decodeAny(rawType, buf.data() + i * typeBytes, swap);
            if (!std::isfinite(raw))
                throw FormatError(data.string() + ": voxel " + std::to_string(done + i) + " is not finite");
            const double hu = std::nearbyint(slope * raw + intercept);
            lo = std::min(lo, hu);
            hi = std::max(hi, hu);
            dst[done + i] = static_cast<std::int16_t>(std::clamp(hu, -32768.0, 32767.0));
        }
        done += n;
    }
    if (lo < -32768.0 || hi > 32767.0) {
        std::ostringstream s;
        s << data.string() << ": values range from " << lo << " to " << hi
          << " HU after rescaling, which does not fit int16 (wrong 'type' or 'byte_order'?)";
        throw FormatError(s.str());
    }
    return out;
}

} // namespace detail
} // namespace vcnav::io
