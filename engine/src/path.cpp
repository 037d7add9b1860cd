#include "vcnav/engine/path.hpp"

#include <cmath>

namespace vcnav {

CameraPose CameraPose::orthonormalized() const {
    CameraPose p = *this;
    double fl = glm::length(forward);
    p.forward = (fl > 0.0 && std::isfinite(fl)) ? forward / fl : glm::dvec3(0.0, 0.0, 1.0);
    glm::dvec3 u = up - glm::dot(up, p.forward) * p.forward;
    double ul = glm::length(u);
    if (!(ul > 1e-9 * std::max(1.0, glm::length(up))) || !std::isfinite(ul)) {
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
