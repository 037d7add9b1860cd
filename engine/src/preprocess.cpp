#include "vcnav/engine/preprocess.hpp"

#include "vcnav/engine/centerline.hpp"
#include "vcnav/engine/distance_transform.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/engine/renderer.hpp"

#include <sys/resource.h>

#if defined(__GLIBC__)
#include <malloc.h>
#endif

#include <algorithm>
#include <chrono>

namespace vcnav {
namespace {

std::size_t peakRssBytes() {
    rusage u{};
    if (getrusage(RUSAGE_SELF, &u) != 0) return 0;
    return static_cast<std::size_t>(u.ru_maxrss) * 1024u; // Linux: kilobytes
}

// The sub-grid [lo, lo + dims) of g: same spacings (or coordinates), origin moved to voxel lo.
Grid subGrid(const Grid& g, std::array<int, 3> lo, std::array<int, 3> dims) {
    const glm::dvec3 origin = g.localToWorld(glm::dvec3(g.coord(0, lo[0]), g.coord(1, lo[1]), g.coord(2, lo[2])));
    if (g.axisUniform(0) && g.axisUniform(1) && g.axisUniform(2))
        return Grid::uniform(dims, g.spacingVec(), origin, g.direction());
    std::array<std::vector<double>, 3> c;
    for (int a = 0; a < 3; ++a)
        for (int i = 0; i < dims[static_cast<std::size_t>(a)]; ++i)
            c[static_cast<std::size_t>(a)].push_back(g.coord(a, lo[static_cast<std::size_t>(a)] + i));
    // rectilinear() folds the first coordinate into the origin: pass the CT's own origin.
    return Grid::rectilinear(c, g.origin(), g.direction());
}

double cpuNow() {
    rusage u{};
    if (getrusage(RUSAGE_SELF, &u) != 0) return 0.0;
    return static_cast<double>(u.ru_utime.tv_sec + u.ru_stime.tv_sec) +
           1e-6 * static_cast<double>(u.ru_utime.tv_usec + u.ru_stime.tv_usec);
}

// Wall and CPU time per stage: on a shared machine the wall time depends on the load, the CPU
// time much less (wall on an idle machine with N cores >= CPU / N).
class Stopwatch {
public:
    explicit Stopwatch(std::vector<StageTiming>& out) : out_(out) {}
    void lap(const std::string& stage) {
        const auto now = std::chrono::steady_clock::now();
        const double cpu = cpuNow();
        out_.push_back({stage, std::chrono::duration<double>(now - t_).count(), cpu - cpu_, peakRssBytes()});
        t_ = now;
        cpu_ = cpu;
    }

private:
    std::vector<StageTiming>& out_;
    std::chrono::steady_clock::time_point t_ = std::chrono::steady_clock::now();
    double cpu_ = cpuNow();
};

} // namespace

Mask emptyMaskFromRenderDistance(const FloatField& renderDistance) {
    Mask m(renderDistance.grid(), 0);
    const float* d = renderDistance.data();
    std::uint8_t* o = m.data();
    const long n = static_cast<long>(m.size());
#pragma omp parallel for schedule(static)
    for (long i = 0; i < n; ++i) o[i] = d[i] > 0.0f ? 1 : 0;
    return m;
}

bool sameEmptySet(const TransferFunction& a, const TransferFunction& b, int minHu, int maxHu) {
    for (int h = minHu; h <= maxHu; ++h) {
        if (a.anyOpacityIn(h, h) != b.anyOpacityIn(h, h)) return false;
        if (h < maxHu && a.anyOpacityIn(h, h + 1) != b.anyOpacityIn(h, h + 1)) return false;
    }
    return true;
}

bool updateTransferFunction(PreprocessResult& result, const TransferFunction& oldTf, const TransferFunction& newTf,
                            Progress* progress) {
    const auto& v = result.renderVolume.values();
    if (v.empty()) return false;
    const auto [lo, hi] = std::minmax_element(v.begin(), v.end());
    if (!result.renderDistance.empty() && sameEmptySet(oldTf, newTf, *lo, *hi)) return false;
    FloatField d = computeRenderDistance(result.renderVolume, newTf, progress);
    // A result without an empty mask (keepEmptyMask = false) stays without one.
    if (!result.empty.empty()) result.empty = emptyMaskFromRenderDistance(d);
    result.renderDistance = std::move(d);
    return true;
}

std::string whyNoCenterline(const PreprocessResult& r) {
    if (r.lumenComponents == 0) return std::string(kNoLumenFound) + "; give a --seed in the lumen";
    for (const std::string& n : r.notes)
        if (n.find("too narrow for the clearance") != std::string::npos)
            return "the lumen found is everywhere narrower than the clearance the camera keeps (two voxel widths "
                   "from the wall): there is no centerline to fly along";
    return "the lumen found gives no centerline; give a --seed in the lumen";
}

PreprocessResult preprocess(const Volume& ct, const PreprocessOptions& options, Progress* progress) {
    Volume copy = ct;
    return preprocess(std::move(copy), options, progress);
}

PreprocessResult preprocess(Volume&& ct, const PreprocessOptions& options, Progress* progress) {
    options.tf.validate();
    PreprocessResult r;
    Stopwatch watch(r.timings);
    r.renderVolume = std::move(ct);
    const Grid& g = r.renderVolume.grid();

    // 1. Lumen (and cleansing of renderVolume in place: segmentLumen writes a voxel only after
    //    its last read of it).
    SegmentationOptions so = options.segmentation;
    so.seedsWorld = options.seedsWorld;
    so.cleansing = options.cleansing;
    Segmentation seg = segmentLumen(r.renderVolume, so, options.cleansing ? &r.renderVolume : nullptr, progress);
    r.lumen = std::move(seg.lumen);
    r.components = seg.components;
    r.fluidVoxels = seg.fluidVoxels;
    r.notes = seg.notes;
    r.lumenComponents = static_cast<int>(seg.components.size());
    std::size_t lumenVoxels = 0;
    for (std::uint8_t v : r.lumen.values()) lumenVoxels += v;
    r.lumenVolumeMl = static_cast<double>(lumenVoxels) * g.spacing(0) * g.spacing(1) * g.spacing(2) / 1000.0;
    watch.lap("segmentation");

    // 2. Navigation field, only in the lumen's bounding box grown by one voxel. Exact: for a
    //    lumen voxel p in the box B and any non-lumen voxel q outside it, the voxel q' = q
    //    clamped into B is on B's outer layer, which holds no lumen (the lumen's box is one
    //    voxel inside it, or q' lies on the grid border where q = q' on that axis), and
    //    |p - q'| <= |p - q| axis by axis because clamping toward a box that holds p never
    //    moves a coordinate away from p's. So the nearest non-lumen voxel of every lumen voxel
    //    is found inside B.
    if (lumenVoxels > 0) {
        std::array<int, 3> lo{1 << 30, 1 << 30, 1 << 30}, hi{-1, -1, -1};
        for (const auto& c : r.components)
            for (std::size_t a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], c.lo[a]);
                hi[a] = std::max(hi[a], c.hi[a]);
            }
        // The speck filling only fills islands strictly inside these boxes, so they hold the lumen.
        std::array<int, 3> dims{};
        for (std::size_t a = 0; a < 3; ++a) {
            lo[a] = std::max(0, lo[a] - 1);
            hi[a] = std::min(g.dim(static_cast<int>(a)) - 1, hi[a] + 1);
            dims[a] = hi[a] - lo[a] + 1;
        }
        Mask box(subGrid(g, lo, dims), 0);
        for (int k = 0; k < dims[2]; ++k)
            for (int j = 0; j < dims[1]; ++j)
                std::copy_n(&r.lumen.at(lo[0], lo[1] + j, lo[2] + k), dims[0], &box.at(0, j, k));
        r.navDistance = distanceToZeros(box, progress);
        r.navOffset = lo;
        r.navDims = dims;
    }
    watch.lap("navigation field");

    // 3. Centerline through the components in order.
    if (lumenVoxels > 0) {
        std::vector<std::array<int, 3>> voxels;
        for (const auto& c : r.components) voxels.push_back(c.voxel);
        CenterlineOptions co;
        co.speedMmPerS = options.centerlineSpeedMmPerS;
        CenterlineResult cl = computeCenterline(r.lumen, r.navDistance, r.navOffset, voxels, co, progress);
        r.centerline = std::move(cl.path);
        r.centerlineLengthMm = cl.lengthMm;
        r.centerlineMinClearanceVoxels = cl.minClearanceVoxels;
        for (auto& n : cl.notes) r.notes.push_back(std::move(n));
    }
    // Released here, before the render field, so that it is not live at the peak (the centerline,
    // its last user in here, is done).
    if (!options.keepNavigationField) r.navDistance = FloatField();
    watch.lap("centerline");

    // 4. Render field for the transfer function (the empty mask is built and consumed inside
    //    it), then the empty mask, read back from the field (exact, emptyMaskFromRenderDistance).
    //    The render field sets the peak: give the heap memory that the earlier stages freed back
    //    to the system first (glibc keeps up to 64 MiB of freed heap resident otherwise).
#if defined(__GLIBC__)
    malloc_trim(0);
#endif
    r.renderDistance = computeRenderDistance(r.renderVolume, options.tf, progress); // sets the peak
    watch.lap("render field");
    if (options.keepEmptyMask) r.empty = emptyMaskFromRenderDistance(r.renderDistance);
    watch.lap("empty mask");
    r.peakMemoryBytes = peakRssBytes();
    return r;
}

} // namespace vcnav
