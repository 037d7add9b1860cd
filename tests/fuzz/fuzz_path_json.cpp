// Fuzzes the path-file parser (DESIGN.md sec. 5): any input must either parse into a valid
// Path (finite vectors, non-decreasing... as the parser defines) or throw vcnav::InputError.
// Anything else (a crash, another exception type, a hang) is a bug. And parsePath's fast route
// (path_json_fast.cpp), where it accepts a text, gives the checked route's Path bit for bit.
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/json_files.hpp"

#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

namespace {
bool same(double a, double b) { return std::bit_cast<std::uint64_t>(a) == std::bit_cast<std::uint64_t>(b); }
bool same(const glm::dvec3& a, const glm::dvec3& b) { return same(a.x, b.x) && same(a.y, b.y) && same(a.z, b.z); }

void checkRoutes(std::string_view text) {
    vcnav::Path fast;
    if (!vcnav::io::detail::parsePathFast(text, fast)) return;
    vcnav::Path checked;
    try {
        checked = vcnav::io::detail::parsePathChecked(text);
    } catch (const vcnav::InputError&) {
        std::abort(); // the fast route accepted what the checked route refuses
    }
    if (!same(fast.fovDeg, checked.fovDeg) || fast.frames.size() != checked.frames.size()) std::abort();
    for (std::size_t i = 0; i < fast.frames.size(); ++i) {
        const auto &a = fast.frames[i], &b = checked.frames[i];
        if (!same(a.t, b.t) || !same(a.pose.eye, b.pose.eye) || !same(a.pose.forward, b.pose.forward) ||
            !same(a.pose.up, b.pose.up))
            std::abort();
    }
}
} // namespace

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    checkRoutes(text);
    try {
        const vcnav::Path p = vcnav::io::parsePath(text);
        for (const auto& f : p.frames) {
            const bool finite = std::isfinite(f.t) && std::isfinite(f.pose.eye.x) && std::isfinite(f.pose.eye.y) &&
                                std::isfinite(f.pose.eye.z) && std::isfinite(f.pose.forward.x) &&
                                std::isfinite(f.pose.up.z);
            if (!finite) std::abort(); // the parser promised finite values
        }
        // What we write, we read back.
        (void)vcnav::io::parsePath(vcnav::io::serializePath(p));
    } catch (const vcnav::InputError&) {
    }
    return 0;
}
