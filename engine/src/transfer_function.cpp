#include "vcnav/engine/transfer_function.hpp"

#include "vcnav/engine/errors.hpp"

#include <cmath>
#include <string>

namespace vcnav {
namespace {
template <class V> V lerpAt(const std::vector<std::pair<double, V>>& pts, double x) {
    if (x <= pts.front().first) return pts.front().second;
    if (x >= pts.back().first) return pts.back().second;
    std::size_t i = 1;
    while (pts[i].first < x) ++i;
    const auto& a = pts[i - 1];
    const auto& b = pts[i];
    const double w = b.first > a.first ? (x - a.first) / (b.first - a.first) : 1.0;
    return a.second + (b.second - a.second) * w;
}
// HU of a point at most this far from 0: CT values lie in int16, and between points this far
// apart the interpolation's differences stay finite (points at -1e308 and 1e308 made every
// opacity 0: their difference overflowed; found by an audit).
constexpr double kMaxPointHu = 1e6;

template <class V> void checkSorted(const std::vector<std::pair<double, V>>& pts, const char* field) {
    if (pts.empty()) throw InputError(std::string("transfer function: '") + field + "' has no points");
    for (std::size_t i = 0; i < pts.size(); ++i) {
        if (!std::isfinite(pts[i].first))
            throw InputError(std::string("transfer function: '") + field + "' point " + std::to_string(i) +
                             " has a non-finite HU");
        if (std::abs(pts[i].first) > kMaxPointHu)
            throw InputError(std::string("transfer function: '") + field + "' point " + std::to_string(i) +
                             " lies beyond +-1e6 HU");
        if (i > 0 && pts[i].first < pts[i - 1].first)
            throw InputError(std::string("transfer function: '") + field + "' point " + std::to_string(i) +
                             " is not in increasing HU order");
    }
}
} // namespace

void TransferFunction::validate() const {
    if (!(std::isfinite(opacityUnitMm) && opacityUnitMm > 0.0))
        throw InputError("transfer function: 'opacity_unit_mm' must be a positive number");
    checkSorted(opacity, "opacity");
    checkSorted(color, "color");
    for (std::size_t i = 0; i < opacity.size(); ++i)
        if (!(opacity[i].second >= 0.0 && opacity[i].second <= 1.0))
            throw InputError("transfer function: 'opacity' point " + std::to_string(i) + " alpha is outside [0, 1]");
    for (std::size_t i = 0; i < color.size(); ++i)
        for (int c = 0; c < 3; ++c)
            if (!(color[i].second[c] >= 0.0 && color[i].second[c] <= 1.0))
                throw InputError("transfer function: 'color' point " + std::to_string(i) +
                                 " has a channel outside [0, 1]");
}

double TransferFunction::opacityAt(double hu) const { return lerpAt(opacity, hu); }
glm::dvec3 TransferFunction::colorAt(double hu) const { return lerpAt(color, hu); }

bool TransferFunction::anyOpacityIn(double lo, double hi) const {
    if (opacityAt(lo) > 0.0 || opacityAt(hi) > 0.0) return true;
    for (const auto& [hu, alpha] : opacity)
        if (hu > lo && hu < hi && alpha > 0.0) return true;
    return false;
}

TransferFunction TransferFunction::colonDefault() {
    TransferFunction tf;
    tf.opacityUnitMm = 1.0;
    tf.opacity = {{-1024, 0.0}, {-750, 0.0}, {-450, 1.0}, {3071, 1.0}};
    tf.color = {{-1024, {0.85, 0.45, 0.40}}, {3071, {0.95, 0.80, 0.75}}};
    return tf;
}

} // namespace vcnav
