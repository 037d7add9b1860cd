// Path files and transfer-function files (DESIGN.md sec. 5). Every field is validated and an
// error names the frame (or point) and the field. Hostile input is refused before nlohmann
// builds a tree from it: nesting deeper than kMaxDepth, and files above a size cap.
#include "vcnav/io/json_files.hpp"

#include "internal.hpp"

#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/errors.hpp"

#include <nlohmann/json.hpp>

#include <charconv>
#include <cmath>
#include <fstream>
#include <limits>
#include <sstream>

namespace vcnav::io {
namespace fs = std::filesystem;
using nlohmann::json;

namespace {

constexpr int kMaxDepth = 64;
constexpr std::size_t kMaxFrames = 10'000'000;
constexpr std::size_t kMaxTfPoints = 100'000;
constexpr std::size_t kMaxPathFileBytes = 256u << 20;
constexpr std::size_t kMaxTfFileBytes = 16u << 20;

// Depth of [ and { outside strings. The nesting cap keeps a hostile file from exhausting the
// stack in any recursive code that walks or destroys the tree.
void checkDepth(std::string_view text, const std::string& what) {
    int depth = 0;
    bool inString = false, escaped = false;
    for (char c : text) {
        if (inString) {
            if (escaped) escaped = false;
            else if (c == '\\') escaped = true;
            else if (c == '"') inString = false;
            continue;
        }
        if (c == '"') inString = true;
        else if (c == '[' || c == '{') {
            if (++depth > kMaxDepth)
                throw JsonError(what + ": nesting deeper than " + std::to_string(kMaxDepth) + " levels");
        } else if (c == ']' || c == '}') --depth;
    }
}

json parseJson(std::string_view text, const std::string& what) {
    // nlohmann's lexer takes a NUL byte for the end of the input and would ignore what follows.
    if (const auto nul = text.find('\0'); nul != std::string_view::npos)
        throw JsonError(what + ": invalid JSON: a NUL byte at offset " + std::to_string(nul));
    checkDepth(text, what);
    try {
        return json::parse(text.begin(), text.end());
    } catch (const json::exception& e) {
        std::string msg = e.what();
        // "[json.exception.parse_error.101] parse error at line 1, ..." -> "parse error at line 1, ..."
        if (const auto p = msg.find("] "); p != std::string::npos && msg.rfind("[json.", 0) == 0)
            msg = msg.substr(p + 2);
        throw JsonError(what + ": invalid JSON: " + msg);
    }
}

std::string typeName(const json& j) { return j.type_name(); }

double finiteNumber(const json& j, const std::string& where, const std::string& field) {
    if (!j.is_number()) throw JsonError(where + "'" + field + "' must be a number, not " + typeName(j));
    const double v = j.get<double>();
    if (!std::isfinite(v)) throw JsonError(where + "'" + field + "' must be a finite number");
    return v;
}

glm::dvec3 vec3(const json& j, const std::string& where, const std::string& field) {
    if (!j.is_array() || j.size() != 3)
        throw JsonError(where + "'" + field + "' must be an array of 3 finite numbers");
    glm::dvec3 v;
    for (std::size_t i = 0; i < 3; ++i) {
        if (!j[i].is_number()) throw JsonError(where + "'" + field + "' must be an array of 3 finite numbers");
        v[static_cast<int>(i)] = j[i].get<double>();
        if (!std::isfinite(v[static_cast<int>(i)]))
            throw JsonError(where + "'" + field + "' must be an array of 3 finite numbers");
    }
    return v;
}

const json* member(const json& obj, const char* key) {
    const auto it = obj.find(key);
    return it == obj.end() ? nullptr : &*it;
}
const json& required(const json& obj, const char* key, const std::string& where) {
    const json* j = member(obj, key);
    if (!j) throw JsonError(where + "'" + key + "' is missing");
    return *j;
}

void checkHeader(const json& root, const char* format, const std::string& what) {
    if (!root.is_object()) throw JsonError(what + ": the top level must be an object, not " + typeName(root));
    const json& f = required(root, "format", what + ": ");
    if (!f.is_string() || f.get<std::string>() != format)
        throw JsonError(what + ": 'format' must be \"" + format + "\"");
    const json& v = required(root, "version", what + ": ");
    if (!v.is_number_integer() && !v.is_number_unsigned())
        throw JsonError(what + ": 'version' must be an integer");
    if (v.get<std::int64_t>() != 1)
        throw JsonError(what + ": version " + v.dump() + " is not supported (this build reads version 1)");
}

// Shortest text that reads back as the same double.
std::string num(double v) {
    if (!std::isfinite(v)) throw JsonError("cannot write a non-finite number to JSON");
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v);
    return std::string(buf, r.ptr);
}
std::string vec(const glm::dvec3& v) { return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]"; }

} // namespace

std::string readTextFile(const fs::path& file, std::size_t maxBytes) {
    std::error_code ec;
    if (fs::is_directory(file, ec)) throw FileError("cannot read " + file.string() + ": it is a folder");
    // Also refuses a FIFO or a device, which would block the read or never end.
    const std::uintmax_t size = detail::fileSizeOrThrow(file);
    std::ifstream in(file, std::ios::binary);
    if (!in) throw FileError("cannot read " + file.string() + ": no such file or no permission");
    if (size > maxBytes)
        throw FileError("cannot read " + file.string() + ": file is larger than " + std::to_string(maxBytes) +
                        " bytes");
    std::string text;
    char buf[1 << 16];
    while (in.read(buf, sizeof buf) || in.gcount() > 0) {
        text.append(buf, static_cast<std::size_t>(in.gcount()));
        if (text.size() > maxBytes)
            throw FileError("cannot read " + file.string() + ": file is larger than " + std::to_string(maxBytes) +
                            " bytes");
    }
    if (in.bad()) throw FileError("cannot read " + file.string() + ": read error");
    return text;
}

// ---------------------------------------------------------------------------------------------
// Path files

Path parsePath(std::string_view text) {
    Path path;
    if (detail::parsePathFast(text, path)) return path;
    return detail::parsePathChecked(text);
}

Path detail::parsePathChecked(std::string_view text) {
    const std::string what = "path file";
    const json root = parseJson(text, what);
    checkHeader(root, "vcnav-path", what);
    const std::string top = what + ": ";
    Path path;
    if (const json* s = member(root, "space")) {
        if (!s->is_string() || s->get<std::string>() != "world-mm")
            throw JsonError(top + "'space' must be \"world-mm\"");
    }
    if (const json* f = member(root, "fov_deg")) {
        path.fovDeg = finiteNumber(*f, top, "fov_deg");
        if (!(path.fovDeg > 0.0 && path.fovDeg < 180.0))
            throw JsonError(top + "'fov_deg' must lie in (0, 180) degrees");
    }
    const json& frames = required(root, "frames", top);
    if (!frames.is_array()) throw JsonError(top + "'frames' must be an array, not " + typeName(frames));
    if (frames.empty()) throw JsonError(top + "'frames' is empty");
    if (frames.size() > kMaxFrames)
        throw JsonError(top + "'frames' has " + std::to_string(frames.size()) + " entries, more than the " +
                        std::to_string(kMaxFrames) + " supported");
    path.frames.reserve(frames.size());
    for (std::size_t i = 0; i < frames.size(); ++i) {
        const json& fr = frames[i];
        const std::string where = top + "frame " + std::to_string(i) + ": ";
        if (!fr.is_object()) throw JsonError(where + "must be an object, not " + typeName(fr));
        PathFrame pf;
        pf.t = finiteNumber(required(fr, "t", where), where, "t");
        if (!path.frames.empty() && pf.t < path.frames.back().t)
            throw JsonError(where + "'t' = " + num(pf.t) + " is earlier than the previous frame's");
        pf.pose.eye = vec3(required(fr, "eye", where), where, "eye");
        pf.pose.forward = vec3(required(fr, "forward", where), where, "forward");
        pf.pose.up = vec3(required(fr, "up", where), where, "up");
        // Exactly zero only: a tiny vector's length underflows, its direction is still one
        // (CameraPose::orthonormalized scales it first).
        if (pf.pose.forward == glm::dvec3(0.0)) throw JsonError(where + "'forward' has zero length");
        if (pf.pose.up == glm::dvec3(0.0)) throw JsonError(where + "'up' has zero length");
        path.frames.push_back(pf);
    }
    return path;
}

Path readPath(const fs::path& file) {
    const std::string text = readTextFile(file, kMaxPathFileBytes);
    try {
        return parsePath(text);
    } catch (const JsonError& e) {
        throw JsonError(file.string() + ": " + e.what());
    }
}

namespace {
std::string pathHeader(double fovDeg) {
    if (!(std::isfinite(fovDeg) && fovDeg > 0.0 && fovDeg < 180.0))
        throw JsonError("path: fov_deg must lie in (0, 180) degrees");
    return "{ \"format\": \"vcnav-path\", \"version\": 1, \"space\": \"world-mm\", \"fov_deg\": " + num(fovDeg) +
           ",\n  \"frames\": [";
}
// Frame i of a path, with the separator before it.
void appendFrame(std::string& out, std::size_t i, const PathFrame& f) {
    out += i == 0 ? "\n" : ",\n";
    out += "    { \"t\": " + num(f.t) + ", \"eye\": " + vec(f.pose.eye) + ", \"forward\": " + vec(f.pose.forward) +
           ", \"up\": " + vec(f.pose.up) + " }";
}
constexpr std::string_view kPathFooter = "\n  ] }\n";
} // namespace

std::string serializePath(const Path& path) {
    std::string out = pathHeader(path.fovDeg);
    out.reserve(64 + path.frames.size() * 160);
    for (std::size_t i = 0; i < path.frames.size(); ++i) appendFrame(out, i, path.frames[i]);
    out += kPathFooter;
    return out;
}

void PathText::update(const Path& path) {
    const std::size_t keep = path.frames.empty() ? 0 : path.frames.size() - 1; // the last may change
    if (keep < formatted_) reset(); // a shorter path: another one
    for (; formatted_ < keep; ++formatted_) appendFrame(frames_, formatted_, path.frames[formatted_]);
}

std::string PathText::text(const Path& path, double fovDeg) const {
    std::string out = pathHeader(fovDeg);
    out.reserve(out.size() + frames_.size() + 256);
    out += frames_;
    for (std::size_t i = formatted_; i < path.frames.size(); ++i) appendFrame(out, i, path.frames[i]);
    out += kPathFooter;
    return out;
}

void PathText::reset() {
    frames_.clear();
    formatted_ = 0;
}

void writePath(const fs::path& file, const Path& path) { writeFileAtomic(file, serializePath(path)); }

// ---------------------------------------------------------------------------------------------
// Transfer functions

TransferFunction parseTransferFunction(std::string_view text) {
    const std::string what = "transfer function";
    const json root = parseJson(text, what);
    checkHeader(root, "vcnav-tf", what);
    const std::string top = what + ": ";
    TransferFunction tf;
    tf.opacity.clear();
    tf.color.clear();
    if (const json* u = member(root, "opacity_unit_mm")) {
        tf.opacityUnitMm = finiteNumber(*u, top, "opacity_unit_mm");
        if (!(tf.opacityUnitMm > 0.0)) throw JsonError(top + "'opacity_unit_mm' must be positive");
    }
    auto pointList = [&](const char* key) -> const json& {
        const json& l = required(root, key, top);
        if (!l.is_array()) throw JsonError(top + "'" + key + "' must be an array, not " + typeName(l));
        if (l.empty()) throw JsonError(top + "'" + key + "' has no points");
        if (l.size() > kMaxTfPoints)
            throw JsonError(top + "'" + key + "' has more than " + std::to_string(kMaxTfPoints) + " points");
        return l;
    };
    const json& op = pointList("opacity");
    for (std::size_t i = 0; i < op.size(); ++i) {
        const std::string where = top + "'opacity' point " + std::to_string(i) + ": ";
        const json& p = op[i];
        if (!p.is_array() || p.size() != 2)
            throw JsonError(where + "must be [HU, alpha]");
        const double hu = finiteNumber(p[0], where, "HU");
        const double a = finiteNumber(p[1], where, "alpha");
        if (!(a >= 0.0 && a <= 1.0)) throw JsonError(where + "alpha " + num(a) + " is outside [0, 1]");
        tf.opacity.emplace_back(hu, a);
    }
    const json& col = pointList("color");
    for (std::size_t i = 0; i < col.size(); ++i) {
        const std::string where = top + "'color' point " + std::to_string(i) + ": ";
        const json& p = col[i];
        if (!p.is_array() || p.size() != 2) throw JsonError(where + "must be [HU, [r, g, b]]");
        const double hu = finiteNumber(p[0], where, "HU");
        const glm::dvec3 rgb = vec3(p[1], where, "rgb");
        for (int c = 0; c < 3; ++c)
            if (!(rgb[c] >= 0.0 && rgb[c] <= 1.0)) throw JsonError(where + "a channel is outside [0, 1]");
        tf.color.emplace_back(hu, rgb);
    }
    try {
        tf.validate(); // ordering of the points
    } catch (const JsonError&) {
        throw;
    } catch (const InputError& e) {
        throw JsonError(e.what());
    }
    return tf;
}

TransferFunction readTransferFunction(const fs::path& file) {
    const std::string text = readTextFile(file, kMaxTfFileBytes);
    try {
        return parseTransferFunction(text);
    } catch (const JsonError& e) {
        throw JsonError(file.string() + ": " + e.what());
    }
}

std::string serializeTransferFunction(const TransferFunction& tf) {
    try {
        tf.validate();
    } catch (const InputError& e) {
        throw JsonError(e.what());
    }
    std::string out = "{ \"format\": \"vcnav-tf\", \"version\": 1, \"opacity_unit_mm\": " + num(tf.opacityUnitMm) +
                      ",\n  \"opacity\": [";
    for (std::size_t i = 0; i < tf.opacity.size(); ++i)
        out += (i ? ", " : "") + std::string("[") + num(tf.opacity[i].first) + ", " + num(tf.opacity[i].second) + "]";
    out += "],\n  \"color\": [";
    for (std::size_t i = 0; i < tf.color.size(); ++i)
        out += (i ? ",\n    " : "\n    ") + std::string("[") + num(tf.color[i].first) + ", " + vec(tf.color[i].second) +
               "]";
    out += "\n  ] }\n";
    return out;
}

void writeTransferFunction(const fs::path& file, const TransferFunction& tf) {
    writeFileAtomic(file, serializeTransferFunction(tf));
}

} // namespace vcnav::io
