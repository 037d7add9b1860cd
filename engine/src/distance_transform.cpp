#include "vcnav/engine/distance_transform.hpp"

#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <atomic>
#include <cmath>
#include <cstdint>
#include <limits>
#include <vector>

namespace vcnav {
namespace {

constexpr double kInf = std::numeric_limits<double>::infinity();
constexpr float kInfF = std::numeric_limits<float>::infinity();

// Float not above the double value (rounding toward zero for non-negative values).
inline float floatDown(double v) {
    float f = static_cast<float>(v);
    if (static_cast<double>(f) > v) f = std::nextafter(f, 0.0f);
    return f;
}

// 1-D lower envelope of parabolas (Felzenszwalb-Huttenlocher): out[i] = min_j (f[j] + (x[i]-x[j])^2)
// for arbitrary strictly increasing x, so uniform and rectilinear axes share the code. The
// envelope is built in double from the float inputs (exact for the integer-valued squared
// distances the tests use); results are rounded toward zero to float. out may alias f.
//
// Sites that cannot matter are left out, which is what makes the pass fast on CT masks (long
// runs of feature voxels): f = inf sites, and f = 0 sites whose both neighbours are also 0. For
// a query point outside a run of zeros [a, b], the run's end nearer to it is strictly closer than
// any interior site, so the interior parabolas never reach the envelope there; a query point
// inside the run has f = 0 and its answer is 0 directly.
// v, z, fx, fs are scratch arrays of size n, n+1, n and n.
void envelope1d(const float* f, const double* x, const double* x2, int n, float* out, int* v, double* z,
                double* fx, float* fs) {
    int k = -1;
    for (int q = 0; q < n; ++q) {
        const float fqf = f[q];
        if (fqf == kInfF) continue;
        if (fqf == 0.0f && q > 0 && q + 1 < n && f[q - 1] == 0.0f && f[q + 1] == 0.0f) continue;
        const double fq = static_cast<double>(fqf) + x2[q];
        double s = -kInf;
        while (k >= 0) {
            s = (fq - fx[k]) / (2.0 * (x[q] - x[v[k]]));
            if (s > z[k]) break;
            --k;
            s = -kInf;
        }
        ++k;
        v[k] = q;
        fx[k] = fq;
        fs[k] = fqf;
        z[k] = s;
        z[k + 1] = kInf;
    }
    if (k < 0) {
        for (int i = 0; i < n; ++i) out[i] = kInfF;
        return;
    }
    int j = 0;
    for (int i = 0; i < n; ++i) {
        while (z[j + 1] < x[i]) ++j;
        if (f[i] == 0.0f) {
            out[i] = 0.0f;
            continue;
        }
        const double d = x[i] - x[v[j]];
        out[i] = floatDown(static_cast<double>(fs[j]) + d * d);
    }
}

// First pass (x, the contiguous axis) straight from the mask: on a binary feature set the 1-D
// squared distance is the distance to the nearest feature on the row to the left or right, found
// by two scans; no envelope is needed. One row: mask row mr in, squared distances o out.
void scanRowX(const std::uint8_t* mr, bool featureIsZero, int nx, const double* x, float* o) {
    const std::uint8_t want = featureIsZero ? 0 : 1;
    auto isFeature = [&](int i) { return (mr[i] != 0) == (want != 0); };
    int last = -1;
    for (int i = 0; i < nx; ++i) {
        if (isFeature(i)) {
            last = i;
            o[i] = 0.0f;
        } else if (last < 0) {
            o[i] = kInfF;
        } else {
            const double d = x[i] - x[last];
            o[i] = floatDown(d * d);
        }
    }
    int next = -1;
    for (int i = nx - 1; i >= 0; --i) {
        if (isFeature(i)) {
            next = i;
        } else if (next >= 0) {
            const double d = x[next] - x[i];
            o[i] = std::min(o[i], floatDown(d * d));
        }
    }
}

void passX(const Mask& feature, bool featureIsZero, std::vector<float>& sq) {
    const Grid& g = feature.grid();
    const int nx = g.dim(0);
    const long rows = static_cast<long>(g.dim(1)) * g.dim(2);
    const double* x = g.coords(0).data();
    const std::uint8_t* m = feature.data();
    float* out = sq.data();
#pragma omp parallel for schedule(static, 64)
    for (long r = 0; r < rows; ++r)
        scanRowX(m + static_cast<std::size_t>(r) * static_cast<std::size_t>(nx), featureIsZero, nx, x,
                 out + static_cast<std::size_t>(r) * static_cast<std::size_t>(nx));
}

// passX (feature = 0) for a mask that lies in the last quarter of the output buffer itself: with
// N voxels, mask byte q is buffer byte 3N + q. Why this is safe: float row r (R rows of nx
// voxels, N = R * nx) covers bytes [4 nx r, 4 nx (r + 1)), mask row r' covers
// [3N + nx r', 3N + nx (r' + 1)); they overlap only if 3N + nx r' < 4 nx (r + 1), i.e.
// r' < 4 (r + 1) - 3R <= r + 1 (because r + 1 <= R). So writing float row r destroys only
// mask rows r' <= r. The rows go in rounds in increasing order; each round first copies its
// mask rows to a scratch buffer (one thread, before the parallel writes) and then writes its
// float rows from the copy: every mask row a write can destroy (<= the round's last row) has
// been copied by then, and no write reaches a later round's mask rows. At the end every byte
// of the buffer holds a float of the pass.
void passXFromTail(const Grid& g, std::vector<float>& sq) {
    const int nx = g.dim(0);
    const long rows = static_cast<long>(g.dim(1)) * g.dim(2);
    const double* x = g.coords(0).data();
    const std::size_t unx = static_cast<std::size_t>(nx);
    float* out = sq.data();
    const std::uint8_t* mask = reinterpret_cast<const std::uint8_t*>(out) + 3 * sq.size();
    const long kRound = std::max<long>(1, (2l << 20) / nx); // ~2 MiB of mask per round
    std::vector<std::uint8_t> scratch(static_cast<std::size_t>(std::min(rows, kRound)) * unx);
    for (long a = 0; a < rows; a += kRound) {
        const long b = std::min(rows, a + kRound);
        std::copy_n(mask + static_cast<std::size_t>(a) * unx, static_cast<std::size_t>(b - a) * unx, scratch.data());
#pragma omp parallel for schedule(static, 64)
        for (long r = a; r < b; ++r)
            scanRowX(scratch.data() + static_cast<std::size_t>(r - a) * unx, true, nx, x,
                     out + static_cast<std::size_t>(r) * unx);
    }
}

// A pass along a strided axis (y or z). Lines are taken kBlock at a time, kBlock consecutive x
// positions together: the gather and the scatter then read and write whole cache lines
// (kBlock floats = 64 bytes) instead of one float per cache line, which is what makes these
// passes memory-bound on bandwidth rather than on latency. finalSqrt fuses the square root of
// distanceTransform into the last pass, saving one sweep over the field.
void passStrided(std::vector<float>& sq, const Grid& g, int axis, bool finalSqrt, Progress* progress) {
    constexpr int kBlock = 16;
    const auto& d = g.dims();
    const int nx = d[0], ny = d[1], nz = d[2];
    const int n = axis == 1 ? ny : nz;
    const int nOther = axis == 1 ? nz : ny; // the third axis, looped over blocks
    const std::size_t stride = axis == 1 ? static_cast<std::size_t>(nx)
                                         : static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny);
    const std::size_t otherStride = axis == 1 ? static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny)
                                              : static_cast<std::size_t>(nx);
    const std::vector<double>& x = g.coords(axis);
    std::vector<double> x2(x.size());
    for (std::size_t i = 0; i < x.size(); ++i) x2[i] = x[i] * x[i];
    const int xBlocks = (nx + kBlock - 1) / kBlock;
    const long tasks = static_cast<long>(xBlocks) * nOther;
    std::atomic<bool> cancelled{false};
    float* data = sq.data();
#pragma omp parallel
    {
        const std::size_t un = static_cast<std::size_t>(n);
        std::vector<float> buf(un * kBlock), fs(un);
        std::vector<double> z(un + 1), fx(un);
        std::vector<int> v(un);
#pragma omp for schedule(dynamic, 16)
        for (long t = 0; t < tasks; ++t) {
            if (cancelled.load(std::memory_order_relaxed)) continue;
            if ((t & 1023) == 0 && isCancelled(progress)) {
                cancelled = true;
                continue;
            }
            const int xb = static_cast<int>(t % xBlocks);
            const int o = static_cast<int>(t / xBlocks);
            const int x0 = xb * kBlock;
            const int w = std::min(kBlock, nx - x0);
            float* base = data + static_cast<std::size_t>(x0) + static_cast<std::size_t>(o) * otherStride;
            // Gather: buf[b * n + i] is line b (x = x0 + b) at position i along the axis.
            for (int i = 0; i < n; ++i) {
                const float* src = base + static_cast<std::size_t>(i) * stride;
                for (int b = 0; b < w; ++b) buf[static_cast<std::size_t>(b) * un + static_cast<std::size_t>(i)] = src[b];
            }
            for (int b = 0; b < w; ++b) {
                float* lb = buf.data() + static_cast<std::size_t>(b) * un;
                // Lines that are all feature (0) or hold no finite value are already final.
                bool anyNonZero = false, anyFinite = false;
                for (int i = 0; i < n; ++i) {
                    anyNonZero |= lb[i] != 0.0f;
                    anyFinite |= lb[i] != kInfF;
                }
                if (anyNonZero && anyFinite) {
                    envelope1d(lb, x.data(), x2.data(), n, lb, v.data(), z.data(), fx.data(), fs.data());
                }
                if (finalSqrt)
                    for (int i = 0; i < n; ++i)
                        if (lb[i] != kInfF) lb[i] = floatDown(std::sqrt(static_cast<double>(lb[i])));
            }
            for (int i = 0; i < n; ++i) {
                float* dst = base + static_cast<std::size_t>(i) * stride;
                for (int b = 0; b < w; ++b) dst[b] = buf[static_cast<std::size_t>(b) * un + static_cast<std::size_t>(i)];
            }
        }
    }
    if (cancelled) throw Cancelled();
}

// The y and z passes on the x pass's squared distances in out.
void finishPasses(FloatField& out, bool takeSqrt, Progress* progress) {
    static const char* kStage = "distance field";
    auto& sq = out.values();
    reportProgress(progress, kStage, 1.0 / 3.0);
    if (isCancelled(progress)) throw Cancelled();
    passStrided(sq, out.grid(), 1, false, progress);
    reportProgress(progress, kStage, 2.0 / 3.0);
    if (isCancelled(progress)) throw Cancelled();
    passStrided(sq, out.grid(), 2, takeSqrt, progress);
    reportProgress(progress, kStage, 1.0);
}

FloatField transform(const Mask& feature, bool featureIsZero, bool takeSqrt, Progress* progress) {
    FloatField out(feature.grid());
    auto& sq = out.values();
    if (sq.empty()) return out;
    passX(feature, featureIsZero, sq);
    finishPasses(out, takeSqrt, progress);
    return out;
}

} // namespace

FloatField squaredDistanceTransform(const Mask& feature, Progress* progress) {
    return transform(feature, false, false, progress);
}

FloatField distanceTransform(const Mask& feature, Progress* progress) {
    return transform(feature, false, true, progress);
}

FloatField distanceToZeros(const Mask& mask, Progress* progress) { return transform(mask, true, true, progress); }

FloatField distanceToZerosBuiltInPlace(const Grid& grid, const std::function<void(std::uint8_t*)>& fillMask,
                                       Progress* progress) {
    FloatField out(grid);
    auto& sq = out.values();
    if (sq.empty()) return out;
    static_assert(sizeof(float) == 4, "the mask takes the last quarter of the float buffer");
    // The buffer's bytes are storage for the mask until passXFromTail has read them (unsigned
    // char may alias any object); passXFromTail then writes every float of the buffer.
    fillMask(reinterpret_cast<std::uint8_t*>(sq.data()) + 3 * sq.size());
    if (isCancelled(progress)) throw Cancelled();
    passXFromTail(grid, sq);
    finishPasses(out, true, progress);
    return out;
}

} // namespace vcnav
