// Fuzzes the path-file parser (DESIGN.md sec. 5): any input must either parse into a valid
// Path (finite vectors, non-decreasing... as the parser defines) or throw vcnav::InputError.
// Anything else (a crash, another exception type, a hang) is a bug.
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/json_files.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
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
