#pragma once
// Camera poses and flight paths (DESIGN.md sec. 3 and 5). A Path is what a path file holds:
// recorded flights, the autopilot's output, phantom flight paths and benchmark paths.
#include <glm/glm.hpp>
#include <vector>

namespace vcnav {

// Eye E, forward F, up U in world space (mm). F and U need not be unit or orthogonal on input;
// orthonormalized() gives unit F, U re-orthogonalised against F (DESIGN.md sec. 3).
struct CameraPose {
    glm::dvec3 eye{0.0};
    glm::dvec3 forward{0.0, 0.0, 1.0};
    glm::dvec3 up{0.0, -1.0, 0.0};

    // Unit forward, unit up orthogonal to it. If up is (nearly) parallel to forward, a stable
    // perpendicular is chosen instead, so the result is always a valid frame.
    [[nodiscard]] CameraPose orthonormalized() const;
    [[nodiscard]] glm::dvec3 right() const; // R = F x U of the orthonormalised frame
};

struct PathFrame {
    double t = 0.0; // seconds from the start
    CameraPose pose;
};

struct Path {
    double fovDeg = 90.0;
    std::vector<PathFrame> frames;
};

} // namespace vcnav
