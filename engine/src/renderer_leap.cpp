// LEAP: cell-based reprojection, the artificial-hole check, new-incoming-object detection and
// DFB-accelerated casting (paper sec. 3, 4, 5; DESIGN.md sec. 4).
//
// Per frame: (1) the unique cells of the previous cell buffer are reprojected by their centre
// into a depth buffer (min per pixel); (2) optionally (LeapOptions::holeCheck, off by default)
// the order check between neighbouring cells, whose rejected cells are cast from the volume
// entry; (3) periphery pixels of the reprojected region (the paper's row and column ends, and
// the covered pixels beside holes) are re-cast by DFB and,
// where a nearer surface turns up, the 8-neighbourhood is flooded; (4) every other pixel is
// cast from its reprojected depth (snapped down to the t_k grid) with DFB jumping through any
// empty stretch, hole pixels by DFB from t0. Every ray records its first non-empty cell.
#include "renderer_impl.hpp"

#include <omp.h>

#include <atomic>
#include <chrono>

namespace vcnav {
namespace {

constexpr double kPi = 3.14159265358979323846;
constexpr float kHole = std::numeric_limits<float>::infinity();

struct CamPoint {
    double x, y, z, d;
};
inline CamPoint toCamera(const detail::FrameCtx& c, const glm::dvec3& p) {
    const glm::dvec3 v = p - c.eye;
    return {glm::dot(v, c.R), glm::dot(v, c.U), glm::dot(v, c.F), glm::length(v)};
}

} // namespace

void Renderer::Impl::renderLeap(const FrameCtx& c, const RenderSettings& s, Frame& out,
                                const std::atomic<bool>* cancel) {
    const LeapOptions& opt = s.leap;
    const int threads = s.threads > 0 ? s.threads : omp_get_max_threads();
    const std::size_t pixels = static_cast<std::size_t>(c.W) * static_cast<std::size_t>(c.H);

    // Coherence rule: without a previous frame, or after a view change too large for the
    // previous cell buffer to predict this one, DFB renders the whole frame.
    bool fallback = !hasHistory;
    if (!fallback) {
        const double cosA = std::clamp(glm::dot(prevCtx.F, c.F), -1.0, 1.0);
        const double angle = std::acos(cosA) * 180.0 / kPi;
        const double moved = glm::length(c.eye - prevCtx.eye);
        fallback = !(angle <= opt.fallbackAngleDeg) || !(moved <= opt.fallbackTranslationMm);
        // Parallax (LeapOptions::fallbackClearance): the move against the eye's clearance, from
        // the field at the eye (the DFB bound from the eye's own position: no sample that may be
        // visible lies nearer). An eye outside the volume has no field there; the rule is skipped.
        if (!fallback && opt.fallbackClearance > 0.0 && moved > 0.0) {
            bool inside = true;
            for (int q = 0; q < 3; ++q) inside = inside && c.eye[q] >= 0.0 && c.eye[q] <= extent[q];
            if (inside) {
                Sample se;
                locate(c.eye, se);
                fallback = !(moved <= opt.fallbackClearance * std::max(0.0, dfbFree(se)));
            }
        }
        // A finer image than the previous one (a larger focal length in pixels: a window grown
        // or a view zoomed in): the previous rays sampled the surfaces more sparsely than this
        // frame's do, so surfaces between them that no previous ray hit are missing from the
        // cell buffer, and the footprints of the cells behind them can start this frame's rays
        // past them. Measured (tests/engine/test_renderer_leap.cpp,
        // ImageSizeAndFieldOfViewChangeBetweenFrames): 33x80 at 110 degrees (f = 28 pixels)
        // followed by 256x256 at 75 degrees (f = 167) gave wrong pixels even with conservative
        // options. So any growth of f beyond rounding falls back; the same or a coarser sampling
        // (any size at an equal or smaller f) is reprojected.
        fallback = fallback || c.f > prevCtx.f * (1.0 + 1e-9);
        // A coarse sampling (LeapOptions::fallbackPixelDeg).
        fallback = fallback || !(std::atan(1.0 / c.f) * 180.0 / kPi <= opt.fallbackPixelDeg);
    }
    if (fallback) {
        out.stats.leapFellBack = true;
        renderTiles(c, s, out, cancel, RenderMode::DFB);
        return;
    }

    const double backStep = marginStep(c);
    const auto tStart = std::chrono::steady_clock::now();
    std::uint64_t reprojected = 0; // unique cells reprojected (hitMesh: patches)
    bool allZero = false;
    if (opt.hitMesh) {
        reprojectHitMesh(c, opt, threads, reprojected);
    } else {
        // (1) Unique cells of the previous cell buffer (paper sec. 6: many pixels share a cell;
        // each is reprojected once). Each thread takes a band of pixels and the first pixel of
        // every run of equal cells in it (a row repeats a cell over neighbouring pixels), and
        // claims the run's cell in a bitmap of all cells (cellSeen, one bit per cell as
        // cellVisible): the thread that sets the bit lists the cell, so no cell is listed twice,
        // and the list of unique cells is the threads' lists one after another. The bits are
        // cleared again from that list, so the bitmap is all zero between frames. (Until
        // 2026-12-18, session 9, a hash set per thread, every thread scanning the whole buffer
        // for the cells of its share of the hash: on the pipe 0.61-0.65 ms at 256x256 and
        // 1.89-2.19 at 512x512 on 1 thread, 0.74-0.78 and 2.16-2.45 on 2; this version 0.39-0.42
        // and 1.07-1.12 on 1, 0.33-0.38 and 0.84-0.93 on 2: docs/bench/experiments.md sec. 16.)
        // Which thread lists a cell seen in two bands, and so the list's order, may vary from run
        // to run at 2 threads or more; nothing computed from it does: each footprint is a minimum
        // into the depth buffer (exact in any order), and the hole check marks a cell by the
        // cells' own values (tests/engine/test_renderer_leap.cpp, SameImageForAnyThreadCount, 1
        // to 3 threads).
        const std::size_t prevPixels = prevCells.size();
        const int hThreads = prevPixels >= 65536 ? std::max(1, threads) : 1;
        if (claimed.size() < static_cast<std::size_t>(hThreads)) claimed.resize(static_cast<std::size_t>(hThreads));
        if (cellSeen.size() != cellVisible.size()) cellSeen.assign(cellVisible.size(), 0);
        const std::size_t cellCount = cellVisible.size() * 64; // every recorded cell is below it
        // A loop over the bands (not one band per team member): the team may be smaller than
        // asked for (a render called from inside another parallel region gets one thread).
#pragma omp parallel for schedule(static, 1) num_threads(hThreads)
        for (int t = 0; t < hThreads; ++t) {
            Claimed& mine = claimed[static_cast<std::size_t>(t)];
            const std::size_t p0 = prevPixels * static_cast<std::size_t>(t) / static_cast<std::size_t>(hThreads);
            const std::size_t p1 = prevPixels * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(hThreads);
            if (mine.cells.size() < p1 - p0) mine.cells.resize(p1 - p0); // at most one cell per pixel
            std::int64_t* list = mine.cells.data();
            std::size_t n = 0;
            std::int64_t last = -1;
            if (hThreads == 1) {
                // The only thread: plain reads and writes, and no branch on the data (a run is 1.6
                // pixels on average, too short for the branch predictor). A pixel that starts no
                // run writes bit 0 of word 0 as it was and is not counted. Measured, pipe 1 thread,
                // 30 frames: 0.39-0.42 ms at 256x256 and 1.07-1.12 at 512x512, against 0.54-0.55
                // and 1.43-1.44 with the branches of the shared version below.
                std::uint64_t* seen = cellSeen.data();
                for (std::size_t p = p0; p < p1; ++p) {
                    const std::int64_t cell = prevCells[p];
                    const bool start = (cell != last) & (cell >= 0) & (static_cast<std::size_t>(cell) < cellCount);
                    last = cell;
                    const std::size_t i = start ? static_cast<std::size_t>(cell) : 0;
                    const std::uint64_t bit = start ? std::uint64_t{1} << (i & 63) : 0, word = seen[i >> 6];
                    seen[i >> 6] = word | bit;
                    list[n] = cell;
                    n += start & ((word & bit) == 0);
                }
            } else {
                for (std::size_t p = p0; p < p1; ++p) {
                    const std::int64_t cell = prevCells[p];
                    if (cell == last) continue;
                    last = cell;
                    if (cell < 0 || static_cast<std::size_t>(cell) >= cellCount) continue;
                    // A first relaxed read spares the atomic write for cells already listed.
                    std::atomic_ref<std::uint64_t> word(cellSeen[static_cast<std::size_t>(cell) >> 6]);
                    const std::uint64_t bit = std::uint64_t{1} << (cell & 63);
                    if ((word.load(std::memory_order_relaxed) & bit) || (word.fetch_or(bit, std::memory_order_relaxed) & bit))
                        continue;
                    list[n++] = cell;
                }
            }
            mine.n = n;
        }
        std::vector<std::int64_t>& order = uniqueOrder;
        order.clear();
        for (int t = 0; t < hThreads; ++t) {
            const Claimed& c1 = claimed[static_cast<std::size_t>(t)];
            order.insert(order.end(), c1.cells.begin(), c1.cells.begin() + static_cast<std::ptrdiff_t>(c1.n));
        }
        // Every set bit belongs to a listed cell: clearing each listed cell's whole word clears them all.
        for (const std::int64_t cell : order) cellSeen[static_cast<std::size_t>(cell) >> 6] = 0;
        // The hole check compares the cells of neighbouring pixels by their index in the list:
        // an open-addressing map from cell to index, built from the list, read in bands of pixels.
        if (opt.holeCheck) {
            auto hashSlot = [](std::int64_t cell, std::size_t mask) {
                return static_cast<std::size_t>((static_cast<std::uint64_t>(cell) * 0x9E3779B97F4A7C15ull) >> 20) & mask;
            };
            std::size_t cap = 1;
            while (cap < 2 * order.size() + 2) cap <<= 1; // at most half full
            const std::size_t mask = cap - 1;
            indexTable.assign(cap, -1);
            indexSlot.resize(cap);
            for (std::size_t q = 0; q < order.size(); ++q) {
                std::size_t i = hashSlot(order[q], mask);
                while (indexTable[i] >= 0) i = (i + 1) & mask; // the list holds no cell twice
                indexTable[i] = order[q];
                indexSlot[i] = static_cast<std::int32_t>(q);
            }
            pixelUnique.resize(prevPixels);
#pragma omp parallel for schedule(static, 1) num_threads(hThreads)
            for (int t = 0; t < hThreads; ++t) {
                const std::size_t p0 = prevPixels * static_cast<std::size_t>(t) / static_cast<std::size_t>(hThreads);
                const std::size_t p1 = prevPixels * static_cast<std::size_t>(t + 1) / static_cast<std::size_t>(hThreads);
                for (std::size_t p = p0; p < p1; ++p) {
                    const std::int64_t cell = prevCells[p];
                    if (cell < 0 || static_cast<std::size_t>(cell) >= cellCount) {
                        pixelUnique[p] = -1;
                    } else if (p > p0 && prevCells[p - 1] == cell) {
                        pixelUnique[p] = pixelUnique[p - 1];
                    } else {
                        std::size_t i = hashSlot(cell, mask);
                        while (indexTable[i] != cell && indexTable[i] >= 0) i = (i + 1) & mask;
                        pixelUnique[p] = indexTable[i] == cell ? indexSlot[i] : -1; // (every cell is listed)
                    }
                }
            }
        }
        // Every field of a CellProj that this frame reads is written by the projection below (the
        // previous frame's entries are reused, not cleared; zPos and the centre's images only
        // with the hole check, their only reader).
        unique.resize(order.size());

        // Cell centre V and bounding-sphere radius r (half the cell's own diagonal, so each cell of
        // a rectilinear grid has its own sphere: paper sec. 3), and its box.
        const std::size_t snx = static_cast<std::size_t>(nx);
        auto project = [](const FrameCtx& ctx, const CamPoint& q, double& u, double& v) {
            u = ctx.W * 0.5 + ctx.f * q.x / q.z;
            v = ctx.H * 0.5 - ctx.f * q.y / q.z;
        };
        const long nUnique = static_cast<long>(unique.size());
        const int maxParts = std::clamp(opt.subCellsMax, 1, 4);
        auto subParts = [&](double gap) {
            const double want = std::floor(gap / c.step + 1e-9);
            return want >= maxParts ? maxParts : std::max(1, static_cast<int>(want));
        };
        // Independent per cell; parallel once there are enough cells to pay for the team.
#pragma omp parallel for schedule(static) num_threads(threads) if (nUnique >= 4096)
        for (long q = 0; q < nUnique; ++q) {
            CellProj& cp = unique[static_cast<std::size_t>(q)];
            cp.cell = order[static_cast<std::size_t>(q)];
            const auto lin = static_cast<std::size_t>(cp.cell), row = lin / snx; // (two divisions, not three)
            const int i = static_cast<int>(lin - row * snx), j = static_cast<int>(row % static_cast<std::size_t>(ny)),
                      k = static_cast<int>(row / static_cast<std::size_t>(ny));
            const double gx = ax[0].gap[static_cast<std::size_t>(i)], gy = ax[1].gap[static_cast<std::size_t>(j)],
                         gz = ax[2].gap[static_cast<std::size_t>(k)];
            const glm::dvec3 V(ax[0].coord[static_cast<std::size_t>(i)] + 0.5 * gx,
                               ax[1].coord[static_cast<std::size_t>(j)] + 0.5 * gy,
                               ax[2].coord[static_cast<std::size_t>(k)] + 0.5 * gz);
            cp.r = 0.5 * std::sqrt(gx * gx + gy * gy + gz * gz);
            const CamPoint qc = toCamera(c, V);
            cp.d = qc.d;
            cp.discard = false;
            // Only the hole check reads the centre's images in both frames.
            if (opt.holeCheck) {
                const CamPoint qp = toCamera(prevCtx, V);
                cp.zPos = qp.z > 0.0 && qc.z > 0.0;
                if (cp.zPos) {
                    project(prevCtx, qp, cp.uPrev, cp.vPrev);
                    project(c, qc, cp.uCur, cp.vCur);
                }
            }
            cp.x = qc.x;
            cp.y = qc.y;
            cp.z = qc.z;
            cp.maxGap = std::max({gx, gy, gz});
            glm::dvec3 lo(ax[0].coord[static_cast<std::size_t>(i)], ax[1].coord[static_cast<std::size_t>(j)],
                          ax[2].coord[static_cast<std::size_t>(k)]);
            glm::dvec3 hi = lo + glm::dvec3(gx, gy, gz);
            // The conservative depth only needs the part of the cell a visible sample can lie in
            // (LeapOptions::subCellDepth); the footprint stays the whole cell's (its sphere).
            if (opt.subCellDepth && !opt.paperDepth) {
                const int parts[3] = {subParts(gx), subParts(gy), subParts(gz)};
                if (parts[0] * parts[1] * parts[2] > 1) visibleSubBox(lin, i, j, k, parts, lo, hi);
            }
            cp.lo = lo - c.eye;
            cp.hi = hi - c.eye;
        }

        // (2) Artificial holes (paper sec. 3.3, after Yagel and Shi): two cells hit by
        // neighbouring rays of the previous frame whose centres change their left/right (or
        // up/down) order after reprojection let a hidden surface show through between them. The
        // paper drops the farther one's reprojection so that its pixels become holes. With
        // footprints that overlap (the 4*s2 square and its margin) they rarely do: other, farther
        // cells still cover them, and their rays then start behind the surface the dropped cell
        // stood for (measured: 37 and 55 missed first hits on one frame of the chest CT's flight with
        // 15 and 20 degree turns, tests/cli/leap_real_ct.sh). So the farther cell's footprint is
        // instead cast from the volume entry (depth 0): its pixels are the holes the paper meant,
        // and every start is no later than without the check.
        if (opt.holeCheck) {
            const int pw = prevCtx.W, ph = prevCtx.H;
            auto check = [&](std::int32_t a, std::int32_t b, bool horizontal) {
                if (a < 0 || b < 0 || a == b) return;
                CellProj& A = unique[static_cast<std::size_t>(a)];
                CellProj& B = unique[static_cast<std::size_t>(b)];
                if (!A.zPos || !B.zPos) return;
                const double before = horizontal ? B.uPrev - A.uPrev : B.vPrev - A.vPrev;
                const double after = horizontal ? B.uCur - A.uCur : B.vCur - A.vCur;
                // Threads may mark the same cell: an atomic store of the same value, so the result
                // does not depend on the order (nor on the thread count).
                if (before * after < 0.0) std::atomic_ref<bool>((A.d > B.d ? A : B).discard).store(true, std::memory_order_relaxed);
            };
#pragma omp parallel for schedule(static) num_threads(threads) if (static_cast<long>(pw) * ph >= 16384)
            for (int y = 0; y < ph; ++y)
                for (int x = 0; x < pw; ++x) {
                    const std::size_t p = static_cast<std::size_t>(y) * static_cast<std::size_t>(pw) + static_cast<std::size_t>(x);
                    if (x + 1 < pw) check(pixelUnique[p], pixelUnique[p + 1], true);
                    if (y + 1 < ph) check(pixelUnique[p], pixelUnique[p + static_cast<std::size_t>(pw)], false);
                }
        }

        // (3) Footprints into the depth buffer, minimum per pixel, in two passes: (a) each cell's
        // footprint (its pixel box, depth and kind), the cells shared out among the threads;
        // (b) the boxes' pixels, each thread writing the rows of its own band of the image over
        // all footprints. A pixel's minimum does not depend on the order, so neither does the
        // buffer on the thread count. (Until 2026-12-18, session 9, each thread drew its cells
        // into a buffer of its own, min-merged afterwards: at 512x512 on 2 threads the buffers'
        // reset and merge cost about 0.3 ms; see docs/bench/experiments.md sec. 16.)
        depthBuf.assign(pixels, kHole);
        footprints.resize(unique.size());
        const long nCells = static_cast<long>(unique.size());
        const double W = c.W, H = c.H;
#pragma omp parallel for schedule(static) num_threads(threads) reduction(+ : reprojected) reduction(|| : allZero) if (nCells >= 4096)
        for (long qi = 0; qi < nCells; ++qi) {
            const std::size_t q = static_cast<std::size_t>(qi);
            const CellProj& cp = unique[q];
            Footprint& foot = footprints[q];
            foot.kind = Footprint::kNone;
            const double d = cp.d, r = cp.r;
            // The eye inside (or on) the bounding sphere: every ray may start inside the cell,
            // so the cell covers the whole image with depth 0 (the frame is then cast by DFB
            // from t0 everywhere, which is exact).
            if (d <= r * (1.0 + 1e-9)) {
                allZero = true;
                ++reprojected;
                continue;
            }
            // Depth of the covered pixels. Paper eq. 3: l = d - r/2. Conservative: no point of
            // the sphere is nearer than d - r, and one step less again, because the recorded
            // cell holds its ray's first visible *sample*, which lies up to one step beyond
            // where that ray entered the visible region; a neighbouring ray can enter it up to
            // that much earlier (measured: without the step, turns give one-step-late hits).
            // The conservative depth uses the cell's box rather than its bounding sphere: every
            // point of the box lies at least |clamp(E, box) - E| from the eye (the nearest point
            // of a box clamps each coordinate), and along a unit ray t is that distance, so no
            // ray meets the box before it. It is never below d - r (the sphere holds the box)
            // and up to r - g/2 above it for a cell seen face-on (g its smallest gap).
            const double boxDist = glm::length(glm::clamp(glm::dvec3(0.0), cp.lo, cp.hi));
            // (LeapOptions::marginVoxels widens the margin to a part of the cell's largest gap.)
            const double margin = std::max(backStep, opt.marginVoxels * cp.maxGap);
            const double l = std::max(0.0, opt.paperDepth ? d - 0.5 * r : boxDist - margin);
            // beta: half-angle of the sphere's cone from E; theta: the centre's angle off the
            // view axis. Their sines and cosines come from the camera coordinates without a
            // libm call (this runs for every unique cell of every frame): sin beta = r/d,
            // cos theta = z/d, sin theta = |(x, y)|/d (no cancellation near the axis), and
            // cos(theta -+ beta) by the addition theorem.
            const double sinB = r / d, cosB = std::sqrt(std::max(0.0, 1.0 - sinB * sinB));
            const double cosT = std::clamp(cp.z / d, -1.0, 1.0);
            const double sinT = std::min(1.0, std::sqrt(cp.x * cp.x + cp.y * cp.y) / d);
            // Behind the eye (theta - beta >= 90 deg): no direction of the cone reaches the
            // half-space in front of E.
            if (cosT * cosB + sinT * sinB <= 0.0) continue;
            // cos(theta + beta) > sin(1e-9) ~ 1e-9, i.e. theta + beta < 90 deg - 1e-9.
            const double ctb = cosT * cosB - sinT * sinB;
            // beta <= tan(beta) = r / sqrt(d^2 - r^2): the angle bound below uses tan(beta),
            // larger by a factor of about 1 + beta^2/3 for small beta (conservative).
            const double tanB = sinB / std::max(cosB, 1e-300);
            int x0 = 0, x1 = c.W - 1, y0 = 0, y1 = c.H - 1;
            double u = 0.0, v = 0.0, R2 = std::numeric_limits<double>::infinity();
            if (opt.tightFootprint && cp.z > r * (1.0 + 1e-9)) {
                // The sphere lies wholly in front of the eye plane (z > r, i.e. theta + beta <
                // 90 deg), so its image is a bounded ellipse. Its extreme columns are where a
                // plane through the eye that contains the up axis touches the sphere: the plane
                // of image column u' = u - W/2 has normal (f, 0, -u') in (R, U, F) coordinates,
                // and it is tangent when (f x - u' z)^2 = r^2 (f^2 + u'^2), a quadratic in u'
                // with the roots f (x z -+ r sqrt(x^2 + z^2 - r^2)) / (z^2 - r^2) (its
                // discriminant reduces to f^2 r^2 (x^2 + z^2 - r^2) > 0). Rows likewise with y,
                // and v = H/2 - v'. Every pixel whose centre ray meets the sphere has its centre
                // inside this box; the tolerance covers the rounding of these few operations.
                const double z2r2 = cp.z * cp.z - r * r;
                const double sx = r * std::sqrt(cp.x * cp.x + z2r2), sy = r * std::sqrt(cp.y * cp.y + z2r2);
                const double uLo = c.f * (cp.x * cp.z - sx) / z2r2, uHi = c.f * (cp.x * cp.z + sx) / z2r2;
                const double vLo = c.f * (cp.y * cp.z - sy) / z2r2, vHi = c.f * (cp.y * cp.z + sy) / z2r2;
                const double tol = 1e-9 * (std::abs(uLo) + std::abs(uHi) + std::abs(vLo) + std::abs(vHi) + c.f) + 1e-6 +
                                   std::max(0.0, opt.footprintMarginPx);
                const double fx0 = std::ceil(W * 0.5 + uLo - tol - 0.5), fx1 = std::floor(W * 0.5 + uHi + tol - 0.5);
                const double fy0 = std::ceil(H * 0.5 - vHi - tol - 0.5), fy1 = std::floor(H * 0.5 - vLo + tol - 0.5);
                if (fx1 < 0.0 || fy1 < 0.0 || fx0 > W - 1 || fy0 > H - 1 || fx0 > fx1 || fy0 > fy1)
                    continue; // the sphere misses the view
                x0 = static_cast<int>(std::max(0.0, fx0));
                x1 = static_cast<int>(std::min(W - 1, fx1));
                y0 = static_cast<int>(std::max(0.0, fy0));
                y1 = static_cast<int>(std::min(H - 1, fy1));
                u = W * 0.5 + c.f * cp.x / cp.z; // (only the circle test and exactCellDepth read these)
                v = H * 0.5 - c.f * cp.y / cp.z;
                R2 = std::numeric_limits<double>::max(); // finite: bounded; the box is the footprint
            } else if (!opt.tightFootprint && ctb > 1e-9) {
                u = W * 0.5 + c.f * cp.x / cp.z;
                v = H * 0.5 - c.f * cp.y / cp.z;
                // Paper: s2 = r f' / sqrt(d^2 - r^2) (eq. 1 with f' = |EP| = f / cos(theta)), or
                // eq. 2, r f' / (d - eps), where d >= (r^2 + eps^2) / (2 eps) makes it >= eq. 1;
                // the bounding circle has radius 2 s2 (appendix).
                const double fp = c.f / cosT;
                double s2 = r * fp / std::sqrt(d * d - r * r);
                if (opt.useEpsilon) {
                    const double eps = opt.epsilonVoxels * cp.maxGap;
                    if (eps > 0.0 && eps < d && d >= (r * r + eps * eps) / (2.0 * eps)) s2 = r * fp / (d - eps);
                }
                // The appendix's 2 s2 argument needs theta1 <= 45 deg (fov <= 90); for small
                // spheres 2 s2 covers the ellipse only while cos(theta) >= 1/2. A bound that holds
                // at any angle: the image of a direction within beta of the centre's direction
                // lies within beta * max|d(image)/d(angle)| of P, and the gnomonic projection
                // stretches by at most f / cos^2(phi) at angle phi <= theta + beta from the axis.
                // The radius is the larger of the two, so it is the paper's where the paper holds.
                double rad = std::max(2.0 * s2, c.f * tanB / (ctb * ctb));
                rad = rad * (1.0 + 1e-9) + 1e-6 + std::max(0.0, opt.footprintMarginPx); // rounding of u, v
                R2 = rad * rad;
                // Pixel centres (x + 0.5, y + 0.5) inside the square [u +- rad] x [v +- rad].
                const double fx0 = std::ceil(u - rad - 0.5), fx1 = std::floor(u + rad - 0.5);
                const double fy0 = std::ceil(v - rad - 0.5), fy1 = std::floor(v + rad - 0.5);
                if (fx1 < 0.0 || fy1 < 0.0 || fx0 > W - 1 || fy0 > H - 1 || fx0 > fx1 || fy0 > fy1)
                    continue; // the sphere misses the view (this replaces the paper's alpha <= omega/2)
                x0 = static_cast<int>(std::max(0.0, fx0));
                x1 = static_cast<int>(std::min(W - 1, fx1));
                y0 = static_cast<int>(std::max(0.0, fy0));
                y1 = static_cast<int>(std::min(H - 1, fy1));
            }
            // else: the cone reaches the horizon of the image plane (eye close to the cell at the
            // side of a wide view): its image is unbounded, so it may cover any pixel.
            ++reprojected;
            foot.l = cp.discard ? 0.0f : static_cast<float>(l); // (2): cast from the volume entry
            foot.kind = !opt.tightFootprint && !opt.square && std::isfinite(R2) ? Footprint::kCircle : Footprint::kSquare;
            foot.u = u;
            foot.v = v;
            foot.R2 = R2;
            if (opt.exactCellDepth && !cp.discard) {
                // Per pixel, where its own ray enters the cell's box (b): the loop runs over the
                // tight footprint bound only.
                foot.kind = Footprint::kExact;
                if (std::isfinite(R2) && !opt.tightFootprint) {
                    const double rad = c.f * tanB / (ctb * ctb) * (1.0 + 1e-9) + 1e-6 + std::max(0.0, opt.footprintMarginPx);
                    x0 = std::max(x0, static_cast<int>(std::max(0.0, std::ceil(u - rad - 0.5))));
                    x1 = std::min(x1, static_cast<int>(std::min(W - 1, std::floor(u + rad - 0.5))));
                    y0 = std::max(y0, static_cast<int>(std::max(0.0, std::ceil(v - rad - 0.5))));
                    y1 = std::min(y1, static_cast<int>(std::min(H - 1, std::floor(v + rad - 0.5))));
                }
            }
            foot.x0 = x0;
            foot.x1 = x1;
            foot.y0 = y0;
            foot.y1 = y1;
        }
        // (b) Bands of whole rows, one per thread (a loop over the bands: the team may be smaller).
        const int bThreads = std::max(1, std::min(threads, c.H / 16));
        const bool margin = opt.footprintMarginPx > 0.0;
        const double back = opt.paperDepth ? 0.0 : backStep;
#pragma omp parallel for schedule(static, 1) num_threads(bThreads)
        for (int t = 0; t < bThreads; ++t) {
            const int b0 = c.H * t / bThreads, b1 = c.H * (t + 1) / bThreads - 1;
            for (std::size_t q = 0; q < footprints.size(); ++q) {
                const Footprint& fp = footprints[q];
                if (fp.kind == Footprint::kNone || fp.y1 < b0 || fp.y0 > b1) continue;
                const int y0 = std::max(fp.y0, b0), y1 = std::min(fp.y1, b1), x0 = fp.x0, x1 = fp.x1;
                const float lf = fp.l;
                if (fp.kind == Footprint::kExact) {
                    // Where the pixel's own ray enters the cell's box (ray-box slabs in local
                    // space): exact, so never beyond the cell, and pixels whose ray misses the
                    // cell are not covered (within the footprint margin they get the uniform
                    // conservative depth).
                    const CellProj& cp = unique[q];
                    const double lMiss = std::max(0.0, cp.d - cp.r - backStep);
                    for (int y = y0; y <= y1; ++y) {
                        float* row = depthBuf.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(c.W);
                        const double b = ((y + 0.5) - H * 0.5) / c.f;
                        for (int x = x0; x <= x1; ++x) {
                            const double a = ((x + 0.5) - W * 0.5) / c.f;
                            const glm::dvec3 w = c.F + a * c.R - b * c.U;
                            double tmin = -std::numeric_limits<double>::infinity(), tmax = std::numeric_limits<double>::infinity();
                            bool miss = false;
                            for (int ax3 = 0; ax3 < 3; ++ax3) {
                                if (w[ax3] == 0.0) {
                                    if (cp.lo[ax3] > 0.0 || cp.hi[ax3] < 0.0) miss = true;
                                    continue;
                                }
                                const double inv = 1.0 / w[ax3];
                                double t1 = cp.lo[ax3] * inv, t2 = cp.hi[ax3] * inv;
                                if (t1 > t2) std::swap(t1, t2);
                                tmin = std::max(tmin, t1);
                                tmax = std::min(tmax, t2);
                            }
                            double depth;
                            if (!miss && tmin <= tmax && tmax >= 0.0)
                                depth = std::max(0.0, std::max(0.0, tmin) * glm::length(w) * (1.0 - 1e-12) - back);
                            else if (margin) depth = lMiss;
                            else continue;
                            const float df = static_cast<float>(depth);
                            if (df < row[x]) row[x] = df;
                        }
                    }
                    continue;
                }
                for (int y = y0; y <= y1; ++y) {
                    float* row = depthBuf.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(c.W);
                    if (fp.kind == Footprint::kSquare) {
                        // The square: an unconditional min per pixel, which the compiler vectorises
                        // (the footprints are most of the reprojection's time).
                        for (int x = x0; x <= x1; ++x) row[x] = std::min(row[x], lf);
                        continue;
                    }
                    const double dy = (y + 0.5) - fp.v;
                    for (int x = x0; x <= x1; ++x) {
                        const double dx = (x + 0.5) - fp.u;
                        if (dx * dx + dy * dy > fp.R2) continue;
                        if (lf < row[x]) row[x] = lf;
                    }
                }
            }
        }
    }
    if (allZero) std::fill(depthBuf.begin(), depthBuf.end(), 0.0f);
    std::uint64_t holes = 0;
    for (float d : depthBuf) holes += d == kHole;
    out.stats.reprojectedCells = reprojected;
    out.stats.holePixels = holes;
    const auto tReprojected = std::chrono::steady_clock::now();
    out.stats.leapReprojectMs = std::chrono::duration<double, std::milli>(tReprojected - tStart).count();

    auto kStartOf = [&](const Ray& ray, float depth) -> std::int64_t {
        if (!(depth < kHole)) return 0; // hole pixel: DFB from t0
        const double l = static_cast<double>(depth);
        if (l <= ray.t0) return 0;
        const double k = std::floor((l - ray.t0) / c.step); // snapped down to the t_k grid
        return std::min(static_cast<std::int64_t>(k), ray.kEnd);
    };

    // (4) New incoming objects (paper sec. 5): the first and last covered pixel of every row
    // and column (and, LeapOptions::holeBorders, every covered pixel beside a hole) are re-cast
    // by DFB from t0; where the surface found is nearer than the reprojected depth (or, with
    // passages, the probe sampled a visible cell nearer than it: below), the pixel is marked
    // and its covered, unvisited 8-neighbours are
    // re-cast in turn, until nothing more is marked. A re-cast pixel is rendered completely
    // there (its ray is the DFB ray), so the final pass skips it.
    pixelDone.assign(pixels, 0);
    detail::RayTotals probed; // the detection's re-casts
    std::uint64_t marked = 0;
    if (opt.newObjectDetection && !allZero) {
        pixelVisited.assign(pixels, 0);
        frontier.clear();
        auto candidate = [&](int x, int y) {
            const std::size_t p = static_cast<std::size_t>(y) * static_cast<std::size_t>(c.W) + static_cast<std::size_t>(x);
            if (pixelVisited[p] || !(depthBuf[p] < kHole)) return;
            pixelVisited[p] = 1;
            frontier.push_back(static_cast<std::int32_t>(p));
        };
        for (int y = 0; y < c.H; ++y) {
            const float* row = depthBuf.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(c.W);
            int first = -1, last = -1;
            for (int x = 0; x < c.W; ++x)
                if (row[x] < kHole) {
                    if (first < 0) first = x;
                    last = x;
                }
            if (first >= 0) {
                candidate(first, y);
                candidate(last, y);
            }
        }
        for (int x = 0; x < c.W; ++x) {
            int first = -1, last = -1;
            for (int y = 0; y < c.H; ++y)
                if (depthBuf[static_cast<std::size_t>(y) * static_cast<std::size_t>(c.W) + static_cast<std::size_t>(x)] < kHole) {
                    if (first < 0) first = y;
                    last = y;
                }
            if (first >= 0) {
                candidate(x, first);
                candidate(x, last);
            }
        }
        // LeapOptions::holeBorders: the covered pixels beside a hole (the inner periphery).
        if (opt.holeBorders && holes > 0) {
            const std::size_t w = static_cast<std::size_t>(c.W);
            for (int y = 0; y < c.H; ++y) {
                const float* row = depthBuf.data() + static_cast<std::size_t>(y) * w;
                const float* up = y > 0 ? row - w : nullptr;
                const float* down = y + 1 < c.H ? row + w : nullptr;
                for (int x = 0; x < c.W; ++x) {
                    if (!(row[x] < kHole)) continue;
                    const bool besideHole = (x > 0 && !(row[x - 1] < kHole)) || (x + 1 < c.W && !(row[x + 1] < kHole)) ||
                                            (up && !(up[x] < kHole)) || (down && !(down[x] < kHole));
                    if (besideHole) candidate(x, y);
                }
            }
        }
        while (!frontier.empty()) {
            const long n = static_cast<long>(frontier.size());
            nextFrontier.clear();
            // Groups of kSimdRays probes, cast as DFB casts its rows (castGroup: the AVX2 approach
            // with the field, from t0).
            const long groups = (n + kSimdRays - 1) / kSimdRays;
            const bool simd = simdApproach && s.simd;
#pragma omp parallel for schedule(dynamic, 2) num_threads(threads) reduction(merge : probed)
            for (long gq = 0; gq < groups; ++gq) {
                const long q0 = gq * kSimdRays;
                const int m = static_cast<int>(std::min<long>(kSimdRays, n - q0));
                Ray rays[kSimdRays];
                Accum acc[kSimdRays];
                std::int64_t k[kSimdRays] = {};
                std::size_t px[kSimdRays] = {};
                int rx[kSimdRays], ry[kSimdRays];
                for (int r = 0; r < m; ++r) {
                    px[r] = static_cast<std::size_t>(frontier[static_cast<std::size_t>(q0 + r)]);
                    rx[r] = static_cast<int>(px[r] % static_cast<std::size_t>(c.W));
                    ry[r] = static_cast<int>(px[r] / static_cast<std::size_t>(c.W));
                }
                makeRays(c, rx, ry, m, rays, s.simd);
                castGroup(c, rays, k, acc, m, simd, true);
                for (int r = 0; r < m; ++r) {
                    const std::size_t p = px[r];
                    probed.add(acc[r]);
                    writePixel(out, p, acc[r]);
                    // Marked where the probe found a surface nearer than the reprojected start:
                    // its first hit, or (passages: a closed-band transfer function) its first
                    // sample in a visible cell (a cell whose corners span the band; the sample
                    // itself may have opacity 0). Either way the pixel itself is exact (its
                    // probe cast it from t0); the rule only adds probes. A shell thinner than a step shows only where a
                    // sample happens to fall in its band, a speckle of pixels: without the
                    // second rule a speckle that no periphery pixel touches is never reached
                    // (measured: floating objects 96x96, --jerk 10, a +-5 HU tent, 3 missed
                    // first hits in frame 32, pixels whose neighbours' probes went through the
                    // shell without a hit).
                    const std::int64_t kStart = kStartOf(rays[r], depthBuf[p]);
                    const bool nearer = (acc[r].firstK >= 0 && acc[r].firstK < kStart) ||
                                        (recordPassages && acc[r].visK0 >= 0 && acc[r].visK0 < kStart);
                    pixelDone[p] = nearer ? 2 : 1;
                }
            }
            for (long q = 0; q < n; ++q) {
                const std::size_t p = static_cast<std::size_t>(frontier[static_cast<std::size_t>(q)]);
                if (pixelDone[p] != 2) continue;
                ++marked;
                const int x = static_cast<int>(p % static_cast<std::size_t>(c.W)), y = static_cast<int>(p / static_cast<std::size_t>(c.W));
                for (int dy = -1; dy <= 1; ++dy)
                    for (int dx = -1; dx <= 1; ++dx) {
                        const int xx = x + dx, yy = y + dy;
                        if ((dx || dy) && xx >= 0 && yy >= 0 && xx < c.W && yy < c.H) {
                            const std::size_t pn = static_cast<std::size_t>(yy) * static_cast<std::size_t>(c.W) + static_cast<std::size_t>(xx);
                            if (!pixelVisited[pn] && depthBuf[pn] < kHole) {
                                pixelVisited[pn] = 1;
                                nextFrontier.push_back(static_cast<std::int32_t>(pn));
                            }
                        }
                    }
            }
            frontier.swap(nextFrontier);
        }
    }
    out.stats.newObjectPixels = marked;
    out.stats.leapDetectMs =
        std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - tReprojected).count();

    // (5) Cast every remaining pixel from its reprojected depth; DFB jumps through any empty
    // stretch (paper sec. 4), hole pixels by DFB from t0.
    detail::RayTotals totals = detail::forEachTileRect(
        c.W, c.H, s.tileSize, threads, cancel, [&](int, int x0, int y0, int x1, int y1) {
            return dfbTile(
                c, out, x0, y0, x1, y1,
                [&](std::size_t idx) { return pixelDone[idx] != 0; }, // rendered (and counted) by the detection
                [&](const Ray& ray, std::size_t idx) { return kStartOf(ray, depthBuf[idx]); },
                s.simd, /*reprojectedStarts=*/true);
        });
    totals.merge(probed);
    totals.addTo(out.stats);
}

float* Renderer::Impl::threadDepthBuffer(int rThreads, int tid, std::vector<float>& primary) {
    if (rThreads <= 1) return primary.data();
    auto& mine = threadDepth[static_cast<std::size_t>(tid)];
    mine.assign(primary.size(), kHole);
    return mine.data();
}

void Renderer::Impl::mergeThreadDepth(int rThreads, int threads, std::vector<float>& primary) {
    if (rThreads <= 1) return;
    float* dst = primary.data();
    const std::size_t n = primary.size();
#pragma omp parallel for schedule(static) num_threads(threads)
    for (std::size_t p = 0; p < n; ++p) {
        float m = dst[p];
        for (int t = 0; t < rThreads; ++t) m = std::min(m, threadDepth[static_cast<std::size_t>(t)][p]);
        dst[p] = m;
    }
}

// LeapOptions::hitMesh, beyond the paper: start depths from the previous frame's first-hit
// points (after Yagel and Shi's reprojection of first-hit coordinates, which the paper replaces
// by cells), made conservative in the same sense as the cells.
//
// The previous depth map samples the visible surface at the previous pixels' rays: X_q, the
// first visible sample of pixel q's ray. Each 2x2 block of neighbouring previous pixels is a
// patch of that surface. The argument the cell scheme rests on (a surface seen in this frame
// was seen in the previous one, near where the previous rays sampled it) puts the first visible
// sample Y of a new ray, in the patch it lies in, within a small distance of the convex hull of
// the patch's four hit points (the same holds for the cells: Y within a recorded cell, or
// within the footprint slack of one). It is an assumption, as it is for the cells, and it fails
// more often here: a surface no previous ray sampled near a pixel is covered only by farther
// patches (measured on the abdomen CT: a few missed first hits where the cells miss none,
// README "The hit mesh"; hence off by default). Given it:
//  - the hull lies in the corners' box B (aligned with the camera's axes), and no point of B is
//    nearer to the eye E
//    than |clamp(E, B) - E| (the nearest point of a box clamps each coordinate), so a ray meets
//    the hull no earlier than that distance;
//  - the hull's image lies in the bounding box of the corners' images when every corner is in
//    front of the eye plane (the projection is then a projective map that keeps segments, so
//    the image of the hull is the hull of the images); pixels whose centre lies in that box,
//    widened by meshMarginPx pixels for the surface between the samples, are the patch's
//    footprint;
//  - Y may lie up to one step before X_q's sample along the previous ray (X_q is the first
//    visible *sample*, the visible region may begin up to a step earlier), and off the hull by
//    the surface's own relief between samples: the depth is the box distance less one step and
//    less meshMarginVoxels times the largest voxel gap (the cell scheme's slack is the cell
//    itself: its box, one step less).
// A patch with a corner on or behind the eye plane has an unbounded image: it may cover any
// pixel, so every covered pixel takes at most its box distance (the cells' rule for a cone
// that reaches the horizon). A corner without a hit (the ray left the volume) is left out of
// its patches; a patch without any hit covers nothing. Pixels that no patch covers are holes
// (DFB from t0), and new-object detection runs on the result as on the cells' depths.
void Renderer::Impl::reprojectHitMesh(const FrameCtx& c, const LeapOptions& opt, int threads, std::uint64_t& patches) {
    const int pw = prevCtx.W, ph = prevCtx.H;
    const std::size_t prevPixels = static_cast<std::size_t>(pw) * static_cast<std::size_t>(ph);
    const std::size_t pixels = static_cast<std::size_t>(c.W) * static_cast<std::size_t>(c.H);
    depthBuf.assign(pixels, kHole);
    patches = 0;
    if (prevDepth.size() != prevPixels || pw < 2 || ph < 2) return; // no usable history: all holes
    MeshPoints& m = mesh;
    m.resize(prevPixels);
    // (a) Each previous pixel's hit point in the current camera's coordinates (R, U, F from the
    // eye; any box about the four corners holds their hull, so one aligned with the camera is
    // as good as one aligned with the grid) and its image. The previous ray's direction is
    // makeRay's, F' + a R' - b U' over its length sqrt(1 + a^2 + b^2) (the basis is
    // orthonormal), with F', R', U' and the eye's move written in the current camera's axes.
    // float: 1e-7 relative of a distance, far inside the step the depth is lowered by.
    auto inCam = [&](const glm::dvec3& v) { return glm::dvec3(glm::dot(v, c.R), glm::dot(v, c.U), glm::dot(v, c.F)); };
    const glm::dvec3 Fp = inCam(prevCtx.F), Rp = inCam(prevCtx.R), Up = inCam(prevCtx.U), dE = inCam(prevCtx.eye - c.eye);
#pragma omp parallel for schedule(static) num_threads(threads) if (prevPixels >= 16384)
    for (int y = 0; y < ph; ++y) {
        const double b = ((y + 0.5) - ph * 0.5) / prevCtx.f;
        const glm::dvec3 rowDir = Fp - b * Up;
        const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(pw);
        for (int x = 0; x < pw; ++x) {
            const std::size_t p = row + static_cast<std::size_t>(x);
            const double a = ((x + 0.5) - pw * 0.5) / prevCtx.f;
            const double t = prevDepth[p];
            const double sc = t / std::sqrt(1.0 + a * a + b * b);
            const double cx = dE.x + sc * (rowDir.x + a * Rp.x), cy = dE.y + sc * (rowDir.y + a * Rp.y),
                         cz = dE.z + sc * (rowDir.z + a * Rp.z);
            const bool front = cz > 1e-6;
            const double iz = front ? 1.0 / cz : 0.0;
            m.x[p] = static_cast<float>(cx);
            m.y[p] = static_cast<float>(cy);
            m.z[p] = static_cast<float>(cz);
            m.u[p] = static_cast<float>(c.W * 0.5 + c.f * cx * iz);
            m.v[p] = static_cast<float>(c.H * 0.5 - c.f * cy * iz);
            m.state[p] = static_cast<std::uint8_t>(!(t >= 0.0) ? 0 : front ? 1 : 2);
        }
    }
    // The float coordinates' rounding (1e-7 relative) is covered by 1e-6 of the distance more.
    const float back = static_cast<float>(marginStep(c) + std::max(0.0, opt.meshMarginVoxels) * gapMax);
    // (b) The patches, rows of them in contiguous bands per thread, each into its own buffer
    // (min-merged: order-independent, so thread-count independent). The footprint of a patch is
    // the pixels whose centres lie in the box of its corners' images, widened by meshMarginPx
    // whole pixels on every side. Widening every box by M pixels is a min filter of radius M
    // over the boxes' own pixels, so the boxes are written unwidened into a buffer with M pixels
    // of border (boxes just off the image still reach into it) and the filter runs once, on
    // the whole buffer: about two pixels written per patch instead of (2M + 1)^2. A box that
    // holds no pixel centre (it lies between two) takes the centre before it in each such
    // direction: with M >= 1 that covers the widened box and at most one pixel more.
    const int M = std::clamp(opt.meshMarginPx, 0, 16);
    const float tol = 1e-4f;
    const int W = c.W, H = c.H, PW = W + 2 * M, PH = H + 2 * M;
    meshPad.assign(static_cast<std::size_t>(PW) * static_cast<std::size_t>(PH), kHole);
    const int rows = ph - 1;
    const int rThreads = std::max(1, std::min(threads, rows / 16));
    if (threadDepth.size() < static_cast<std::size_t>(rThreads)) threadDepth.resize(static_cast<std::size_t>(rThreads));
    float whole = kHole;
    std::uint64_t count = 0;
#pragma omp parallel num_threads(rThreads) reduction(+ : count) reduction(min : whole)
    {
        const int tid = omp_get_thread_num();
        float* buf = threadDepthBuffer(rThreads, tid, meshPad);
        // Image columns x0..x1 and rows y0..y1 (-M .. W-1+M, H-1+M), into the bordered buffer.
        auto fillBox = [&](int x0, int x1, int y0, int y1, float l) {
            if (x0 > x1) {
                if (M == 0 || x1 < -M) return;
                x0 = x1;
            }
            if (y0 > y1) {
                if (M == 0 || y1 < -M) return;
                y0 = y1;
            }
            x0 = std::max(x0, -M);
            x1 = std::min(x1, W - 1 + M);
            y0 = std::max(y0, -M);
            y1 = std::min(y1, H - 1 + M);
            for (int yy = y0; yy <= y1; ++yy) {
                float* row = buf + static_cast<std::size_t>(yy + M) * static_cast<std::size_t>(PW) + static_cast<std::size_t>(M);
                for (int xx = x0; xx <= x1; ++xx) row[xx] = std::min(row[xx], l);
            }
        };
        // Pixel centres (x + 0.5, y + 0.5) inside [u0, u1] x [v0, v1] (with a rounding tolerance):
        // columns ceil(u0 - 0.5) .. floor(u1 - 0.5), clamped to [-M - 1, W + M] first (so the
        // conversion to int is defined; NaN goes to the low end).
        const float low = static_cast<float>(-M - 1), Wf = static_cast<float>(W + M), Hf = static_cast<float>(H + M);
        auto ceilIn = [low](float a, float hi) {
            a = std::max(low, std::min(a, hi));
            const int i = static_cast<int>(a);
            return i + (static_cast<float>(i) < a ? 1 : 0);
        };
        auto floorIn = [low](float a, float hi) {
            a = std::max(low, std::min(a, hi));
            const int i = static_cast<int>(a);
            return i - (static_cast<float>(i) > a ? 1 : 0);
        };
        // The eye's distance to the box [lo, hi] (the nearest point clamps each coordinate),
        // lowered as above.
        auto boxDepth = [&](float lx, float hx, float ly, float hy, float lz, float hz) {
            const float dx = std::max(std::max(lx, -hx), 0.0f), dy = std::max(std::max(ly, -hy), 0.0f),
                        dz = std::max(std::max(lz, -hz), 0.0f);
            return std::max(0.0f, std::sqrt(dx * dx + dy * dy + dz * dz) * (1.0f - 1e-6f) - back);
        };
        // Per row of patches: the columns' (two rows') minima and maxima first, then each
        // patch's box, depth and pixel range in branch-free loops over the row (the compiler
        // vectorises them), then the fills. Patches with a corner that is not in front of the
        // eye (or has no hit) take the general path below.
        const std::size_t n = static_cast<std::size_t>(pw);
        std::vector<float> col(10 * n), pd(n);
        std::vector<int> rx0(n), rx1(n), ry0(n), ry1(n);
        std::vector<std::uint8_t> sAll(n), sAny(n);
        float* const cmin[5] = {&col[0], &col[n], &col[2 * n], &col[3 * n], &col[4 * n]};
        float* const cmax[5] = {&col[5 * n], &col[6 * n], &col[7 * n], &col[8 * n], &col[9 * n]};
        const float* const comp[5] = {m.x.data(), m.y.data(), m.z.data(), m.u.data(), m.v.data()};
        const int yBegin = rows * tid / rThreads, yEnd = rows * (tid + 1) / rThreads;
        for (int y = yBegin; y < yEnd; ++y) {
            const std::size_t r0 = static_cast<std::size_t>(y) * n, r1 = r0 + n;
            for (int k = 0; k < 5; ++k) {
                const float* top = comp[k] + r0;
                const float* bot = comp[k] + r1;
                float* lo = cmin[k];
                float* hi = cmax[k];
                for (std::size_t x = 0; x < n; ++x) {
                    lo[x] = std::min(top[x], bot[x]);
                    hi[x] = std::max(top[x], bot[x]);
                }
            }
            const std::uint8_t* st = m.state.data() + r0;
            const std::uint8_t* sb = m.state.data() + r1;
            const std::size_t np = n - 1;
            for (std::size_t x = 0; x < np; ++x) {
                sAll[x] = static_cast<std::uint8_t>(st[x] & st[x + 1] & sb[x] & sb[x + 1]);
                sAny[x] = static_cast<std::uint8_t>(st[x] | st[x + 1] | sb[x] | sb[x + 1]);
                pd[x] = boxDepth(std::min(cmin[0][x], cmin[0][x + 1]), std::max(cmax[0][x], cmax[0][x + 1]),
                                 std::min(cmin[1][x], cmin[1][x + 1]), std::max(cmax[1][x], cmax[1][x + 1]),
                                 std::min(cmin[2][x], cmin[2][x + 1]), std::max(cmax[2][x], cmax[2][x + 1]));
                rx0[x] = ceilIn(std::min(cmin[3][x], cmin[3][x + 1]) - tol - 0.5f, Wf);
                rx1[x] = floorIn(std::max(cmax[3][x], cmax[3][x + 1]) + tol - 0.5f, Wf);
                ry0[x] = ceilIn(std::min(cmin[4][x], cmin[4][x + 1]) - tol - 0.5f, Hf);
                ry1[x] = floorIn(std::max(cmax[4][x], cmax[4][x + 1]) + tol - 0.5f, Hf);
            }
            for (std::size_t x = 0; x < np; ++x) {
                if (sAny[x] == 0) continue; // no hit: covers nothing
                ++count;
                if (sAll[x] == 1) { // all four in front (the common case)
                    fillBox(rx0[x], rx1[x], ry0[x], ry1[x], pd[x]);
                    continue;
                }
                // General: only the corners with a hit; one on or behind the eye plane makes the
                // image unbounded.
                const std::size_t q[4] = {r0 + x, r0 + x + 1, r1 + x, r1 + x + 1};
                float b6[6] = {kHole, -kHole, kHole, -kHole, kHole, -kHole}, uv[4] = {kHole, -kHole, kHole, -kHole};
                bool unbounded = false;
                for (const std::size_t i : q) {
                    if (m.state[i] == 0) continue;
                    b6[0] = std::min(b6[0], m.x[i]);
                    b6[1] = std::max(b6[1], m.x[i]);
                    b6[2] = std::min(b6[2], m.y[i]);
                    b6[3] = std::max(b6[3], m.y[i]);
                    b6[4] = std::min(b6[4], m.z[i]);
                    b6[5] = std::max(b6[5], m.z[i]);
                    if (m.state[i] == 2) {
                        unbounded = true;
                        continue;
                    }
                    uv[0] = std::min(uv[0], m.u[i]);
                    uv[1] = std::max(uv[1], m.u[i]);
                    uv[2] = std::min(uv[2], m.v[i]);
                    uv[3] = std::max(uv[3], m.v[i]);
                }
                const float l = boxDepth(b6[0], b6[1], b6[2], b6[3], b6[4], b6[5]);
                if (unbounded) {
                    whole = std::min(whole, l);
                    continue;
                }
                fillBox(ceilIn(uv[0] - tol - 0.5f, Wf), floorIn(uv[1] + tol - 0.5f, Wf), ceilIn(uv[2] - tol - 0.5f, Hf),
                        floorIn(uv[3] + tol - 0.5f, Hf), l);
            }
        }
    }
    mergeThreadDepth(rThreads, threads, meshPad);
    // The min filter of radius M (square): along the rows into meshRow (W columns, every
    // bordered row), then down the columns into depthBuf.
    meshRow.resize(static_cast<std::size_t>(W) * static_cast<std::size_t>(PH));
#pragma omp parallel for schedule(static) num_threads(threads) if (pixels >= 16384)
    for (int y = 0; y < PH; ++y) {
        const float* in = meshPad.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(PW);
        float* o = meshRow.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(W);
        for (int x = 0; x < W; ++x) {
            float v = in[x];
            for (int d = 1; d <= 2 * M; ++d) v = std::min(v, in[x + d]);
            o[x] = v;
        }
    }
#pragma omp parallel for schedule(static) num_threads(threads) if (pixels >= 16384)
    for (int y = 0; y < H; ++y) {
        float* o = depthBuf.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(W);
        const float* in = meshRow.data() + static_cast<std::size_t>(y) * static_cast<std::size_t>(W);
        for (int x = 0; x < W; ++x) o[x] = in[x];
        for (int d = 1; d <= 2 * M; ++d) {
            const float* r = in + static_cast<std::size_t>(d) * static_cast<std::size_t>(W);
            for (int x = 0; x < W; ++x) o[x] = std::min(o[x], r[x]);
        }
    }
    if (whole < kHole)
        for (float& d : depthBuf)
            if (d < kHole) d = std::min(d, whole);
    patches = count;
}

} // namespace vcnav
