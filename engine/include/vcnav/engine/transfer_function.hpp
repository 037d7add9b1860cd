#pragma once
// Transfer function (DESIGN.md sec. 5): piecewise linear opacity and colour over HU.
// Opacity values are per opacity_unit_mm of path length; the renderer corrects them to its
// step: alpha_step = 1 - (1 - alpha)^(step / unit).
#include <glm/glm.hpp>
#include <utility>
#include <vector>

namespace vcnav {

struct TransferFunction {
    double opacityUnitMm = 1.0;
    std::vector<std::pair<double, double>> opacity;   // (HU, alpha in [0,1]), HU increasing
    std::vector<std::pair<double, glm::dvec3>> color; // (HU, rgb in [0,1]), HU increasing

    // Throws InputError naming the field if a list is empty, unsorted, or has values out of range.
    void validate() const;
    // Piecewise linear; clamped to the first/last point outside the range.
    [[nodiscard]] double opacityAt(double hu) const;
    [[nodiscard]] glm::dvec3 colorAt(double hu) const;
    // True when opacity > 0 somewhere in [lo, hi]. Exact for the piecewise linear function:
    // between two points whose opacity is 0 it is 0, so only the interval's ends and the
    // breakpoints inside it need testing.
    [[nodiscard]] bool anyOpacityIn(double lo, double hi) const;

    // The default for CT colonography: air transparent, soft tissue (the colon wall) opaque.
    [[nodiscard]] static TransferFunction colonDefault();
};

} // namespace vcnav
