// Fuzzes the raw-volume sidecar parser: any input either gives a sidecar whose sizes are
// consistent (dims checked, the expected file size overflow-free) or throws vcnav::InputError.
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/raw_sidecar.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string_view>

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    try {
        const vcnav::io::RawSidecar s = vcnav::io::parseRawSidecar(text);
        std::uint64_t voxels = 1;
        for (int d : s.dims) {
            if (d <= 0 || d > 65536) std::abort();
            voxels *= static_cast<std::uint64_t>(d);
        }
        if (s.expectedFileBytes != voxels * s.bytesPerVoxel + s.headerBytes) std::abort();
        for (int a = 0; a < 3; ++a)
            if (!(std::isfinite(s.spacing[a]) && s.spacing[a] > 0.0) || !std::isfinite(s.origin[a])) std::abort();
    } catch (const vcnav::InputError&) {
    }
    return 0;
}
