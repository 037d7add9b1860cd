#pragma once
// Internals of the ray caster shared by renderer.cpp (PRC, DFB, ORACLE, the tile loop) and
// renderer_leap.cpp (LEAP). Not a public header.
//
// One rule holds everything together (DESIGN.md sec. 3): a sample is a function of (ray, k)
// alone. Every mode computes t_k = t0 + k*step, p = o + t_k*d and evaluates p with the same
// inline functions below, so equal k gives an equal sample, bit for bit, and a mode that skips
// only samples of opacity exactly 0 composites exactly what PRC composites.
#include "vcnav/engine/renderer.hpp"

#include <omp.h>

#include <algorithm>
#include <atomic>
#include <bit>
#include <cmath>
#include <cstdint>
#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <limits>
#include <vector>

#if defined(__SSE2__)
#include <emmintrin.h>
#endif

// The per-sample functions inline into every pass's ray loop: left to itself GCC kept march
// (and gradientAt inside it) out of line in LEAP's cast (perf, pipe 256x256), a call per ray
// and per shaded sample; PRC's and DFB's loops had them inline.
#if defined(__GNUC__)
#define VCNAV_HOT [[gnu::always_inline]]
#else
#define VCNAV_HOT
#endif

namespace vcnav::detail {

// Local mm -> (cell index, fraction) along one axis. Uniform axes divide; rectilinear axes
// look the cell up in a bucket table whose buckets are no wider than the smallest gap, so a
// bucket holds at most one grid line and the lookup is a table read plus at most a step or two.
struct AxisLookup {
    int n = 1;
    bool uniform = true;
    double inv = 1.0; // 1 / spacing (uniform axes)
    double extent = 0.0;
    std::vector<double> coord;  // grid-line coordinates (mm, local)
    std::vector<double> gap;    // coord[i+1] - coord[i]; {0} on a one-voxel axis
    std::vector<double> invGap; // 1 / gap
    std::vector<float> gapF;    // gap as float (DFB offsets)
    std::vector<int> bucket;    // rectilinear: the cell holding the start of each bucket
    double bucketInv = 0.0;
    // Central differences at voxel i: (v[hi] - v[lo]) * cdInv, one-sided at the ends.
    std::vector<int> cdLo, cdHi;
    std::vector<float> cdInv;

    void build(const Grid& g, int axis);

    // Clamps x into [0, extent] first, so no sample is ever read outside the volume even when
    // rounding puts a position a hair outside the box the ray was clipped to.
    inline void locate(double x, int& i, float& f) const {
        if (n < 2 || !(x > 0.0)) { // also catches NaN
            i = 0;
            f = 0.0f;
            return;
        }
        if (x >= extent) {
            i = n - 2;
            f = 1.0f;
            return;
        }
        if (uniform) {
            const double xi = x * inv;
            int c = static_cast<int>(xi);
            if (c > n - 2) c = n - 2;
            i = c;
            f = std::min(1.0f, static_cast<float>(xi - c));
            return;
        }
        int b = static_cast<int>(x * bucketInv);
        if (b >= static_cast<int>(bucket.size())) b = static_cast<int>(bucket.size()) - 1;
        int c = bucket[static_cast<std::size_t>(b)];
        while (c < n - 2 && x >= coord[static_cast<std::size_t>(c) + 1]) ++c;
        while (c > 0 && x < coord[static_cast<std::size_t>(c)]) --c;
        i = c;
        f = std::clamp(static_cast<float>((x - coord[static_cast<std::size_t>(c)]) * invGap[static_cast<std::size_t>(c)]),
                       0.0f, 1.0f);
    }
};

// The camera of one frame in grid-local space (DESIGN.md sec. 3).
struct FrameCtx {
    glm::dvec3 eye{0.0}, F{0.0, 0.0, 1.0}, U{0.0, -1.0, 0.0}, R{1.0, 0.0, 0.0}; // local
    double f = 1.0; // focal length in pixels
    int W = 0, H = 0;
    double step = 0.5;
    float et = 0.98f;
    float cueInv2 = 0.0f; // 1 / depthCueMm^2
    double fovDeg = 90.0;
    // The ray direction's screen offsets of DESIGN.md sec. 3, ((i + 0.5) - W/2) / f per column
    // and ((j + 0.5) - H/2) / f per row, the same divisions once per frame instead of twice per
    // ray (Renderer::Impl::render fills them; a copy of the context kept past its frame, as
    // prevCtx, must not make rays).
    const double* colA = nullptr;
    const double* rowB = nullptr;
};

struct Ray {
    glm::dvec3 o{0.0}, d{0.0, 0.0, 1.0};
    glm::dvec3 invD{0.0}; // 1/d per axis (inf where d is 0)
    double t0 = 0.0;
    std::int64_t kEnd = 0; // samples k = 0 .. kEnd-1; 0 when the ray misses the box
};

struct Sample {
    int i = 0, j = 0, k = 0;
    float fx = 0, fy = 0, fz = 0;
    std::size_t base = 0; // linear index of the cell's lowest corner
};

// Where approach8 stopped a ray: the sample it evaluated there (its cell, fractions and HU,
// computed as locate() and huAt() compute them), for march to take over without evaluating it
// again. valid: the ray stopped before its end at a sample of a visible cell.
struct ApproachStop {
    Sample s;
    float hu = 0.0f;
    bool valid = false;
};

struct Accum {
    float r = 0, g = 0, b = 0, a = 0;
    float depth = -1.0f;
    std::int64_t cell = -1;
    std::int64_t firstK = -1;
    std::uint64_t samples = 0, shaded = 0, jumps = 0, approach = 0;
    bool terminated = false;
    // Passages (LeapOptions::recordPassages; DFB's and LEAP's rays only, up to the first hit or
    // the end of a ray that hits nothing):
    // visCell, the cell of the ray's first sample in a visible cell; visK, the k of its latest
    // such sample (-1: none yet); passage, a sample outside every visible cell came between two
    // samples in visible cells, i.e. the ray went through visible cells without a hit and out
    // again before it hit (a shell thinner than a step under a narrow-band transfer function).
    std::int64_t visCell = -1;
    std::int64_t visK = -1;
    std::int64_t visK0 = -1; // the k of visCell's sample (-1: none)
    bool passage = false;
    // Called for a sample in a visible cell before the first hit; idempotent for one k (approach8
    // and march may both see the sample where approach8 stopped).
    void noteVisible(std::int64_t k, std::size_t base) {
        if (visK < 0) {
            visCell = static_cast<std::int64_t>(base);
            visK0 = k;
        } else if (k > visK + 1) passage = true;
        visK = k;
    }
    // The cell the next frame's reprojection takes for this ray (Renderer::Impl::historyCells):
    // with passages, the first visible cell where the ray went through visible cells before its
    // hit, or sampled visible cells and hit nothing at all (measured: without the latter, a
    // +-10 HU tent left 10 missed first hits in Leap.PassagesThroughThinShellsAreRecorded, all
    // at pixels whose previous ray had stepped through a shell and hit nothing: the pixel was
    // covered only by its neighbours' farther cells).
    [[nodiscard]] bool recordsPassage() const { return visK >= 0 && (cell < 0 || passage); }
    [[nodiscard]] std::int64_t historyCell(bool passages) const { return passages && recordsPassage() ? visCell : cell; }
};

// The central differences at the 8 corners of recently shaded interior cells, per thread
// (gradientAt): a cell is seen by many neighbouring rays (at 256x256 and a 90-degree view a
// wall 20 mm away puts a 1 mm cell under about 6 x 6 pixels), and by consecutive samples of
// one ray. Direct-mapped on the cell's index; an entry is valid only for the frame that wrote
// it (frame numbers are unique across renderers, so no frame reads another volume's entry).
// 256 entries of 112 bytes: 28 KiB, about an L1 data cache. Measured: README "Renderer".
struct GradCache {
    static constexpr std::size_t kEntries = 256;
    struct Entry {
        std::uint64_t frame = 0; // 0: never written (frame numbers start at 1)
        std::size_t base = 0;
        float g[24]; // gx[8], gy[8], gz[8] (interiorCornerDifferences)
    };
    Entry e[kEntries];
    static std::size_t slot(std::size_t base) {
        return static_cast<std::size_t>((static_cast<std::uint64_t>(base) * 0x9E3779B97F4A7C15ull) >> 56);
    }
};
static_assert(GradCache::kEntries == 256, "slot() takes the hash's top 8 bits");

enum LutClass : std::uint8_t { kZero = 0, kPositive = 1, kMixed = 2 };

// Ray counters of one pass, summed over its rays (FrameStats takes them at the end).
struct RayTotals {
    std::uint64_t samples = 0, shaded = 0, jumps = 0, approach = 0, passages = 0;
    bool cancelled = false;
    void add(const Accum& acc) {
        samples += acc.samples;
        shaded += acc.shaded;
        jumps += acc.jumps;
        approach += acc.approach;
        passages += acc.recordsPassage();
    }
    void merge(const RayTotals& o) {
        samples += o.samples;
        shaded += o.shaded;
        jumps += o.jumps;
        approach += o.approach;
        passages += o.passages;
        cancelled = cancelled || o.cancelled;
    }
    void addTo(FrameStats& st) const {
        st.samples += samples;
        st.shadedSamples += shaded;
        st.jumps += jumps;
        st.approachSamples += approach;
        st.passageRays += passages;
        st.cancelled = st.cancelled || cancelled;
    }
};

// Per-thread ray counters summed by an OpenMP reduction (default-constructed: all zero).
#pragma omp declare reduction(merge : RayTotals : omp_out.merge(omp_in))

// The screen-tile loop every pass shares (DESIGN.md sec. 7): tiles of tileSize pixels taken
// dynamically by an OpenMP team of `threads`; per tile tileFn(tile, x0, y0, x1, y1) renders the
// pixels [x0, x1) x [y0, y1) and returns their ray counters. A set cancel flag makes the
// remaining tiles return at once (the frame is then marked cancelled).
template <class TileFn>
RayTotals forEachTileRect(int W, int H, int tileSize, int threads, const std::atomic<bool>* cancel, TileFn&& tileFn) {
    const int ts = std::max(1, tileSize);
    const int tilesX = (W + ts - 1) / ts, tilesY = (H + ts - 1) / ts;
    const int tiles = tilesX * tilesY;
    RayTotals total;
#pragma omp parallel for schedule(dynamic, 1) num_threads(threads) reduction(merge : total)
    for (int tile = 0; tile < tiles; ++tile) {
        if (cancel && cancel->load(std::memory_order_relaxed)) {
            total.cancelled = true;
            continue;
        }
        const int x0 = (tile % tilesX) * ts, y0 = (tile / tilesX) * ts;
        total.merge(tileFn(tile, x0, y0, std::min(W, x0 + ts), std::min(H, y0 + ts)));
    }
    return total;
}

// forEachTileRect one ray at a time: per tile beginTile(tile), then per pixel
// pixel(tile, x, y, idx), which returns the ray's Accum for the totals.
template <class BeginTile, class Pixel>
RayTotals forEachTile(int W, int H, int tileSize, int threads, const std::atomic<bool>* cancel, BeginTile&& beginTile,
                      Pixel&& pixel) {
    return forEachTileRect(W, H, tileSize, threads, cancel, [&](int tile, int x0, int y0, int x1, int y1) {
        beginTile(tile);
        RayTotals t;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1; ++x)
                t.add(pixel(tile, x, y, static_cast<std::size_t>(y) * static_cast<std::size_t>(W) + static_cast<std::size_t>(x)));
        return t;
    });
}

} // namespace vcnav::detail

namespace vcnav {

struct Renderer::Impl {
    using Ray = detail::Ray;
    using Sample = detail::Sample;
    using Accum = detail::Accum;
    using ApproachStop = detail::ApproachStop;
    using FrameCtx = detail::FrameCtx;

    explicit Impl(const Scene& scene);

    const Volume* vol = nullptr;
    const FloatField* dist = nullptr;
    TransferFunction tf;
    detail::AxisLookup ax[3];
    int nx = 1, ny = 1, nz = 1;
    std::size_t ox = 0, oy = 0, oz = 0; // offsets to the +1 neighbour (0 on one-voxel axes)
    glm::dvec3 extent{0.0};
    double halfDiagMax = 0.0; // H: largest cell half-diagonal (mm)
    double gapMax = 0.0; // the largest gap between neighbouring voxel centres on any axis (0 for one voxel)
    double slackMm = 0.0;     // float-rounding slack of a DFB jump (see dfbFree)
    // The render field quantised for the jump loop: floor(D * 32) in uint16 (1/32 mm units,
    // saturating at 65535), i.e. rounded toward zero again, so never above D: the margin proof
    // holds unchanged, and the field takes half the memory traffic of float.
    std::vector<std::uint16_t> distQ;

    // Transfer-function tables over integer HU (see buildLut).
    int minHU = 0, maxHU = 0;
    std::vector<float> lutA, lutR, lutG, lutB; // entries at HU = minHU + h, h in [0, range]
    std::vector<std::uint8_t> lutClass;        // bucket [minHU + h, minHU + h + 1]
    // One bit per cell (named by its lowest corner): may a sample in it have opacity > 0? Same
    // rule as computeEmptyMask (TF positive somewhere in [min corner, max corner]). A sample in
    // an invisible cell has opacity exactly 0 (huAt stays in the corner range), so a mode may
    // return 0 for it without interpolating. DFB and LEAP do; PRC, pure ray casting,
    // interpolates and gets the same 0, so the property tests (DFB == PRC bit for bit) check
    // this bit as well.
    std::vector<std::uint64_t> cellVisible;
    // One bit per cell: the cell and every cell sharing a corner with it are invisible (all 8
    // corners are empty voxels), so the whole 3x3x3 block of cells around it is free.
    std::vector<std::uint64_t> cellDeepEmpty;
    bool cellSkip = true; // this frame's RenderSettings::cellSkip
    // This frame's number, unique across all renderers of the process (GradCache's key).
    std::uint64_t frameNumber = 0;
    double invStep = 2.0; // this frame's 1 / step
    std::int64_t blockSkipBeaten = 0; // ceil(6 H / step) + 1: no block skip is this long (march)
    void buildCellVisibility();
    // The visibility rule for a range [lo, hi] of integer HU (offsets from minHU): the point lo
    // itself when lo == hi, else some HU bucket [h, h+1] in the range with opacity > 0. Shared
    // by the cell bits (buildCellVisibility) and LEAP's sub-cell depth (visibleSubBox).
    // visPrefix[h]: the buckets q < h with lutClass != kZero; visPoint[h]: opacity at minHU + h.
    std::vector<std::uint32_t> visPrefix;
    std::vector<std::uint8_t> visPoint;
    inline bool huRangeMayBeVisible(std::size_t lo, std::size_t hi) const {
        return lo == hi ? visPoint[lo] != 0 : visPrefix[hi] > visPrefix[lo];
    }
    // LEAP's sub-cell depth (LeapOptions::subCellDepth): narrows [lo, hi] (the cell's box in
    // local mm, lowest corner at grid index (i, j, k)) to the box of the cell's parts that may
    // hold a sample with opacity > 0, with parts[a] parts per axis.
    void visibleSubBox(std::size_t base, int i, int j, int k, const int parts[3], glm::dvec3& lo,
                       glm::dvec3& hi) const;
    inline bool cellIsDeepEmpty(std::size_t base) const { return (cellDeepEmpty[base >> 6] >> (base & 63)) & 1u; }
    inline bool cellMayBeVisible(std::size_t base) const {
        return (cellVisible[base >> 6] >> (base & 63)) & 1u;
    }
    double lutStep = -1.0;
    double alphaExponent = 1.0; // step / opacity unit

    // ORACLE's record of visible samples (untimed pass), per tile.
    std::vector<std::vector<std::int32_t>> oracleK;
    std::vector<std::uint32_t> oracleBegin, oracleCount;

    // LEAP history: the previous frame's cell buffer and camera.
    bool hasHistory = false;
    std::vector<std::int64_t> prevCells;
    // This frame's cell buffer for the next frame (writePixel; swapped into prevCells at the end
    // of a frame). Frame::cells holds each ray's first-hit cell; this holds the same cell except
    // for a ray that went through visible cells without a hit and out again before its first hit,
    // or sampled visible cells and hit nothing (Accum::recordsPassage, LeapOptions::recordPassages):
    // that ray records the first visible cell it sampled, the paper's "object cell firstly
    // encountered by the ray" (sec. 2). Why: under a
    // transfer function whose opacity is a narrow HU band, a surface's visible shell can be
    // thinner than a step; a ray can step over it (its samples' HU on both sides of the band)
    // and hit something farther, while a neighbouring ray of the next frame samples inside the
    // band. With the first-hit cell, that farther cell's footprint started the new ray beyond the
    // shell (measured: a 50-HU tent missed 196 first hits on the floating objects at 64x64). A
    // ray that steps through the shell and hits nothing left its pixel to its neighbours'
    // farther cells in the same way.
    // The cells of the shell are visible cells (the band lies within their corners' HU range),
    // and a sample in a visible cell is never passed over by the field, the cell bits or the
    // block skip, so the ray sees them; only the kZero class test passes over such samples, and
    // approach8 notes them before it does. Where nothing follows but the ray's own hit (every
    // ordinary wall: visible cells, then the hit) the record is the first-hit cell as before.
    // Only under a transfer function with a closed band (closedBand: opacity 0 again at HU above
    // some HU with opacity > 0, within the volume's range) can a ray go through a surface's whole
    // visible layer and out into tissue beyond it. Under a ramp (the presets) the passages are
    // grazes of the wall's edge, which the footprints' margins already cover: measured (256x256,
    // 1 thread, the colon phantom's frames 0:60, three alternating rounds, colon preset),
    // recording them too took approach samples per ray from 10.20 to 10.72 and LEAP/ORACLE from
    // 1.80-1.81 to 1.84-1.91, with no missed first hit either way; so they are not recorded there.
    // Written by disjoint pixels from several threads, like Frame's buffers.
    mutable std::vector<std::int64_t> historyCells;
    bool closedBand = false;
    bool recordPassages = false; // this frame: LeapOptions::recordPassages and closedBand
    std::vector<float> prevDepth; // the previous frame's depth map (LeapOptions::hitMesh)
    struct MeshPoints { // the previous first-hit points in the current camera's frame (hitMesh)
        std::vector<float> x, y, z, u, v; // camera coordinates from the eye; image (state 1)
        std::vector<std::uint8_t> state;  // 0: no hit, 1: in front of the eye plane, 2: on or behind it
        void resize(std::size_t n) {
            for (auto* a : {&x, &y, &z, &u, &v}) a->resize(n);
            state.resize(n);
        }
    } mesh;
    std::vector<float> meshPad, meshRow; // hitMesh: the bordered footprint buffer, the row pass
    FrameCtx prevCtx;
    std::vector<double> rayColA, rayRowB; // this frame's FrameCtx::colA, rowB
    // LEAP scratch (sized once per image size).
    std::vector<float> depthBuf;            // reprojected depth, +inf = hole
    std::vector<std::uint8_t> pixelDone;    // detection: 1 probed (final colour written), 2 probed and marked (floods)
    std::vector<std::uint8_t> pixelVisited; // detection: probed
    std::vector<std::int32_t> pixelUnique;  // previous pixel -> unique cell index (-1 none)
    // LEAP's unique cells (renderer_leap.cpp, stage 1): one bit per cell, set while a frame's
    // list is built and all zero between frames; each thread's claimed cells; the list, thread
    // after thread; and for the hole check, the list's cells to their index (open addressing).
    std::vector<std::uint64_t> cellSeen;
    struct Claimed {
        std::vector<std::int64_t> cells; // the first n are this frame's (never shrunk)
        std::size_t n = 0;
    };
    std::vector<Claimed> claimed;
    std::vector<std::int64_t> uniqueOrder;
    std::vector<std::int64_t> indexTable;
    std::vector<std::int32_t> indexSlot;
    struct CellProj {
        std::int64_t cell;
        double uPrev, vPrev, uCur, vCur; // centre projected in the previous / current frame
        double x, y, z, d, r, maxGap;    // current camera coordinates, distance, sphere radius
        glm::dvec3 lo, hi;               // the cell's box relative to the current eye (local)
        bool zPos;
        bool discard;
    };
    std::vector<CellProj> unique;
    // A unique cell's footprint (LEAP stage 3a): pixels [x0, x1] x [y0, y1] at depth l; the circle
    // also tests (x - u)^2 + (y - v)^2 <= R2 at pixel centres; kExact computes each pixel's depth
    // from the cell's box (unique[q], same index).
    struct Footprint {
        int x0 = 0, x1 = -1, y0 = 0, y1 = -1;
        float l = 0.0f;
        enum Kind : std::uint8_t { kNone, kSquare, kCircle, kExact } kind = kNone;
        double u = 0.0, v = 0.0, R2 = 0.0;
    };
    std::vector<Footprint> footprints;
    std::vector<std::vector<float>> threadDepth;
    std::vector<std::int32_t> frontier, nextFrontier;

    void buildLut(double step);
    void render(const ViewParams& view, const RenderSettings& settings, Frame& out,
                const std::atomic<bool>* cancel);
    bool makeCtx(const ViewParams& view, const RenderSettings& settings, FrameCtx& c) const;
    void renderTiles(const FrameCtx& c, const RenderSettings& s, Frame& out, const std::atomic<bool>* cancel,
                     RenderMode mode);
    void oracleRecord(const FrameCtx& c, const RenderSettings& s, Frame& out, const std::atomic<bool>* cancel);
    void renderLeap(const FrameCtx& c, const RenderSettings& s, Frame& out, const std::atomic<bool>* cancel);
    // The depth buffer that thread tid of rThreads writes its footprints into: `primary` itself
    // for one thread, else its own threadDepth entry (sized beforehand), reset to holes.
    float* threadDepthBuffer(int rThreads, int tid, std::vector<float>& primary);
    // Min-merges threadDepth[0 .. rThreads) into `primary` (nothing to do for one thread).
    void mergeThreadDepth(int rThreads, int threads, std::vector<float>& primary);
    // The conservative start depths' margin of one step is a step of the previous frame, whose
    // rays recorded the cells and hit points: its first visible sample lies up to one of *its*
    // steps beyond where the ray met the surface. The step may change between frames
    // (RenderSettings is the caller's), so the margin is the larger of the two
    // (tests/engine/test_renderer_leap.cpp, StepChangeBetweenFrames).
    double marginStep(const FrameCtx& c) const { return std::max(c.step, prevCtx.step); }
    // LeapOptions::hitMesh: start depths into depthBuf from prevDepth (renderer_leap.cpp).
    void reprojectHitMesh(const FrameCtx& c, const LeapOptions& opt, int threads, std::uint64_t& patches);
    void writePixel(Frame& out, std::size_t idx, const Accum& acc) const;

    // --- per-sample functions (inline: the hot loop) ---

    inline Ray makeRay(const FrameCtx& c, int px, int py) const {
        Ray ray;
        const double a = c.colA[px];
        const double b = c.rowB[py];
        ray.o = c.eye;
        ray.d = glm::normalize(c.F + a * c.R - b * c.U);
        ray.invD = glm::dvec3(1.0) / ray.d;
        // Slab clipping against the voxel-centre box [0, extent]. An axis the ray runs parallel
        // to constrains nothing when the eye lies within the slab and rejects the ray otherwise.
        double tNear = -std::numeric_limits<double>::infinity();
        double tFar = std::numeric_limits<double>::infinity();
        for (int q = 0; q < 3; ++q) {
            if (ray.d[q] == 0.0) {
                if (ray.o[q] < 0.0 || ray.o[q] > extent[q]) return ray;
                continue;
            }
            const double inv = ray.invD[q];
            double ta = (0.0 - ray.o[q]) * inv, tb = (extent[q] - ray.o[q]) * inv;
            if (ta > tb) std::swap(ta, tb);
            tNear = std::max(tNear, ta);
            tFar = std::min(tFar, tb);
        }
        const double t0 = std::max(0.0, tNear);
        if (!(t0 <= tFar)) return ray;
        ray.t0 = t0;
        std::int64_t last = static_cast<std::int64_t>(std::floor((tFar - t0) / c.step));
        while (last > 0 && t0 + static_cast<double>(last) * c.step > tFar) --last;
        ray.kEnd = last + 1;
        return ray;
    }

    inline void locate(const glm::dvec3& p, Sample& s) const {
        ax[0].locate(p.x, s.i, s.fx);
        ax[1].locate(p.y, s.j, s.fy);
        ax[2].locate(p.z, s.k, s.fz);
        s.base = static_cast<std::size_t>(s.i) +
                 static_cast<std::size_t>(nx) * (static_cast<std::size_t>(s.j) +
                                                  static_cast<std::size_t>(ny) * static_cast<std::size_t>(s.k));
    }

    // Trilinear HU in the lerp form a + f*(b - a): with exact int16 corners and f in [0, 1],
    // rounding is monotone, so the result never leaves [min corner, max corner] (the empty-mask
    // argument needs exactly that).
    inline float huAt(const Sample& s) const {
        const std::int16_t* v = vol->data() + s.base;
        const float c000 = v[0], c100 = v[ox], c010 = v[oy], c110 = v[oy + ox];
        const float c001 = v[oz], c101 = v[oz + ox], c011 = v[oz + oy], c111 = v[oz + oy + ox];
        const float x00 = c000 + s.fx * (c100 - c000), x10 = c010 + s.fx * (c110 - c010);
        const float x01 = c001 + s.fx * (c101 - c001), x11 = c011 + s.fx * (c111 - c011);
        const float y0 = x00 + s.fy * (x10 - x00), y1 = x01 + s.fy * (x11 - x01);
        return y0 + s.fz * (y1 - y0);
    }

    // Step-corrected opacity; exactly 0 precisely where tf.opacityAt(hu) is 0 (see buildLut).
    inline float alphaOf(float hu, int& h, float& w) const {
        const float fl = std::floor(hu);
        h = static_cast<int>(fl) - minHU;
        w = hu - fl; // exact in binary floating point
        switch (lutClass[static_cast<std::size_t>(h)]) {
        case detail::kZero: return 0.0f;
        case detail::kPositive: {
            const float a0 = lutA[static_cast<std::size_t>(h)], a1 = lutA[static_cast<std::size_t>(h) + 1];
            return a0 + w * (a1 - a0);
        }
        default: return exactAlpha(hu);
        }
    }
    [[nodiscard]] float correctedAlpha(double a) const;
    float exactAlpha(float hu) const { return correctedAlpha(tf.opacityAt(static_cast<double>(hu))); }

    // Gradient: central differences at the cell's 8 corners, trilinearly interpolated. The
    // corners' differences are kept as q[8m + c]: component m (x, y, z) at corner c = a + 2b + 4d
    // at (i+a, j+b, k+d).
    // The central differences at the 8 corners of the interior cell of s (its neighbours one
    // voxel out exist on every axis: fixed offsets).
    //
    // Four corners to an SSE2 register (x86-64's baseline, so no dispatch): per slice d of the
    // cell, the x differences of its two rows (b = 0, 1) from one 64-bit read per row (voxels
    // i-1 .. i+2), the y differences from four 32-bit reads (rows j-1 .. j+2, voxels i and i+1)
    // and the z differences from four more (slices k+d-1 and k+d+1, rows j and j+1): 20 reads
    // instead of 48. Each value is the scalar formula's, bit for bit: the int16 voxels widened
    // to int32 and subtracted in integers (as the scalar code's int promotion does), the
    // difference converted to float (exact: |difference| < 2^17) and multiplied by the same
    // float cdInv (a correctly rounded single-precision product either way; no contraction in
    // the renderer's files). Sanitizer builds compare every call with the scalar formula
    // (gradientAt). Measured (256x256, 1 thread, frames 0:30, three alternating rounds, each
    // mode's time over VTK's frame by frame; docs/bench/experiments.md sec. 25): pipe ORACLE/VTK
    // 0.221-0.224 -> 0.205-0.210, LEAP/VTK 0.376-0.382 -> 0.360-0.377, DFB/VTK 0.400-0.410 ->
    // 0.379-0.396; colon LEAP/VTK 0.391-0.406 -> 0.389-0.396 (the pipe's cells are smaller in
    // the image: 40% of its gradient lookups compute the differences afresh, the colon's 6%).
    VCNAV_HOT inline void interiorCornerDifferences(const Sample& s, float* q) const {
#if defined(__SSE2__)
        const std::int16_t* p = vol->data() + s.base;
        const std::ptrdiff_t Y = nx, Z = static_cast<std::ptrdiff_t>(nx) * ny;
        auto read64 = [](const std::int16_t* a) { return _mm_loadl_epi64(reinterpret_cast<const __m128i*>(a)); };
        auto read32 = [](const std::int16_t* a) {
            std::int32_t v;
            std::memcpy(&v, a, sizeof v);
            return _mm_cvtsi32_si128(v);
        };
        // The low four int16 lanes, sign-extended to int32.
        auto widen = [](__m128i x) { return _mm_srai_epi32(_mm_unpacklo_epi16(x, x), 16); };
        const float* ix = ax[0].cdInv.data() + s.i;
        const float* iy = ax[1].cdInv.data() + s.j;
        const float* iz = ax[2].cdInv.data() + s.k;
        const __m128 IX = _mm_setr_ps(ix[0], ix[1], ix[0], ix[1]); // corners a + 2b: a = 0, 1, 0, 1
        const __m128 IY = _mm_setr_ps(iy[0], iy[0], iy[1], iy[1]); // b = 0, 0, 1, 1
        for (int d = 0; d < 2; ++d) {
            const std::int16_t* r = p + d * Z; // voxel (i, j, k+d)
            // x: rows j (b = 0) and j+1 (b = 1), voxels i-1 .. i+2; corner a: v[i+a+1] - v[i+a-1].
            const __m128i row0 = widen(read64(r - 1)), row1 = widen(read64(r + Y - 1));
            const __m128i dx = _mm_sub_epi32(_mm_unpackhi_epi64(row0, row1), _mm_unpacklo_epi64(row0, row1));
            _mm_storeu_ps(q + 4 * d, _mm_mul_ps(_mm_cvtepi32_ps(dx), IX));
            // y: corner (a, b): v[row j+b+1] - v[row j+b-1] at voxel i+a.
            const __m128i yHi = widen(_mm_unpacklo_epi32(read32(r + Y), read32(r + 2 * Y)));
            const __m128i yLo = widen(_mm_unpacklo_epi32(read32(r - Y), read32(r)));
            _mm_storeu_ps(q + 8 + 4 * d, _mm_mul_ps(_mm_cvtepi32_ps(_mm_sub_epi32(yHi, yLo)), IY));
            // z: corner (a, b): v[slice k+d+1] - v[slice k+d-1] at voxel (i+a, j+b).
            const __m128i zHi = widen(_mm_unpacklo_epi32(read32(r + Z), read32(r + Z + Y)));
            const __m128i zLo = widen(_mm_unpacklo_epi32(read32(r - Z), read32(r - Z + Y)));
            _mm_storeu_ps(q + 16 + 4 * d, _mm_mul_ps(_mm_cvtepi32_ps(_mm_sub_epi32(zHi, zLo)), _mm_set1_ps(iz[d])));
        }
#else
        interiorCornerDifferencesScalar(s, q);
#endif
    }
    // The same differences one by one: the reference interiorCornerDifferences is checked
    // against, and the code where SSE2 is not there.
    VCNAV_HOT inline void interiorCornerDifferencesScalar(const Sample& s, float* q) const {
        const std::int16_t* p = vol->data() + s.base;
        const std::ptrdiff_t X = 1, Y = nx, Z = static_cast<std::ptrdiff_t>(nx) * ny;
        const float* ix = ax[0].cdInv.data() + s.i;
        const float* iy = ax[1].cdInv.data() + s.j;
        const float* iz = ax[2].cdInv.data() + s.k;
        for (int c = 0; c < 8; ++c) {
            const int a = c & 1, b = (c >> 1) & 1, d = c >> 2;
            const std::int16_t* v = p + a * X + b * Y + d * Z;
            q[0 + c] = static_cast<float>(v[X] - v[-X]) * ix[a];
            q[8 + c] = static_cast<float>(v[Y] - v[-Y]) * iy[b];
            q[16 + c] = static_cast<float>(v[Z] - v[-Z]) * iz[d];
        }
    }

    // The same differences for any cell (one-sided at the volume's faces: cdLo, cdHi).
    inline void borderCornerDifferences(const Sample& s, float* q) const {
        const std::int16_t* base = vol->data();
        const int ci[2] = {s.i, s.i + (ox ? 1 : 0)}, cj[2] = {s.j, s.j + (oy ? 1 : 0)},
                  ck[2] = {s.k, s.k + (oz ? 1 : 0)};
        const std::size_t snx = static_cast<std::size_t>(nx), sxy = snx * static_cast<std::size_t>(ny);
        for (int c = 0; c < 8; ++c) {
            const int i = ci[c & 1], j = cj[(c >> 1) & 1], k = ck[c >> 2];
            const std::size_t row = snx * (static_cast<std::size_t>(j) + static_cast<std::size_t>(ny) * static_cast<std::size_t>(k));
            const std::size_t si = static_cast<std::size_t>(i), sj = static_cast<std::size_t>(j), sk = static_cast<std::size_t>(k);
            q[0 + c] = static_cast<float>(base[row + static_cast<std::size_t>(ax[0].cdHi[si])] - base[row + static_cast<std::size_t>(ax[0].cdLo[si])]) * ax[0].cdInv[si];
            const std::size_t colBase = si + sxy * sk;
            q[8 + c] = static_cast<float>(base[colBase + snx * static_cast<std::size_t>(ax[1].cdHi[sj])] - base[colBase + snx * static_cast<std::size_t>(ax[1].cdLo[sj])]) * ax[1].cdInv[sj];
            const std::size_t zBase = si + snx * sj;
            q[16 + c] = static_cast<float>(base[zBase + sxy * static_cast<std::size_t>(ax[2].cdHi[sk])] - base[zBase + sxy * static_cast<std::size_t>(ax[2].cdLo[sk])]) * ax[2].cdInv[sk];
        }
    }

    // Trilinear interpolation of the corners' differences at s's fractions, in the lerp form
    // of huAt. (The three components in one SSE register, lane for lane the same operations,
    // were measured no faster: 4 A/B rounds, colon 256x256.)
    VCNAV_HOT static inline void interpolateCorners(const float* q8, const Sample& s, float g[3]) {
        for (int m = 0; m < 3; ++m) {
            const float* q = q8 + 8 * m;
            const float x00 = q[0] + s.fx * (q[1] - q[0]), x10 = q[2] + s.fx * (q[3] - q[2]);
            const float x01 = q[4] + s.fx * (q[5] - q[4]), x11 = q[6] + s.fx * (q[7] - q[6]);
            const float y0 = x00 + s.fy * (x10 - x00), y1 = x01 + s.fy * (x11 - x01);
            g[m] = y0 + s.fz * (y1 - y0);
        }
    }

    // The cell's neighbours one voxel out exist on every axis (interiorCornerDifferences applies).
    inline bool isInteriorCell(const Sample& s) const {
        return s.i >= 1 && s.i + 2 < nx && s.j >= 1 && s.j + 2 < ny && s.k >= 1 && s.k + 2 < nz;
    }
    VCNAV_HOT inline void gradientAt(const Sample& s, float g[3]) const {
        if (isInteriorCell(s)) {
            // Interior cell (almost every shaded sample): fixed neighbour offsets. The corners'
            // differences depend on the cell only: kept in this thread's GradCache.
            [[gnu::tls_model("initial-exec")]] static thread_local detail::GradCache cache;
            detail::GradCache::Entry& en = cache.e[detail::GradCache::slot(s.base)];
            if (en.base != s.base || en.frame != frameNumber) {
                en.base = s.base;
                en.frame = frameNumber;
                interiorCornerDifferences(s, en.g);
            }
#ifdef VCNAV_CHECK_REUSED_VALUES
            // Every mode shades with this cache and these differences, so comparing modes cannot
            // see a wrong corner: sanitizer builds compute all eight afresh, one by one (the
            // scalar formula), and compare, bit for bit.
            {
                float fresh[24];
                interiorCornerDifferencesScalar(s, fresh);
                if (std::memcmp(fresh, en.g, sizeof fresh) != 0) {
                    std::fprintf(stderr, "gradientAt: a kept corner difference is not the one computed afresh\n");
                    std::abort();
                }
            }
#endif
            interpolateCorners(en.g, s, g);
            return;
        }
        float q[24];
        borderCornerDifferences(s, q);
        interpolateCorners(q, s, g);
    }

    // Headlight shading (light at the eye, diffuse + specular), depth cueing, front-to-back
    // compositing. Returns true when the ray reached the early-termination opacity.
    VCNAV_HOT inline bool shadeComposite(const FrameCtx& c, const Ray& ray, const Sample& s, double t, float a, int h,
                               float w, Accum& acc) const {
        ++acc.shaded;
        float g[3];
        gradientAt(s, g);
        const float len2 = g[0] * g[0] + g[1] * g[1] + g[2] * g[2];
        float ndl = 1.0f;
        if (len2 > 0.0f) {
            const float dot = g[0] * static_cast<float>(ray.d.x) + g[1] * static_cast<float>(ray.d.y) +
                              g[2] * static_cast<float>(ray.d.z);
            ndl = std::min(1.0f, std::abs(dot) / std::sqrt(len2)); // two-sided
        }
        const float n2 = ndl * ndl, n4 = n2 * n2, n8 = n4 * n4, n16 = n8 * n8;
        const float spec = n16 * n4; // (N.H)^20 with H = L for a headlight
        const float tf32 = static_cast<float>(t);
        const float cue = 1.0f / (1.0f + tf32 * tf32 * c.cueInv2);
        const std::size_t hh = static_cast<std::size_t>(h);
        const float cr = lutR[hh] + w * (lutR[hh + 1] - lutR[hh]);
        const float cg = lutG[hh] + w * (lutG[hh + 1] - lutG[hh]);
        const float cb = lutB[hh] + w * (lutB[hh + 1] - lutB[hh]);
        const float lit = (0.15f + 0.85f * ndl) * cue;
        const float sp = 0.25f * spec * cue;
        const float wgt = (1.0f - acc.a) * a;
        acc.r += wgt * (cr * lit + sp);
        acc.g += wgt * (cg * lit + sp);
        acc.b += wgt * (cb * lit + sp);
        acc.a += wgt;
        return acc.a >= c.et;
    }

    // DFB: the free distance ahead of an empty sample, from the render field (jumpOf turns it into samples).
    //
    // Margin, derived. Let p be the empty sample we stand on and q any sample with opacity > 0.
    //  (1) Footprint. q is evaluated in a cell C_q (the cell locate() picks) from its 8 corners,
    //      and its HU lies in [min corner, max corner] (huAt). Opacity > 0 there means C_q is a
    //      visible cell (TransferFunction::anyOpacityIn is exact, and alphaOf is 0 exactly where
    //      the TF is 0), so all 8 corners of C_q are non-empty voxels (computeEmptyMask). The
    //      point Q that q's trilinear weights describe lies in the closed box B_q of C_q.
    //  (2) The field bounds the distance to the whole box, not only to its corners. For a grid
    //      point v, the point of B_q nearest to v clamps each coordinate of v into the cell's
    //      range [lo_a, hi_a]. lo_a and hi_a are adjacent grid lines and v_a is itself a grid
    //      line, so the clamped coordinate is lo_a or hi_a in every case (inside the range v_a
    //      can only equal one of them). The nearest point of B_q is therefore a corner c of C_q,
    //      a non-empty voxel, and |v - Q| >= |v - c| >= the true distance from v to the nearest
    //      non-empty voxel. (An earlier version charged the footprint separately, |Q - c| <= H,
    //      the largest cell half-diagonal; this argument shows that term is not needed, which
    //      lets every jump near a wall be longer by H.)
    //  (3) Offset. We read the field at the voxel v nearest to p (per axis the nearer grid line
    //      of p's cell) and compute the offset |P - v| from p's own fractions and gaps (not a
    //      bound: the actual distance, at most p's cell half-diagonal).
    //  (4) Quantisation. D(v) is rounded toward zero (distanceTransform, then distQ's 1/32 mm
    //      units, floor again), so the true distance from v to the nearest non-empty voxel is
    //      >= D(v); with (2), |v - Q| >= D(v).
    //  Triangle inequality: |P - Q| >= |v - Q| - |P - v| >= D(v) - |P - v|.
    //  (5) Float rounding. P and Q are where the double positions o + t*d land after locate();
    //      they differ from the exact ray points by a rounding error (~1e-16 relative in the
    //      positions, ~6e-8 relative of a gap in the float fractions, ~1e-16 in |d| = 1); slackMm
    //      (>= 1e-3 mm) covers it by orders of magnitude. So every visible sample q on the ray
    //      has t_q - t_p >= free := D(v) - |P - v| - slack.
    //  Every sample strictly between p and the landing sample t_p + dk*step (dk = floor(free /
    //  step), snapped down to the t_k grid) is nearer than free, so it has opacity 0: skipping
    //  it changes nothing in compositing (adding a zero contribution is exact), and the landing
    //  sample itself is evaluated. Hence DFB is bit-identical to PRC (tests/engine/test_renderer:
    //  randomised volumes, transfer functions, all three grid kinds, cameras and fields of view).
    //  The same bound with q = p: free > 0 means no visible sample lies within free of P, so
    //  p itself has opacity 0 and need not be interpolated at all (march reads the field first).
    inline double dfbFree(const Sample& s) const {
        const int vi = s.i + ((ox && s.fx >= 0.5f) ? 1 : 0);
        const int vj = s.j + ((oy && s.fy >= 0.5f) ? 1 : 0);
        const int vk = s.k + ((oz && s.fz >= 0.5f) ? 1 : 0);
        // The offset in float: its relative rounding (~1e-7 of a few mm) is far inside slackMm.
        const float dx = std::min(s.fx, 1.0f - s.fx) * ax[0].gapF[static_cast<std::size_t>(s.i)];
        const float dy = std::min(s.fy, 1.0f - s.fy) * ax[1].gapF[static_cast<std::size_t>(s.j)];
        const float dz = std::min(s.fz, 1.0f - s.fz) * ax[2].gapF[static_cast<std::size_t>(s.k)];
        const std::uint16_t q = distQ[static_cast<std::size_t>(vi) +
                                      static_cast<std::size_t>(nx) * (static_cast<std::size_t>(vj) +
                                                                      static_cast<std::size_t>(ny) * static_cast<std::size_t>(vk))];
        const double D = static_cast<double>(q) * (1.0 / 32.0);
        return D - static_cast<double>(std::sqrt(dx * dx + dy * dy + dz * dz)) - slackMm;
    }
    // Sample positions a jump of `free` mm may advance (0: none, i.e. less than two steps).
    inline std::int64_t jumpOf(double free, std::int64_t kLeft, double step) const {
        if (!(free >= 2.0 * step)) return 0;
        if (free >= static_cast<double>(kLeft) * step) return kLeft;
        // Snap down to the t_k grid. free * (1/step) may round up by an ulp of the quotient,
        // i.e. ~1e-16 of the jump: far inside slackMm.
        return static_cast<std::int64_t>(free * invStep);
    }

    // Cell-block skip at a sample whose cell is deep-empty: every cell of the 3x3x3 block
    // around it is invisible, so every sample located in the block has opacity 0. The ray
    // starts inside the centre cell, i.e. at least one cell gap from each face of the block;
    // samples before the block exit minus slackMm lie inside the block by far more than any
    // rounding (slack times the exit axis's direction component), so locate() puts them in a
    // cell of the block. Exact like the DFB jump, and it does not lose the DFB margin, which is
    // what matters within a few voxels of the wall (RenderSettings::cellSkip).
    inline std::int64_t blockSkip(const Ray& ray, const Sample& s, const glm::dvec3& p, std::int64_t kLeft,
                                  double step) const {
        const int idx[3] = {s.i, s.j, s.k};
        double tExit = std::numeric_limits<double>::infinity();
        for (int q = 0; q < 3; ++q) {
            const detail::AxisLookup& A = ax[q];
            if (A.n < 2 || ray.d[q] == 0.0) continue;
            const int lo = std::max(0, idx[q] - 1), hi = std::min(A.n - 1, idx[q] + 2);
            const double face = ray.d[q] > 0.0 ? A.coord[static_cast<std::size_t>(hi)] : A.coord[static_cast<std::size_t>(lo)];
            tExit = std::min(tExit, (face - p[q]) * ray.invD[q]);
        }
        const double free = tExit - slackMm;
        if (!(free >= 2.0 * step)) return 0;
        if (free >= static_cast<double>(kLeft) * step) return kLeft;
        // As in jumpOf: the product may round up by an ulp of the quotient, far inside slackMm.
        return static_cast<std::int64_t>(free * invStep);
    }

    // March from sample k to the end of the ray (or early termination). kJump: DFB jumping at
    // empty samples. record: ORACLE's list of visible k (nullptr otherwise). fieldFirst: the
    // test order to start with (below); dfbTile passes false after approach8, which leaves a
    // ray where the field has just given nothing.
    // stop: approach8's last sample of this ray (k is its sample), evaluated there already.
    // kPassages: Accum::noteVisible at every sample in a visible cell before the first hit
    // (recordPassages; a template parameter so that the hot loop without it is unchanged).
    template <bool kJump, bool kPassages = false>
    VCNAV_HOT inline void march(const FrameCtx& c, const Ray& ray, std::int64_t k, Accum& acc,
                      std::vector<std::int32_t>* record = nullptr, bool fieldFirst = true,
                      const ApproachStop* stop = nullptr) const {
        Sample s;
        bool handed = stop != nullptr && stop->valid;
        // DFB's order of the two exact tests, adapted to where the ray is. In free space the
        // field comes first: free > 0 proves the sample empty (dfbFree), so the cell bits and
        // the interpolation are skipped, also in the last two steps before a wall where no jump
        // is possible yet. Once the field has given nothing (free <= 0: the sample is within
        // the wall's shell, where every corner of a visible cell has D = 0), the cell bit comes
        // first: a visible cell is interpolated at once, without the field read it could not
        // use, and only an invisible one asks the field again. Either order gives the same
        // opacity for every sample, so the image is unchanged.
        while (k < ray.kEnd) {
            const double t = ray.t0 + static_cast<double>(k) * c.step;
            if (handed) {
                s = stop->s; // the very cell and fractions locate() gives (renderer_simd.cpp)
#ifdef VCNAV_CHECK_REUSED_VALUES
                checkApproachStop(ray.o + t * ray.d, *stop);
#endif
            } else {
                locate(ray.o + t * ray.d, s);
            }
            ++acc.samples;
            bool visibleCell = true;
            if constexpr (kJump) {
                if (handed) {} // approach8 read its cell bit: visible
                else if (!fieldFirst) visibleCell = cellMayBeVisible(s.base);
                if (!handed && (fieldFirst || !visibleCell)) {
                    const double free = dfbFree(s);
                    if (free > 0.0) {
                        fieldFirst = true;
                        const std::int64_t kLeft = ray.kEnd - k;
                        std::int64_t dk = jumpOf(free, kLeft, c.step);
                        // The 3x3x3 block reaches at most 3 gaps per axis from p (6 H): a field
                        // jump that long already beats any block skip (same max, less work).
                        if (cellSkip && dk < kLeft && dk < blockSkipBeaten && cellIsDeepEmpty(s.base))
                            dk = std::max(dk, blockSkip(ray, s, ray.o + t * ray.d, kLeft, c.step));
                        if (dk > 0) {
                            k += dk;
                            ++acc.jumps;
                        } else {
                            ++k;
                        }
                        continue;
                    }
                    if (fieldFirst) visibleCell = cellMayBeVisible(s.base);
                    fieldFirst = false;
                }
            }
            int h = 0;
            float w = 0.0f;
            // PRC is pure ray casting (DESIGN.md sec. 4): it interpolates every sample. The
            // skipping modes first ask the cell's visibility bit: a sample in an invisible cell
            // has opacity exactly 0 (see cellVisible), so the answer is the same, bit for bit.
            if constexpr (kJump && kPassages)
                if (visibleCell && acc.cell < 0) acc.noteVisible(k, s.base);
            const float a = visibleCell ? alphaOf(handed ? stop->hu : huAt(s), h, w) : 0.0f;
            handed = false;
            if (a == 0.0f) {
                if constexpr (kJump) {
                    // The field gave nothing here (free <= 0); the block skip may still (only an
                    // invisible cell can be deep-empty).
                    if (cellSkip && !visibleCell && cellIsDeepEmpty(s.base)) {
                        const std::int64_t dk = blockSkip(ray, s, ray.o + t * ray.d, ray.kEnd - k, c.step);
                        if (dk > 0) {
                            k += dk;
                            ++acc.jumps;
                            continue;
                        }
                    }
                }
                ++k;
                continue;
            }
            if (acc.cell < 0) {
                acc.cell = static_cast<std::int64_t>(s.base);
                acc.depth = static_cast<float>(t);
                acc.firstK = k;
                acc.approach = acc.samples - 1;
            }
            if (record) record->push_back(static_cast<std::int32_t>(k));
            if (shadeComposite(c, ray, s, t, a, h, w, acc)) {
                acc.terminated = true;
                break;
            }
            ++k;
        }
        if (acc.cell < 0) acc.approach = acc.samples;
    }

#ifdef VCNAV_CHECK_REUSED_VALUES
    // Sanitizer builds (CMakeLists.txt, VCNAV_CHECK_REUSED_VALUES): what approach8 hands to
    // march must be what locate() and huAt() give at that position, bit for bit (a 1-ulp
    // fraction would change a shade by too little for the tests' 8-bit images to show); anything
    // else aborts the test.
    void checkApproachStop(const glm::dvec3& p, const ApproachStop& st) const {
        Sample q;
        locate(p, q);
        const float hu = huAt(q);
        if (q.i != st.s.i || q.j != st.s.j || q.k != st.s.k || q.base != st.s.base ||
            std::bit_cast<std::uint32_t>(q.fx) != std::bit_cast<std::uint32_t>(st.s.fx) ||
            std::bit_cast<std::uint32_t>(q.fy) != std::bit_cast<std::uint32_t>(st.s.fy) ||
            std::bit_cast<std::uint32_t>(q.fz) != std::bit_cast<std::uint32_t>(st.s.fz) ||
            std::bit_cast<std::uint32_t>(hu) != std::bit_cast<std::uint32_t>(st.hu)) {
            std::fprintf(stderr, "approach8 handed march a sample that locate()/huAt() do not give\n");
            std::abort();
        }
    }
#endif

    // The approach of up to kSimdRays rays in AVX2 (uniform grids; renderer_simd.cpp): advances
    // each k[r] over samples proved empty (field jump, invisible cell, or a kZero LUT class),
    // counting samples and jumps in acc[r]; stops each ray at its first sample that may have
    // opacity > 0, or at its end.
    static constexpr int kGroups = 2; // groups of 4 rays approach8 steps in turn
    static constexpr int kSimdRays = 4 * kGroups;
    // useField false: test (a) is left out (the shell, where it clears next to nothing).
    // stop[r]: where ray r stopped, for march.
    void approach8(const FrameCtx& c, const Ray* rays, std::int64_t* k, Accum* acc, bool useField,
                   ApproachStop* stop) const;
    static bool cpuHasAvx2();
    bool simdApproach = false; // approach8 usable: AVX2, render field, uniform grid, every axis n >= 2
    bool simdRays = false;     // makeRays4 usable: AVX2

    // ORACLE's timed pass for m <= 4 rays, four to an AVX2 register: ray r's recorded samples
    // ks[begin[r]] .. ks[begin[r] + count[r] - 1], the same colours, depth, cell and counters as
    // visit() gives them one by one (renderer_simd.cpp). Where simdApproach holds.
    void oracle4(const FrameCtx& c, const Ray* rays, const std::int32_t* ks, const std::uint32_t* begin,
                 const std::uint32_t* count, Accum* acc, int m) const;
    // The rays of the pixels (px[r], py[r]), r < m <= 4, each bit for bit makeRay's, four to an
    // AVX2 register (renderer_simd.cpp).
    void makeRays4(const FrameCtx& c, const int* px, const int* py, int m, Ray* out) const;
    // The rays of m pixels: through makeRays4 four at a time when simd (RenderSettings::simd) and
    // the CPU has AVX2, else by makeRay. The same rays either way.
    VCNAV_HOT inline void makeRays(const FrameCtx& c, const int* px, const int* py, int m, Ray* out, bool simd) const {
        if (simd && simdRays) {
            for (int r = 0; r < m; r += 4) makeRays4(c, px + r, py + r, std::min(4, m - r), out + r);
            return;
        }
        for (int r = 0; r < m; ++r) out[r] = makeRay(c, px[r], py[r]);
    }

    // DFB for the m <= kSimdRays rays (the rest of the arrays unused): through approach8 when
    // simd (useField: with the field test), then each by march from where it stopped, with the
    // sample approach8 stopped at.
    VCNAV_HOT inline void castGroup(const FrameCtx& c, const Ray* rays, std::int64_t* k, Accum* acc, int m, bool simd,
                                    bool useField) const {
        ApproachStop stop[kSimdRays];
        if (simd && m > 0) {
            approach8(c, rays, k, acc, useField, stop);
            // While ray 0 marches, the volume rows that the other rays' first gradients read
            // beyond their sample's own cell (interiorCornerDifferences: rows j-1 and j+2 of
            // slices k and k+1, slices k-1 and k+2 of rows j and j+1) are fetched: no sample of
            // those rays has read them, and a gradient-cache miss waits for them (40% of the
            // pipe's gradient lookups miss, 6% of the colon's; docs/bench/experiments.md sec.
            // 25). A prefetch changes no value. Measured (256x256, 1 thread, frames 0:30,
            // alternating rounds, each mode's time over ORACLE's frame by frame): pipe LEAP
            // 1.766-1.846 -> 1.648-1.789, DFB 1.903-1.976 -> 1.792-1.880 in six rounds; colon
            // LEAP 1.868-1.909 -> 1.857-1.904 in three. Skipping the rays whose cell the
            // gradient cache already holds (a lookup per ray) was slower on the pipe.
            for (int r = 1; r < m; ++r)
                if (stop[r].valid) prefetchGradientRows(stop[r].s);
        }
        if (recordPassages)
            for (int r = 0; r < m; ++r) march<true, true>(c, rays[r], k[r], acc[r], nullptr, !simd, &stop[r]);
        else
            for (int r = 0; r < m; ++r) march<true>(c, rays[r], k[r], acc[r], nullptr, !simd, &stop[r]);
    }
    // The eight volume rows interiorCornerDifferences reads outside the rows of s's own cell,
    // for an interior cell (the others take borderCornerDifferences).
    inline void prefetchGradientRows(const Sample& s) const {
        if (!isInteriorCell(s)) return;
        const std::int16_t* v = vol->data() + s.base;
        const std::ptrdiff_t Y = nx, Z = static_cast<std::ptrdiff_t>(nx) * ny;
        for (const std::ptrdiff_t off : {-Y, 2 * Y, Z - Y, Z + 2 * Y, -Z, Y - Z, 2 * Z, 2 * Z + Y})
            __builtin_prefetch(v + off, 0, 3);
    }

    // DFB for the pixels [x0, x1) x [y0, y1): kSimdRays rays of a row at a time, made by
    // makeRays and, where simd (RenderSettings::simd) and approach8 is usable, approached through
    // approach8, then each through march from where it stopped (cell bit first).
    // reprojectedStarts (LEAP): a group whose rays all start past their first sample starts in
    // the wall's shell, where the field has nothing to give (a visible cell's corners have
    // D = 0), so approach8 leaves the field out for it (fewer gathers; exact either way, the
    // tests decide only how far a ray gets before the scalar march). Measured, 256x256, 1
    // thread, 40 frames, alternating with the field kept: LEAP 1.02x -> 1.08-1.09x as fast as
    // DFB on the pipe, 1.02x -> 1.02-1.04x on the colon (approach samples per ray 6.3 -> 6.7
    // and 8.8 -> 9.9).
    // A group holding a ray that starts at k = 0 (hole pixels) keeps the field.
    template <class Skip, class StartK>
    detail::RayTotals dfbTile(const FrameCtx& c, Frame& out, int x0, int y0, int x1, int y1, Skip&& skip,
                              StartK&& startK, bool simd, bool reprojectedStarts = false) const {
        detail::RayTotals tot;
        for (int y = y0; y < y1; ++y)
            for (int x = x0; x < x1;) {
                Ray rays[kSimdRays];
                Accum acc[kSimdRays];
                std::int64_t k[kSimdRays] = {};
                std::size_t idx[kSimdRays] = {};
                int px[kSimdRays], py[kSimdRays];
                int m = 0;
                for (; m < kSimdRays && x < x1; ++x) {
                    const std::size_t i = static_cast<std::size_t>(y) * static_cast<std::size_t>(c.W) + static_cast<std::size_t>(x);
                    if (skip(i)) continue;
                    px[m] = x;
                    py[m] = y;
                    idx[m] = i;
                    ++m;
                }
                makeRays(c, px, py, m, rays, simd);
                for (int r = 0; r < m; ++r) k[r] = startK(rays[r], idx[r]);
                bool fromStart = false;
                for (int r = 0; r < m; ++r) fromStart |= k[r] == 0;
                castGroup(c, rays, k, acc, m, simdApproach && simd, !reprojectedStarts || fromStart);
                for (int r = 0; r < m; ++r) {
                    writePixel(out, idx[r], acc[r]);
                    tot.add(acc[r]);
                }
            }
        return tot;
    }

    // ORACLE: visit exactly sample k, known to be visible.
    inline bool visit(const FrameCtx& c, const Ray& ray, std::int64_t k, Accum& acc) const {
        Sample s;
        const double t = ray.t0 + static_cast<double>(k) * c.step;
        locate(ray.o + t * ray.d, s);
        ++acc.samples;
        int h;
        float w;
        const float a = alphaOf(huAt(s), h, w);
        if (acc.cell < 0) {
            acc.cell = static_cast<std::int64_t>(s.base);
            acc.depth = static_cast<float>(t);
            acc.firstK = k;
        }
        return shadeComposite(c, ray, s, t, a, h, w, acc);
    }
};

} // namespace vcnav
