#include "vcnav/camera/orientation.hpp"

#include <cmath>

namespace vcnav::camera {

glm::dquat orientationOf(const CameraPose& pose) {
    const CameraPose o = pose.orthonormalized();
    const glm::dmat3 m(glm::cross(o.up, o.forward), o.up, o.forward);
    return normalizedRotation(glm::quat_cast(m));
}

glm::dvec3 forwardOf(const glm::dquat& q) { return q * glm::dvec3(0, 0, 1); }
glm::dvec3 upOf(const glm::dquat& q) { return q * glm::dvec3(0, 1, 0); }

CameraPose poseOf(glm::dvec3 eye, const glm::dquat& q) {
    CameraPose p;
    p.eye = eye;
    p.forward = forwardOf(q);
    p.up = upOf(q);
    return p;
}

glm::dquat normalizedRotation(const glm::dquat& q) {
    const double n = std::sqrt(q.w * q.w + q.x * q.x + q.y * q.y + q.z * q.z);
    if (!(n > 1e-300) || !std::isfinite(n)) return glm::dquat(1, 0, 0, 0);
    glm::dquat r(q.w / n, q.x / n, q.y / n, q.z / n);
    if (r.w < 0) r = glm::dquat(-r.w, -r.x, -r.y, -r.z);
    return r;
}

glm::dquat rotationFromVector(glm::dvec3 w) {
    const double angle = glm::length(w);
    if (!(angle > 1e-300)) return glm::dquat(1, 0, 0, 0);
    const glm::dvec3 axis = w / angle;
    const double s = std::sin(0.5 * angle);
    return glm::dquat(std::cos(0.5 * angle), axis.x * s, axis.y * s, axis.z * s);
}

glm::dvec3 rotationBetween(glm::dvec3 a, glm::dvec3 b, glm::dvec3 fallbackAxis) {
    const glm::dvec3 c = glm::cross(a, b);
    const double s = glm::length(c), cs = glm::dot(a, b);
    const double angle = std::atan2(s, cs);
    if (s > 1e-12) return c * (angle / s);
    if (cs > 0) return glm::dvec3(0.0);
    glm::dvec3 ax = fallbackAxis - glm::dot(fallbackAxis, a) * a;
    double l = glm::length(ax);
    if (!(l > 1e-9)) {
        ax = std::abs(a.x) < 0.9 ? glm::dvec3(1, 0, 0) : glm::dvec3(0, 1, 0);
        ax -= glm::dot(ax, a) * a;
        l = glm::length(ax);
    }
    return ax * (angle / l);
}

} // namespace vcnav::camera
