#include "vcnav/engine/distance_transform.hpp"

#include "vcnav/engine/errors.hpp"

#include <cmath>
#include <limits>
#include <vector>

namespace vcnav {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();

// Float not above the double value (rounding toward zero for non-negative values).
inline float floatDown(double v) {
    float f = static_cast<float>(v);
    if (static_cast<double>(f) > v) f = std::nextafter(f, 0.0f);
    return f;
}

// 1-D lower envelope of parabolas: out[i] = min_j (f[j] + (x[i]-x[j])^2) for arbitrary strictly
// increasing x. Sites with f = inf are skipped. v, z are scratch arrays of size n and n+1.
void envelope1d(const double* f, const double* x, int n, double* out, int* v, double* z) {
    int k = -1;
    for (int q = 0; q < n; ++q) {
        if (f[q] == kInf) continue;
        const double fq = f[q] + x[q] * x[q];
        while (k >= 0) {
            const int p = v[k];
            const double s = (fq - (f[p] + x[p] * x[p])) / (2.0 * (x[q] - x[p]));
            if (s <= z[k]) {
                --k;
                continue;
            }
            ++k;
            v[k] = q;
            z[k] = s;
            z[k + 1] = kInf;
            break;
        }
        if (k < 0) {
            k = 0;
            v[0] = q;
            z[0] = -kInf;
            z[1] = kInf;
        }
    }
    if (k < 0) {
        for (int i = 0; i < n; ++i) out[i] = kInf;
        return;
    }
    int j = 0;
    for (int i = 0; i < n; ++i) {
        while (z[j + 1] < x[i]) ++j;
        const double d = x[i] - x[v[j]];
        out[i] = f[v[j]] + d * d;
    }
}

// One pass along `axis` over the squared field sq (in place).
void passAxis(std::vector<float>& sq, const Grid& g, int axis, Progress* progress) {
    const auto& d = g.dims();
    const int n = d[static_cast<std::size_t>(axis)];
    const std::size_t stride = axis == 0 ? 1 : axis == 1 ? static_cast<std::size_t>(d[0])
                                                        : static_cast<std::size_t>(d[0]) * d[1];
    const int a1 = axis == 0 ? 1 : 0;
    const int a2 = axis == 2 ? 1 : 2;
    const int n1 = d[static_cast<std::size_t>(a1)], n2 = d[static_cast<std::size_t>(a2)];
    const std::size_t s1 = a1 == 0 ? 1 : static_cast<std::size_t>(d[0]);
    const std::size_t s2 = a2 == 1 ? static_cast<std::size_t>(d[0]) : static_cast<std::size_t>(d[0]) * d[1];
    const std::vector<double>& x = g.coords(axis);
    const long lines = static_cast<long>(n1) * n2;
    bool cancelled = false;
#pragma omp parallel
    {
        std::vector<double> f(static_cast<std::size_t>(n)), out(static_cast<std::size_t>(n)),
            z(static_cast<std::size_t>(n) + 1);
        std::vector<int> v(static_cast<std::size_t>(n));
#pragma omp for schedule(dynamic, 64)
        for (long line = 0; line < lines; ++line) {
            if (cancelled) continue;
            if ((line & 4095) == 0 && isCancelled(progress)) {
                cancelled = true;
                continue;
            }
            const int i1 = static_cast<int>(line % n1), i2 = static_cast<int>(line / n1);
            const std::size_t base = static_cast<std::size_t>(i1) * s1 + static_cast<std::size_t>(i2) * s2;
            for (int i = 0; i < n; ++i) {
                const float val = sq[base + static_cast<std::size_t>(i) * stride];
                f[static_cast<std::size_t>(i)] = std::isinf(val) ? kInf : static_cast<double>(val);
            }
            envelope1d(f.data(), x.data(), n, out.data(), v.data(), z.data());
            for (int i = 0; i < n; ++i)
                sq[base + static_cast<std::size_t>(i) * stride] = floatDown(out[static_cast<std::size_t>(i)]);
        }
    }
    if (cancelled) throw Cancelled();
}

} // namespace

FloatField squaredDistanceTransform(const Mask& feature, Progress* progress) {
    FloatField out(feature.grid());
    auto& sq = out.values();
    const auto& m = feature.values();
    const float inf = std::numeric_limits<float>::infinity();
    for (std::size_t i = 0; i < m.size(); ++i) sq[i] = m[i] ? 0.0f : inf;
    static const char* kStage = "distance field";
    for (int axis = 0; axis < 3; ++axis) {
        if (isCancelled(progress)) throw Cancelled();
        passAxis(sq, feature.grid(), axis, progress);
        reportProgress(progress, kStage, (axis + 1) / 3.0);
    }
    return out;
}

FloatField distanceTransform(const Mask& feature, Progress* progress) {
    FloatField out = squaredDistanceTransform(feature, progress);
    auto& v = out.values();
#pragma omp parallel for schedule(static)
    for (long i = 0; i < static_cast<long>(v.size()); ++i) {
        const float s = v[static_cast<std::size_t>(i)];
        if (std::isinf(s)) continue;
        v[static_cast<std::size_t>(i)] = floatDown(std::sqrt(static_cast<double>(s)));
    }
    return out;
}

} // namespace vcnav
