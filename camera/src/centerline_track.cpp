#include "vcnav/camera/centerline_track.hpp"

#include "vcnav/engine/centerline.hpp"
#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>

namespace vcnav::camera {

CenterlineTrack::CenterlineTrack(const Path& centerline, const ClearanceField& field) {
    if (centerline.frames.empty()) throw InputError("the centerline has no points");
    const Grid& g = field.grid();
    const double w = field.voxelWidth();
    double step = 0.25 * std::min({g.minGap(0), g.minGap(1), g.minGap(2)});
    // A jump longer than this between consecutive centerline points is a gap between lumen
    // components, not a piece of lumen to fly through.
    const double gap = kCenterlineJumpVoxels * w;
    double total = 0.0;
    for (std::size_t i = 0; i + 1 < centerline.frames.size(); ++i) {
        const double l = glm::length(centerline.frames[i + 1].pose.eye - centerline.frames[i].pose.eye);
        if (!std::isfinite(l)) throw InputError("the centerline has a non-finite point");
        if (l <= gap) total += l;
    }
    step = std::max(step, total / 4e6); // bound the memory for absurdly long centerlines
    auto push = [&](glm::dvec3 p, bool brk) {
        points_.push_back(p);
        breakBefore_.push_back(brk ? 1 : 0);
    };
    push(centerline.frames[0].pose.eye, true);
    for (std::size_t i = 0; i + 1 < centerline.frames.size(); ++i) {
        const glm::dvec3 a = centerline.frames[i].pose.eye, b = centerline.frames[i + 1].pose.eye;
        const double l = glm::length(b - a);
        if (l > gap) {
            push(b, true);
            continue;
        }
        const int n = std::max(1, static_cast<int>(std::ceil(l / step)));
        for (int k = 1; k <= n; ++k) push(a + (b - a) * (static_cast<double>(k) / n), false);
    }
    // A centerline that grazes the wall (at a bend, say) is recentred where the lumen allows:
    // a sample without the clearance climbs the distance field up to recentreVoxels voxel widths.
    // In a collapsed segment no point of the cross-section has the clearance, so it stays blocked.
    constexpr double recentreVoxels = 4.0;
    for (glm::dvec3& p : points_) {
        if (field.valid(p)) continue;
        glm::dvec3 q = p;
        for (int it = 0; it < 40 && !field.valid(q); ++it) {
            const glm::dvec3 gr = field.gradient(q);
            const double l = glm::length(gr);
            if (!(l > 1e-9)) break;
            q += gr * (0.1 * w / l);
        }
        if (field.valid(q) && glm::length(q - p) <= recentreVoxels * w) p = q;
    }
    double s = 0.0;
    for (std::size_t i = 0; i < points_.size(); ++i) {
        if (i > 0 && !breakBefore_[i]) s += glm::length(points_[i] - points_[i - 1]);
        s_.push_back(s);
        ok_.push_back(field.valid(points_[i]) ? 1 : 0);
    }
    // The stretch between two samples must have the clearance too (recentred neighbours may sit
    // either side of a narrowing): checked at quarter-voxel steps; where it fails, the run ends.
    narrowBefore_.assign(points_.size(), 0);
    for (std::size_t i = 1; i < points_.size(); ++i) {
        if (breakBefore_[i] || !ok_[i] || !ok_[i - 1]) continue;
        const glm::dvec3 a = points_[i - 1], b = points_[i];
        const int n = static_cast<int>(std::ceil(glm::length(b - a) / (0.25 * w)));
        for (int k = 1; k < n; ++k)
            if (!field.valid(a + (b - a) * (static_cast<double>(k) / n))) {
                narrowBefore_[i] = 1;
                break;
            }
    }
    for (std::size_t i = 0; i < points_.size();) {
        if (!ok_[i]) {
            ++i;
            continue;
        }
        Run r{i, i};
        while (r.last + 1 < points_.size() && ok_[r.last + 1] && !breakBefore_[r.last + 1] &&
               !narrowBefore_[r.last + 1])
            ++r.last;
        runs_.push_back(r);
        i = r.last + 1;
    }
}

std::size_t CenterlineTrack::indexAt(double s) const {
    const auto it = std::upper_bound(s_.begin(), s_.end(), s);
    if (it == s_.begin()) return 0;
    return static_cast<std::size_t>(it - s_.begin()) - 1;
}

glm::dvec3 CenterlineTrack::pointAt(double s) const {
    const std::size_t i = indexAt(s);
    if (i + 1 >= points_.size() || breakBefore_[i + 1]) return points_[i];
    const double l = s_[i + 1] - s_[i];
    const double f = l > 0 ? std::clamp((s - s_[i]) / l, 0.0, 1.0) : 0.0;
    return points_[i] + (points_[i + 1] - points_[i]) * f;
}

glm::dvec3 CenterlineTrack::tangentAt(double s) const {
    std::size_t i = indexAt(s);
    // The tangent over a few samples, within one piece, so a single short segment cannot flip it.
    std::size_t a = i, b = i;
    for (int k = 0; k < 4; ++k) {
        if (a > 0 && !breakBefore_[a]) --a;
        if (b + 1 < points_.size() && !breakBefore_[b + 1]) ++b;
    }
    const glm::dvec3 d = points_[b] - points_[a];
    const double l = glm::length(d);
    return l > 0 ? d / l : glm::dvec3(0, 0, 1);
}

double CenterlineTrack::project(glm::dvec3 p, std::size_t first, std::size_t last) const {
    last = std::min(last, points_.size() - 1);
    double best = std::numeric_limits<double>::infinity(), bestS = s_[first];
    for (std::size_t i = first; i <= last; ++i) {
        const double d2 = glm::dot(p - points_[i], p - points_[i]);
        if (d2 < best) {
            best = d2;
            bestS = s_[i];
        }
        if (i < last && !breakBefore_[i + 1]) {
            const glm::dvec3 e = points_[i + 1] - points_[i];
            const double ee = glm::dot(e, e);
            if (ee > 0) {
                const double t = std::clamp(glm::dot(p - points_[i], e) / ee, 0.0, 1.0);
                const glm::dvec3 q = points_[i] + e * t;
                const double dq = glm::dot(p - q, p - q);
                if (dq < best) {
                    best = dq;
                    bestS = s_[i] + t * (s_[i + 1] - s_[i]);
                }
            }
        }
    }
    return bestS;
}

std::size_t CenterlineTrack::nearestRun(glm::dvec3 p) const {
    double best = std::numeric_limits<double>::infinity();
    std::size_t bestRun = 0;
    for (std::size_t r = 0; r < runs_.size(); ++r)
        for (std::size_t i = runs_[r].first; i <= runs_[r].last; ++i) {
            const double d2 = glm::dot(p - points_[i], p - points_[i]);
            if (d2 < best) {
                best = d2;
                bestRun = r;
            }
        }
    return bestRun;
}

} // namespace vcnav::camera
