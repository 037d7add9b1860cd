#include "vcnav/engine/volume.hpp"

#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <sstream>
#include <unistd.h>

#if defined(__linux__)
#include <sys/mman.h>
#endif

namespace vcnav {

const char* toString(GridKind kind) {
    switch (kind) {
    case GridKind::Cubic: return "cubic";
    case GridKind::Regular: return "regular";
    case GridKind::Rectilinear: return "rectilinear";
    }
    return "unknown";
}

namespace {
void checkDirection(const glm::dmat3& d) {
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)
            if (!std::isfinite(d[c][r])) throw InputError("direction matrix is not finite");
    const glm::dmat3 p = glm::transpose(d) * d;
    for (int c = 0; c < 3; ++c)
        for (int r = 0; r < 3; ++r)
            if (std::abs(p[c][r] - (c == r ? 1.0 : 0.0)) > 1e-3)
                throw InputError("direction matrix is not orthonormal");
}
void checkOrigin(const glm::dvec3& o) {
    if (!std::isfinite(o.x) || !std::isfinite(o.y) || !std::isfinite(o.z))
        throw InputError("origin is not finite");
}
} // namespace

Grid Grid::uniform(std::array<int, 3> dims, glm::dvec3 spacing, glm::dvec3 origin, glm::dmat3 direction) {
    Grid g;
    for (int a = 0; a < 3; ++a) {
        if (dims[static_cast<std::size_t>(a)] <= 0) throw InputError("grid dimension must be positive");
        if (!(std::isfinite(spacing[a]) && spacing[a] > 0.0))
            throw InputError("spacing must be finite and positive");
    }
    checkOrigin(origin);
    checkDirection(direction);
    g.dims_ = dims;
    for (int a = 0; a < 3; ++a) {
        auto& c = g.coords_[static_cast<std::size_t>(a)];
        c.resize(static_cast<std::size_t>(dims[static_cast<std::size_t>(a)]));
        for (std::size_t i = 0; i < c.size(); ++i) c[i] = static_cast<double>(i) * spacing[a];
        g.uniform_[static_cast<std::size_t>(a)] = true;
        g.spacing_[static_cast<std::size_t>(a)] = spacing[a];
    }
    g.origin_ = origin;
    g.direction_ = direction;
    g.finish();
    return g;
}

Grid Grid::rectilinear(std::array<std::vector<double>, 3> coords, glm::dvec3 origin, glm::dmat3 direction) {
    Grid g;
    checkOrigin(origin);
    checkDirection(direction);
    glm::dvec3 shift(0.0);
    for (int a = 0; a < 3; ++a) {
        auto& c = coords[static_cast<std::size_t>(a)];
        if (c.empty()) throw InputError("rectilinear axis has no coordinates");
        if (c.size() > static_cast<std::size_t>(std::numeric_limits<int>::max()))
            throw InputError("rectilinear axis too long");
        for (double v : c)
            if (!std::isfinite(v)) throw InputError("rectilinear coordinate is not finite");
        for (std::size_t i = 1; i < c.size(); ++i)
            if (!(c[i] > c[i - 1])) throw InputError("rectilinear coordinates must be strictly increasing");
        const double first = c[0];
        shift[a] = first;
        for (double& v : c) v -= first;
        g.dims_[static_cast<std::size_t>(a)] = static_cast<int>(c.size());
        // An axis whose gaps are all equal is uniform: store it exactly as i * spacing.
        bool uni = true;
        double sp = c.size() > 1 ? c.back() / static_cast<double>(c.size() - 1) : 1.0;
        for (std::size_t i = 1; i < c.size(); ++i)
            if (std::abs((c[i] - c[i - 1]) - sp) > 1e-6 * sp) uni = false;
        if (uni)
            for (std::size_t i = 0; i < c.size(); ++i) c[i] = static_cast<double>(i) * sp;
        g.uniform_[static_cast<std::size_t>(a)] = uni;
        g.spacing_[static_cast<std::size_t>(a)] = sp;
        g.coords_[static_cast<std::size_t>(a)] = std::move(c);
    }
    g.origin_ = origin + direction * shift;
    g.direction_ = direction;
    g.finish();
    return g;
}

void Grid::finish() {
    for (std::size_t a = 0; a < 3; ++a) {
        const auto& c = coords_[a];
        if (c.size() < 2) {
            minGap_[a] = maxGap_[a] = spacing_[a];
            continue;
        }
        double lo = std::numeric_limits<double>::infinity(), hi = 0.0;
        for (std::size_t i = 1; i < c.size(); ++i) {
            lo = std::min(lo, c[i] - c[i - 1]);
            hi = std::max(hi, c[i] - c[i - 1]);
        }
        minGap_[a] = lo;
        maxGap_[a] = hi;
    }
}

std::size_t Grid::voxelCount() const {
    return static_cast<std::size_t>(dims_[0]) * static_cast<std::size_t>(dims_[1]) *
           static_cast<std::size_t>(dims_[2]);
}

GridKind Grid::kind() const {
    if (!uniform_[0] || !uniform_[1] || !uniform_[2]) return GridKind::Rectilinear;
    const double s = spacing_[0];
    auto same = [s](double v) { return std::abs(v - s) <= 1e-9 * s; };
    return (same(spacing_[1]) && same(spacing_[2])) ? GridKind::Cubic : GridKind::Regular;
}

glm::dvec3 Grid::extent() const {
    return {coords_[0].back(), coords_[1].back(), coords_[2].back()};
}

double Grid::indexToLocal(int axis, double idx) const {
    const auto a = static_cast<std::size_t>(axis);
    if (uniform_[a]) return idx * spacing_[a];
    const auto& c = coords_[a];
    const int n = dims_[a];
    if (idx <= 0.0) return idx * (c[1] - c[0]);
    if (idx >= n - 1) return c[static_cast<std::size_t>(n - 1)] + (idx - (n - 1)) * (c[static_cast<std::size_t>(n - 1)] - c[static_cast<std::size_t>(n - 2)]);
    const double fl = std::floor(idx);
    const auto i = static_cast<std::size_t>(fl);
    return c[i] + (idx - fl) * (c[i + 1] - c[i]);
}

double Grid::localToIndex(int axis, double x) const {
    const auto a = static_cast<std::size_t>(axis);
    if (uniform_[a]) return x / spacing_[a];
    const auto& c = coords_[a];
    const int n = dims_[a];
    if (x <= 0.0) return x / (c[1] - c[0]);
    const double last = c[static_cast<std::size_t>(n - 1)];
    if (x >= last) return (n - 1) + (x - last) / (last - c[static_cast<std::size_t>(n - 2)]);
    // First grid line strictly above x; the cell is [it-1, it].
    const auto it = std::upper_bound(c.begin(), c.end(), x);
    const auto i = static_cast<std::size_t>(it - c.begin()) - 1;
    return static_cast<double>(i) + (x - c[i]) / (c[i + 1] - c[i]);
}

glm::dvec3 Grid::indexToLocal(glm::dvec3 idx) const {
    return {indexToLocal(0, idx.x), indexToLocal(1, idx.y), indexToLocal(2, idx.z)};
}
glm::dvec3 Grid::localToIndex(glm::dvec3 l) const {
    return {localToIndex(0, l.x), localToIndex(1, l.y), localToIndex(2, l.z)};
}

bool Grid::containsIndex(glm::dvec3 idx) const {
    for (int a = 0; a < 3; ++a)
        if (!(idx[a] >= 0.0 && idx[a] <= dims_[static_cast<std::size_t>(a)] - 1)) return false;
    return true;
}

double Grid::voxelWidthAt(glm::dvec3 idx) const {
    double w = 0.0;
    for (int a = 0; a < 3; ++a) {
        const auto sa = static_cast<std::size_t>(a);
        if (uniform_[sa] || dims_[sa] < 2) {
            w = std::max(w, spacing_[sa]);
            continue;
        }
        int i = static_cast<int>(std::floor(idx[a]));
        i = std::clamp(i, 0, dims_[sa] - 2);
        w = std::max(w, gap(a, i));
    }
    return w;
}

double Grid::maxVoxelWidth() const { return std::max({maxGap_[0], maxGap_[1], maxGap_[2]}); }

bool Grid::sameGeometry(const Grid& o) const {
    if (dims_ != o.dims_) return false;
    for (std::size_t a = 0; a < 3; ++a)
        for (std::size_t i = 0; i < coords_[a].size(); ++i)
            if (std::abs(coords_[a][i] - o.coords_[a][i]) > 1e-6) return false;
    return glm::all(glm::lessThan(glm::abs(origin_ - o.origin_), glm::dvec3(1e-6)));
}

namespace {
template <class T> float trilinear(const Image3<T>& v, glm::dvec3 idx) {
    const auto& d = v.dims();
    double f[3];
    int i0[3], i1[3];
    for (int a = 0; a < 3; ++a) {
        const int n = d[static_cast<std::size_t>(a)];
        const double x = std::clamp(idx[a], 0.0, static_cast<double>(n - 1));
        int lo = static_cast<int>(std::floor(x));
        if (lo >= n - 1) lo = std::max(0, n - 2);
        i0[a] = lo;
        i1[a] = std::min(lo + 1, n - 1);
        f[a] = std::clamp(x - lo, 0.0, 1.0);
    }
    auto at = [&](int x, int y, int z) { return static_cast<double>(v.at(x, y, z)); };
    const double c00 = at(i0[0], i0[1], i0[2]) * (1 - f[0]) + at(i1[0], i0[1], i0[2]) * f[0];
    const double c10 = at(i0[0], i1[1], i0[2]) * (1 - f[0]) + at(i1[0], i1[1], i0[2]) * f[0];
    const double c01 = at(i0[0], i0[1], i1[2]) * (1 - f[0]) + at(i1[0], i0[1], i1[2]) * f[0];
    const double c11 = at(i0[0], i1[1], i1[2]) * (1 - f[0]) + at(i1[0], i1[1], i1[2]) * f[0];
    const double c0 = c00 * (1 - f[1]) + c10 * f[1];
    const double c1 = c01 * (1 - f[1]) + c11 * f[1];
    return static_cast<float>(c0 * (1 - f[2]) + c1 * f[2]);
}
} // namespace

float sampleTrilinear(const Volume& v, glm::dvec3 idx) { return trilinear(v, idx); }
float sampleTrilinear(const FloatField& f, glm::dvec3 idx) { return trilinear(f, idx); }
float sampleWorld(const Volume& v, glm::dvec3 world) { return trilinear(v, v.grid().worldToIndex(world)); }

namespace detail {
void adviseHugePages(void* p, std::size_t bytes) {
#if defined(__linux__) && defined(MADV_HUGEPAGE)
    constexpr std::uintptr_t kHuge = std::uintptr_t{2} << 20;
    if (p == nullptr || bytes < 4 * kHuge) return;
    const auto a = reinterpret_cast<std::uintptr_t>(p);
    const std::uintptr_t lo = (a + kHuge - 1) & ~(kHuge - 1), hi = (a + bytes) & ~(kHuge - 1);
    // Advice only: if the kernel refuses (THP disabled), the buffer simply uses 4 KiB pages.
    if (hi > lo) (void)madvise(reinterpret_cast<void*>(lo), hi - lo, MADV_HUGEPAGE);
#else
    (void)p;
    (void)bytes;
#endif
}
} // namespace detail

std::size_t physicalMemoryBytes() {
    const long pages = sysconf(_SC_PHYS_PAGES);
    const long page = sysconf(_SC_PAGE_SIZE);
    if (pages <= 0 || page <= 0) return 0;
    return static_cast<std::size_t>(pages) * static_cast<std::size_t>(page);
}

std::size_t checkVolumeSize(std::array<std::int64_t, 3> dims, std::size_t bytesPerVoxel, double headroom) {
    constexpr std::int64_t kMaxDim = 65536;
    for (auto d : dims) {
        if (d <= 0) {
            std::ostringstream s;
            s << "volume dimensions " << dims[0] << "x" << dims[1] << "x" << dims[2] << " are not positive";
            throw InputError(s.str());
        }
        if (d > kMaxDim) {
            std::ostringstream s;
            s << "volume dimension " << d << " exceeds the supported maximum of " << kMaxDim;
            throw InputError(s.str());
        }
    }
    // Each dim <= 2^16, so the product <= 2^48 fits in 64 bits; bytes may not.
    const auto voxels = static_cast<std::uint64_t>(dims[0]) * static_cast<std::uint64_t>(dims[1]) *
                        static_cast<std::uint64_t>(dims[2]);
    const long double need = static_cast<long double>(voxels) * bytesPerVoxel * headroom;
    const std::size_t mem = physicalMemoryBytes();
    if (need > static_cast<long double>(std::numeric_limits<std::size_t>::max()) ||
        (mem > 0 && need > static_cast<long double>(mem))) {
        std::ostringstream s;
        s << "volume " << dims[0] << "x" << dims[1] << "x" << dims[2] << " needs about "
          << static_cast<double>(need / (1024.0L * 1024.0L * 1024.0L)) << " GiB to process, this machine has "
          << static_cast<double>(mem) / (1024.0 * 1024.0 * 1024.0) << " GiB";
        throw InputError(s.str());
    }
    return static_cast<std::size_t>(voxels);
}

} // namespace vcnav
