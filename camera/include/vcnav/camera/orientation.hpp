#pragma once
// Camera orientation as a unit quaternion. Camera-local axes: +z = forward F, +y = up U,
// +x = U x F (so the local frame is right-handed; DESIGN.md's right R = F x U is -x).
#include "vcnav/engine/path.hpp"

#include <glm/gtc/quaternion.hpp>

namespace vcnav::camera {

// The rotation taking the local axes to the (orthonormalised) pose's F and U.
[[nodiscard]] glm::dquat orientationOf(const CameraPose& pose);
[[nodiscard]] glm::dvec3 forwardOf(const glm::dquat& q);
[[nodiscard]] glm::dvec3 upOf(const glm::dquat& q);
[[nodiscard]] CameraPose poseOf(glm::dvec3 eye, const glm::dquat& q);
// Unit quaternion nearest to q (q / |q|, sign fixed to w >= 0); identity if q is degenerate.
[[nodiscard]] glm::dquat normalizedRotation(const glm::dquat& q);
// Rotation by the rotation vector w (axis * angle, radians).
[[nodiscard]] glm::dquat rotationFromVector(glm::dvec3 w);
// The rotation vector (axis * angle, angle in [0, pi]) of the shortest rotation taking unit a to
// unit b. For b = -a the axis is `fallbackAxis` (made perpendicular to a).
[[nodiscard]] glm::dvec3 rotationBetween(glm::dvec3 a, glm::dvec3 b, glm::dvec3 fallbackAxis);

} // namespace vcnav::camera
