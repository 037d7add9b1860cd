#pragma once
// The navigation clearance field: a certified lower bound of the distance from any point to the
// colon wall, and the step a camera may take from there without coming closer than the
// required clearance (two voxel widths, DESIGN.md sec. 2).
//
// "The wall" is the set of non-lumen voxel centres. The stored field holds, at each voxel, the
// exact Euclidean distance (mm) to that set (distanceTransform of the non-lumen mask, rounded
// toward zero). Two readings of "the distance at a point between voxels" are in use, and the
// camera keeps both above the requirement:
//   D(p)  the true distance from p to the nearest wall voxel centre. D is 1-Lipschitz, so at
//         each corner x_i of the cell around p, D(p) >= d_i - |p - x_i|; the maximum over the
//         eight corners is a lower bound (LB).
//   T(p)  the trilinear interpolation of the field (what a checker that samples an EDT
//         reads). Along each axis a cell's T changes by at most the corner differences, which a
//         1-Lipschitz field bounds by the gap, so T is sqrt(3)-Lipschitz in mm.
// The grid's bounding box also counts as wall (nothing is known beyond the last voxel).
// safeStep(p) is the distance the eye may move in any direction from p and stay above the
// requirement in all three senses; it is the core of the camera's conservative advancement.
//
// The requirement is local (DESIGN.md sec. 2: "voxel width" is the largest spacing at that
// place). The rule at a point q: clearanceVoxels times the largest gap of the cell around q (at
// a cell face, of the cells on both sides): requiredAt(q). What the camera keeps at p is taken
// over a neighbourhood: (clearanceVoxels + marginVoxels) times the largest gap of the cells
// within h of p, h half the smallest gap of the grid (keptAt). So the cells of any point of a
// segment shorter than h lie within h of both ends, and a short step between two kept places
// keeps the rule on the whole segment (FlightCamera::move's creeping steps). On uniform and
// regular grids every width is the same and both are constants, as before.
#include "vcnav/engine/volume.hpp"

namespace vcnav::camera {

struct ClearanceSample {
    double lowerBound = 0.0; // LB above: <= D(p)
    double trilinear = 0.0;  // T(p)
    double box = 0.0;        // distance to the grid's bounding box (negative outside)
    // The smallest of the three: the clearance the camera reports.
    [[nodiscard]] double certified() const;
};

class ClearanceField {
public:
    // field: mm to the nearest non-lumen voxel (PreprocessResult::navDistance). It must be a
    // Euclidean distance field (checked: every neighbour difference within the gap; InputError
    // otherwise, and for grids thinner than 2 voxels on an axis). Taken by value: move it in.
    explicit ClearanceField(FloatField field, double clearanceVoxels = 2.0, double marginVoxels = 0.01);
    // Computes the field from a lumen mask (1 = lumen) with the engine's exact EDT.
    [[nodiscard]] static ClearanceField fromLumen(const Mask& lumen, double clearanceVoxels = 2.0,
                                                  double marginVoxels = 0.01);

    [[nodiscard]] const Grid& grid() const { return field_.grid(); }
    [[nodiscard]] const FloatField& field() const { return field_; }
    // The grid's largest spacing (the voxel width wherever the grid is not rectilinear; lengths
    // of the camera's behaviour, such as its look-ahead, are in this unit).
    [[nodiscard]] double voxelWidth() const { return voxelWidth_; }
    // The largest gap of the cells within `radius` mm of `world` (a cell counts when its closed
    // box meets the box [p - radius, p + radius]; at a face both cells count; beyond the grid's
    // end on an axis, the end cell). A point that is not finite gets the largest spacing. On a
    // grid with no rectilinear axis: voxelWidth everywhere.
    [[nodiscard]] double widthNear(glm::dvec3 world, double radius = 0.0) const;
    // What the rule demands at `world` (mm): clearanceVoxels * widthNear(world) (required()
    // itself on a grid with no rectilinear axis).
    [[nodiscard]] double requiredAt(glm::dvec3 world) const {
        return uniformWidth_ ? required_ : clearanceVoxels_ * widthNear(world);
    }
    // The same over the neighbourhood the camera looks at (h): what keeps it from `world`.
    [[nodiscard]] double requiredNear(glm::dvec3 world) const {
        return uniformWidth_ ? required_ : clearanceVoxels_ * widthNear(world, nearRadius_);
    }
    // What the camera keeps at `world` (mm): (clearanceVoxels + marginVoxels) * widthNear(world, h)
    // (kept() itself on a grid with no rectilinear axis).
    [[nodiscard]] double keptAt(glm::dvec3 world) const {
        return uniformWidth_ ? kept_ : keepVoxels_ * widthNear(world, nearRadius_);
    }
    // The largest requirement anywhere (clearanceVoxels * voxelWidth) and what is kept there.
    [[nodiscard]] double required() const { return required_; }
    [[nodiscard]] double kept() const { return kept_; }
    // The smallest width a place can have (the largest of the axes' smallest gaps), and the
    // requirement and the margin (kept - required) there: the smallest anywhere.
    [[nodiscard]] double narrowestWidth() const { return narrowest_; }
    [[nodiscard]] double requiredMin() const { return clearanceVoxels_ * narrowest_; }
    [[nodiscard]] double marginMin() const {
        return uniformWidth_ ? kept_ - required_ : (keepVoxels_ - clearanceVoxels_) * narrowest_;
    }
    // h: the neighbourhood keptAt takes (half the grid's smallest gap; infinite where every
    // place has the same width).
    [[nodiscard]] double nearRadius() const { return nearRadius_; }

    [[nodiscard]] ClearanceSample sample(glm::dvec3 world) const;
    [[nodiscard]] double certified(glm::dvec3 world) const { return sample(world).certified(); }
    // The certified clearance at `world` in voxel widths there (certified / widthNear).
    [[nodiscard]] double certifiedVoxels(glm::dvec3 world) const { return certified(world) / widthNear(world); }
    // How far the eye may move from `world` in any direction with LB, T and box all staying
    // >= keptAt at every point of the segment (negative when `world` itself is not valid: its
    // certified clearance is below keptAt(world); 0 when it is valid but a wider cell nearby
    // asks for more than it has).
    [[nodiscard]] double safeStep(glm::dvec3 world) const;
    [[nodiscard]] bool valid(glm::dvec3 world) const { return safeStep(world) >= 0.0; }
    // Gradient of T (world, per mm): points away from the wall; near the box faces the inward
    // face normal is added. Zero where the field is flat.
    [[nodiscard]] glm::dvec3 gradient(glm::dvec3 world) const;
    // The valid voxel centre nearest to `world` (world mm), or false if no voxel has the
    // clearance. Deterministic (ties broken by voxel order).
    [[nodiscard]] bool nearestValid(glm::dvec3 world, glm::dvec3* out) const;

    // Lipschitz constant of T used by safeStep (sqrt(3) with headroom for float rounding).
    static constexpr double kTrilinearLipschitz = 1.7322;

private:
    FloatField field_;
    double voxelWidth_ = 1.0;
    double required_ = 2.0;
    double kept_ = 2.0;
    double clearanceVoxels_ = 2.0, keepVoxels_ = 2.0;
    double nearRadius_ = 0.5; // h: half the grid's smallest gap
    double narrowest_ = 1.0;
    bool uniformWidth_ = true; // no rectilinear axis: widthNear is voxelWidth everywhere
    glm::dvec3 extent_{0.0};
};

} // namespace vcnav::camera
