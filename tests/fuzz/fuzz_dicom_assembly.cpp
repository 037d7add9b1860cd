// Fuzzes the DICOM series assembly given decoded headers (issue 8): the input is split into
// slices (lines) and fields (tabs) in SliceHeader order; any input either assembles into a
// consistent geometry or throws vcnav::InputError.
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/dicom_assembly.hpp"

#include <cmath>
#include <cstdint>
#include <cstdlib>
#include <string>
#include <string_view>
#include <vector>

using vcnav::io::detail::SliceHeader;

extern "C" int LLVMFuzzerTestOneInput(const std::uint8_t* data, std::size_t size) {
    const std::string_view text(reinterpret_cast<const char*>(data), size);
    std::vector<SliceHeader> slices;
    std::size_t start = 0;
    while (start < text.size() && slices.size() < 512) {
        std::size_t end = text.find('\n', start);
        if (end == std::string_view::npos) end = text.size();
        const std::string_view line = text.substr(start, end - start);
        std::vector<std::string> f;
        std::size_t s = 0;
        while (s <= line.size()) {
            std::size_t t = line.find('\t', s);
            if (t == std::string_view::npos) t = line.size();
            f.emplace_back(line.substr(s, t - s));
            s = t + 1;
        }
        f.resize(8);
        SliceHeader h;
        h.file = "slice" + std::to_string(slices.size());
        h.seriesUid = f[0];
        h.imagePosition = f[1];
        h.imageOrientation = f[2];
        h.pixelSpacing = f[3];
        h.rows = f[4];
        h.columns = f[5];
        h.numberOfFrames = f[6];
        h.sliceThickness = f[7];
        (void)vcnav::io::detail::groupKey(h);
        slices.push_back(h);
        start = end + 1;
    }
    try {
        const auto a = vcnav::io::detail::assembleSeries(slices);
        if (a.order.size() != slices.size() || a.z.size() != slices.size()) std::abort();
        for (std::size_t i = 1; i < a.z.size(); ++i)
            if (!(a.z[i] > a.z[i - 1])) std::abort(); // strictly increasing positions
        if (!(a.spacingX > 0.0 && a.spacingY > 0.0) || a.rows < 1 || a.columns < 1) std::abort();
    } catch (const vcnav::InputError&) {
    }
    return 0;
}
