#include "vcnav/engine/path.hpp"

#include <algorithm>
#include <cmath>

namespace vcnav {

namespace {
// v, or v scaled by its largest component where its length would overflow or underflow
// (|v| of (1e300, 1e300, 0) is infinite, of (1e-160, 1e-160, 0) rounds badly): the direction
// is kept either way. Vectors of ordinary length are returned as they are, so their unit
// vectors keep their bits.
glm::dvec3 lengthInRange(const glm::dvec3& v) {
    const double l = glm::length(v);
    if (l > 1e-150 && l < 1e150) return v;
    const double m = std::max({std::abs(v.x), std::abs(v.y), std::abs(v.z)});
    return (m > 0.0 && std::isfinite(m)) ? v / m : v;
}
} // namespace

CameraPose CameraPose::orthonormalized() const {
    CameraPose p = *this;
    const glm::dvec3 f0 = lengthInRange(forward), u0 = lengthInRange(up);
    double fl = glm::length(f0);
    p.forward = (fl > 0.0 && std::isfinite(fl)) ? f0 / fl : glm::dvec3(0.0, 0.0, 1.0);
    glm::dvec3 u = u0 - glm::dot(u0, p.forward) * p.forward;
    double ul = glm::length(u);
    if (!(ul > 1e-9 * glm::length(u0)) || !std::isfinite(ul)) {
        // Up parallel to forward (or zero): take the world axis least aligned with forward.
        const glm::dvec3 a = glm::abs(p.forward);
        const glm::dvec3 axis = (a.x <= a.y && a.x <= a.z) ? glm::dvec3(1, 0, 0)
                                : (a.y <= a.z)             ? glm::dvec3(0, 1, 0)
                                                           : glm::dvec3(0, 0, 1);
        u = axis - glm::dot(axis, p.forward) * p.forward;
        ul = glm::length(u);
    }
    p.up = u / ul;
    return p;
}

glm::dvec3 CameraPose::right() const {
    const CameraPose o = orthonormalized();
    return glm::cross(o.forward, o.up);
}

} // namespace vcnav
