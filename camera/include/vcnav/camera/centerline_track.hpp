#pragma once
// The centerline as the autopilot's rail: resampled densely, each sample checked against the
// clearance, and split into runs (maximal stretches the camera can fly). A run ends where the
// lumen is too narrow for the clearance (a collapsed segment) or where the centerline jumps to
// the next lumen component.
#include "vcnav/camera/clearance.hpp"
#include "vcnav/engine/path.hpp"

#include <cstddef>
#include <vector>

namespace vcnav::camera {

class CenterlineTrack {
public:
    struct Run {
        std::size_t first = 0, last = 0; // dense sample indices, inclusive
    };
    // Borrows nothing. A centerline with no frame is an InputError.
    CenterlineTrack(const Path& centerline, const ClearanceField& field);

    [[nodiscard]] std::size_t size() const { return points_.size(); }
    [[nodiscard]] const glm::dvec3& point(std::size_t i) const { return points_[i]; }
    [[nodiscard]] double arclength(std::size_t i) const { return s_[i]; }
    [[nodiscard]] bool passable(std::size_t i) const { return ok_[i] != 0; }
    [[nodiscard]] const std::vector<Run>& runs() const { return runs_; }
    [[nodiscard]] double length() const { return s_.empty() ? 0.0 : s_.back(); }
    // Point and unit tangent at arclength s (clamped to the track).
    [[nodiscard]] glm::dvec3 pointAt(double s) const;
    [[nodiscard]] glm::dvec3 tangentAt(double s) const;
    // Arclength of the point of samples [first, last] nearest to p.
    [[nodiscard]] double project(glm::dvec3 p, std::size_t first, std::size_t last) const;
    // Index of the sample at or just below arclength s.
    [[nodiscard]] std::size_t indexAt(double s) const;
    // The run holding the passable sample nearest to p (runs() must not be empty).
    [[nodiscard]] std::size_t nearestRun(glm::dvec3 p) const;

private:
    std::vector<glm::dvec3> points_;
    std::vector<double> s_;
    std::vector<char> ok_;
    std::vector<char> breakBefore_; // 1: sample i starts a new piece (a jump in the centerline)
    std::vector<char> narrowBefore_; // 1: the stretch from sample i-1 to i lacks the clearance
    std::vector<Run> runs_;
};

} // namespace vcnav::camera
