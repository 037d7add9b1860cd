#include "vcnav/camera/clearance.hpp"

#include "vcnav/engine/distance_transform.hpp"
#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>

namespace vcnav::camera {

double ClearanceSample::certified() const { return std::min({lowerBound, trilinear, box}); }

ClearanceField::ClearanceField(FloatField field, double clearanceVoxels, double marginVoxels)
    : field_(std::move(field)) {
    const Grid& g = field_.grid();
    for (int a = 0; a < 3; ++a)
        if (g.dim(a) < 2) throw InputError("navigation field must have at least 2 voxels on every axis");
    if (!(clearanceVoxels >= 0.0) || !(marginVoxels >= 0.0) || !std::isfinite(clearanceVoxels + marginVoxels))
        throw InputError("clearance and margin must be finite and non-negative");
    auto& v = field_.values();
    // A field without any wall voxel is +inf everywhere (distanceTransform's convention): the
    // bounding box is then the only wall; any large finite value keeps the arithmetic finite.
    const float big = static_cast<float>(4.0 * glm::length(g.extent()) + 1e3);
    std::size_t infs = 0;
    for (float& x : v) {
        if (std::isinf(x) && x > 0) {
            x = big;
            ++infs;
        } else if (!(x >= 0.0f) || !std::isfinite(x)) {
            throw InputError("navigation field has a negative or non-finite value");
        }
    }
    if (infs != 0 && infs != v.size()) throw InputError("navigation field mixes infinite and finite distances");
    // The step bounds rely on the field being 1-Lipschitz between neighbours (a Euclidean
    // distance field). Check it: one pass, cheap next to preprocessing.
    const auto& d = g.dims();
    for (int a = 0; a < 3; ++a) {
        const int da[3] = {a == 0, a == 1, a == 2};
        for (int k = 0; k + da[2] < d[2]; ++k)
            for (int j = 0; j + da[1] < d[1]; ++j)
                for (int i = 0; i + da[0] < d[0]; ++i) {
                    const int idx = a == 0 ? i : a == 1 ? j : k;
                    const double gap = g.gap(a, idx);
                    const double diff = std::abs(static_cast<double>(field_.at(i, j, k)) -
                                                 field_.at(i + da[0], j + da[1], k + da[2]));
                    if (diff > gap * (1.0 + 1e-5) + 1e-5) {
                        std::ostringstream s;
                        s << "navigation field is not a distance field: neighbours at voxel (" << i << "," << j
                          << "," << k << ") differ by " << diff << " mm over a gap of " << gap << " mm";
                        throw InputError(s.str());
                    }
                }
    }
    voxelWidth_ = g.maxVoxelWidth();
    clearanceVoxels_ = clearanceVoxels;
    keepVoxels_ = clearanceVoxels + marginVoxels;
    required_ = clearanceVoxels * voxelWidth_;
    kept_ = required_ + marginVoxels * voxelWidth_;
    // Uniform axes by the grid's kind, not by comparing gaps: a uniform axis's coordinates are
    // i * spacing, whose differences vary in the last bit (0.7 mm: 3 * 0.7 = 2.0999999999999996),
    // so its gaps are taken as the spacing (maxGap), as before this rule was local.
    uniformWidth_ = true;
    double smallest = std::numeric_limits<double>::infinity(), narrowestPlace = 0.0;
    for (int a = 0; a < 3; ++a) {
        const double lo = g.axisUniform(a) ? g.maxGap(a) : g.minGap(a);
        smallest = std::min(smallest, lo);
        narrowestPlace = std::max(narrowestPlace, lo);
        uniformWidth_ = uniformWidth_ && g.axisUniform(a);
    }
    if (uniformWidth_) narrowestPlace = voxelWidth_;
    // No neighbourhood to look at where every place has the same width (and no cap on the
    // camera's creeping steps from it: FlightCamera::move).
    nearRadius_ = uniformWidth_ ? std::numeric_limits<double>::infinity() : 0.5 * smallest;
    narrowest_ = narrowestPlace;
    extent_ = g.extent();
}

double ClearanceField::widthNear(glm::dvec3 world, double radius) const {
    if (uniformWidth_) return voxelWidth_;
    const Grid& g = field_.grid();
    const glm::dvec3 local = g.worldToLocal(world);
    if (!(radius >= 0.0) || !std::isfinite(radius) || !std::isfinite(local.x + local.y + local.z)) return voxelWidth_;
    double w = 0.0;
    for (int a = 0; a < 3; ++a) {
        if (g.axisUniform(a)) {
            w = std::max(w, g.maxGap(a));
            continue;
        }
        const int last = g.dim(a) - 2; // the highest cell index
        // Cells whose closed box meets [x - radius, x + radius]: from the cell whose upper face is
        // at or above the low end (ceil - 1: a low end on a face takes the cell below too) to the
        // cell whose lower face is at or below the high end.
        const double x0 = g.localToIndex(a, local[a] - radius), x1 = g.localToIndex(a, local[a] + radius);
        const double c0 = std::clamp(std::ceil(x0) - 1.0, 0.0, static_cast<double>(last));
        const double c1 = std::clamp(std::floor(x1), 0.0, static_cast<double>(last));
        const int i0 = static_cast<int>(c0), i1 = std::max(i0, static_cast<int>(c1));
        if (i1 - i0 > 256) { // a long stretch: the axis's largest gap bounds it
            w = std::max(w, g.maxGap(a));
            continue;
        }
        for (int i = i0; i <= i1; ++i) w = std::max(w, g.gap(a, i));
    }
    return w;
}

ClearanceField ClearanceField::fromLumen(const Mask& lumen, double clearanceVoxels, double marginVoxels) {
    Mask wall(lumen.grid());
    for (std::size_t i = 0; i < lumen.size(); ++i) wall.values()[i] = lumen.values()[i] ? 0 : 1;
    return ClearanceField(distanceTransform(wall), clearanceVoxels, marginVoxels);
}

ClearanceSample ClearanceField::sample(glm::dvec3 world) const {
    const Grid& g = field_.grid();
    const glm::dvec3 local = g.worldToLocal(world);
    ClearanceSample s;
    s.box = std::min({local.x, local.y, local.z, extent_.x - local.x, extent_.y - local.y, extent_.z - local.z});
    if (!(s.box >= 0.0)) { // outside the grid (or NaN): not a place for the eye
        s.box = std::isnan(s.box) ? -std::numeric_limits<double>::infinity() : s.box;
        s.lowerBound = s.trilinear = s.box;
        return s;
    }
    int lo[3];
    double f[3], c0[3], c1[3];
    for (int a = 0; a < 3; ++a) {
        const double x = std::clamp(g.localToIndex(a, local[a]), 0.0, static_cast<double>(g.dim(a) - 1));
        lo[a] = std::min(static_cast<int>(std::floor(x)), g.dim(a) - 2);
        f[a] = std::clamp(x - lo[a], 0.0, 1.0);
        c0[a] = g.coord(a, lo[a]);
        c1[a] = g.coord(a, lo[a] + 1);
    }
    double lb = -std::numeric_limits<double>::infinity();
    double corner[8];
    for (int n = 0; n < 8; ++n) {
        const int bx = n & 1, by = (n >> 1) & 1, bz = (n >> 2) & 1;
        const double dv = field_.at(lo[0] + bx, lo[1] + by, lo[2] + bz);
        corner[n] = dv;
        const glm::dvec3 cp(bx ? c1[0] : c0[0], by ? c1[1] : c0[1], bz ? c1[2] : c0[2]);
        lb = std::max(lb, dv - glm::length(local - cp));
    }
    const double x00 = corner[0] * (1 - f[0]) + corner[1] * f[0];
    const double x10 = corner[2] * (1 - f[0]) + corner[3] * f[0];
    const double x01 = corner[4] * (1 - f[0]) + corner[5] * f[0];
    const double x11 = corner[6] * (1 - f[0]) + corner[7] * f[0];
    const double y0 = x00 * (1 - f[1]) + x10 * f[1];
    const double y1 = x01 * (1 - f[1]) + x11 * f[1];
    s.trilinear = y0 * (1 - f[2]) + y1 * f[2];
    // A tighter bound: D^2(p) - |p|^2 = min over wall voxels v of (|v|^2 - 2 p.v) is a minimum of
    // affine functions, hence concave, so it lies above its interpolation with any convex weights
    // w_i at the corners c_i: D^2(p) >= sum w_i d_i^2 - sum w_i |c_i - p|^2 (the second sum is
    // the variance identity). With trilinear weights that sum is sum_a gap_a^2 f_a (1 - f_a).
    // Rounded-down d_i keep both bounds valid.
    double wd2 = 0.0;
    for (int n = 0; n < 8; ++n) {
        const double w = ((n & 1) ? f[0] : 1 - f[0]) * (((n >> 1) & 1) ? f[1] : 1 - f[1]) *
                         (((n >> 2) & 1) ? f[2] : 1 - f[2]);
        wd2 += w * corner[n] * corner[n];
    }
    double spread = 0.0;
    for (int a = 0; a < 3; ++a) spread += (c1[a] - c0[a]) * (c1[a] - c0[a]) * f[a] * (1 - f[a]);
    const double concave = wd2 - spread;
    if (concave > 0) lb = std::max(lb, std::sqrt(concave));
    s.lowerBound = lb;
    return s;
}

double ClearanceField::safeStep(glm::dvec3 world) const {
    const ClearanceSample s = sample(world);
    // LB and box are 1-Lipschitz lower bounds of 1-Lipschitz quantities (D, box distance); T is
    // kTrilinearLipschitz-Lipschitz. Moving by the minimum keeps all three >= k.
    auto stepFor = [&](double k) {
        return std::min({s.lowerBound - k, (s.trilinear - k) / kTrilinearLipschitz, s.box - k});
    };
    const double here = keptAt(world);
    const double s0 = stepFor(here);
    if (uniformWidth_ || !(s0 > 0.0)) return s0;
    // Rectilinear: a point q within s0 of p keeps keptAt(q), which takes the cells within h of q,
    // all of them within s0 + h of p; so their widest gap bounds every requirement the step can
    // meet. If it is larger than p's own, the step for it is no longer than s0 (its ball lies in
    // the first one) and keeps it; p itself stays valid (0: it may not move freely).
    const double near = keepVoxels_ * widthNear(world, s0 + nearRadius_);
    return near > here ? std::max(0.0, stepFor(near)) : s0;
}

glm::dvec3 ClearanceField::gradient(glm::dvec3 world) const {
    const Grid& g = field_.grid();
    const glm::dvec3 local = g.worldToLocal(world);
    const double h = 0.25 * std::min({g.minGap(0), g.minGap(1), g.minGap(2)});
    glm::dvec3 gl(0.0);
    for (int a = 0; a < 3; ++a) {
        glm::dvec3 e(0.0);
        e[a] = h;
        const double fp = sampleTrilinear(field_, g.localToIndex(local + e));
        const double fm = sampleTrilinear(field_, g.localToIndex(local - e));
        gl[a] = (fp - fm) / (2 * h);
    }
    // Near a face of the bounding box that is closer than the field's wall, push inward.
    const double t = sampleTrilinear(field_, g.localToIndex(local));
    for (int a = 0; a < 3; ++a) {
        if (local[a] < t) gl[a] += 1.0;
        if (extent_[a] - local[a] < t) gl[a] -= 1.0;
    }
    return g.direction() * gl;
}

bool ClearanceField::nearestValid(glm::dvec3 world, glm::dvec3* out) const {
    const Grid& g = field_.grid();
    const glm::dvec3 local = g.worldToLocal(world);
    const auto& d = g.dims();
    double best = std::numeric_limits<double>::infinity();
    bool found = false;
    glm::dvec3 bestLocal(0.0);
    for (int k = 0; k < d[2]; ++k) {
        const double dz = g.coord(2, k) - local.z;
        if (dz * dz >= best) continue;
        for (int j = 0; j < d[1]; ++j) {
            const double dy = g.coord(1, j) - local.y;
            if (dz * dz + dy * dy >= best) continue;
            for (int i = 0; i < d[0]; ++i) {
                // Below what any place keeps (kept() itself without a rectilinear axis).
                if (field_.at(i, j, k) < (uniformWidth_ ? kept_ : keepVoxels_ * narrowest_)) continue;
                const double dx = g.coord(0, i) - local.x;
                const double r = dx * dx + dy * dy + dz * dz;
                if (r >= best) continue;
                const glm::dvec3 cand(g.coord(0, i), g.coord(1, j), g.coord(2, k));
                // At a voxel centre LB = T = d; the box term and the local requirement still have to hold.
                if (safeStep(g.localToWorld(cand)) < 0.0) continue;
                best = r;
                bestLocal = cand;
                found = true;
            }
        }
    }
    if (found && out) *out = g.localToWorld(bestLocal);
    return found;
}

} // namespace vcnav::camera
