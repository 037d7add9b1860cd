// The ray caster: scene tables, PRC, DFB, ORACLE and the tile loop (DESIGN.md sec. 3, 4, 7).
// LEAP lives in renderer_leap.cpp; the per-sample functions in renderer_impl.hpp.
#include "renderer_impl.hpp"

#include "vcnav/engine/cell_parts.hpp"
#include "vcnav/engine/errors.hpp"

#include <chrono>
#include <cstring>
#include <omp.h>

namespace vcnav {

const char* toString(RenderMode mode) {
    switch (mode) {
    case RenderMode::PRC: return "prc";
    case RenderMode::DFB: return "dfb";
    case RenderMode::LEAP: return "leap";
    case RenderMode::ORACLE: return "oracle";
    }
    return "unknown";
}

RenderMode parseRenderMode(const std::string& name) {
    if (name == "prc") return RenderMode::PRC;
    if (name == "dfb") return RenderMode::DFB;
    if (name == "leap") return RenderMode::LEAP;
    if (name == "oracle") return RenderMode::ORACLE;
    throw InputError("unknown render mode '" + name + "' (expected prc, dfb, leap or oracle)");
}

namespace detail {

void AxisLookup::build(const Grid& g, int axis) {
    n = g.dim(axis);
    uniform = g.axisUniform(axis);
    coord = g.coords(axis);
    extent = coord.back();
    inv = 1.0 / g.spacing(axis);
    const std::size_t cells = n > 1 ? static_cast<std::size_t>(n - 1) : 1;
    gap.assign(cells, 0.0);
    invGap.assign(cells, 0.0);
    for (std::size_t i = 0; n > 1 && i < cells; ++i) {
        gap[i] = coord[i + 1] - coord[i];
        invGap[i] = 1.0 / gap[i];
    }
    gapF.resize(cells);
    // Rounded up, so the float offset never understates the true one by more than float error.
    for (std::size_t i = 0; i < cells; ++i) gapF[i] = std::nextafter(static_cast<float>(gap[i]), 1e30f);
    bucket.clear();
    if (!uniform && n > 1) {
        const double minGap = g.minGap(axis);
        const double want = std::ceil(extent / minGap) + 1.0;
        const std::size_t nb = static_cast<std::size_t>(std::min(want, 4194304.0));
        bucketInv = static_cast<double>(nb) / extent;
        bucket.resize(nb);
        int c = 0;
        for (std::size_t b = 0; b < nb; ++b) {
            const double x = static_cast<double>(b) / bucketInv;
            while (c < n - 2 && coord[static_cast<std::size_t>(c) + 1] <= x) ++c;
            bucket[b] = c;
        }
    }
    const auto sn = static_cast<std::size_t>(n);
    cdLo.assign(sn, 0);
    cdHi.assign(sn, 0);
    cdInv.assign(sn, 0.0f);
    for (int i = 0; i < n && n > 1; ++i) {
        const int lo = std::max(0, i - 1), hi = std::min(n - 1, i + 1);
        cdLo[static_cast<std::size_t>(i)] = lo;
        cdHi[static_cast<std::size_t>(i)] = hi;
        cdInv[static_cast<std::size_t>(i)] = static_cast<float>(1.0 / (coord[static_cast<std::size_t>(hi)] - coord[static_cast<std::size_t>(lo)]));
    }
}

} // namespace detail

Renderer::Impl::Impl(const Scene& scene) {
    if (!scene.volume || scene.volume->empty()) throw InputError("renderer: the scene has no volume");
    vol = scene.volume;
    tf = scene.tf;
    tf.validate();
    if (scene.renderDistance) {
        if (scene.renderDistance->size() != vol->size() || !scene.renderDistance->grid().sameGeometry(vol->grid()))
            throw InputError("renderer: the distance field is not on the volume's grid");
        dist = scene.renderDistance;
        const auto& dv = dist->values();
        // One element of padding: approach8 gathers 32 bits at each 16-bit element.
        distQ.resize(dv.size() + 1, 0);
        const long n = static_cast<long>(dv.size());
#pragma omp parallel for schedule(static)
        for (long i = 0; i < n; ++i) {
            const double d = static_cast<double>(dv[static_cast<std::size_t>(i)]);
            // floor(d * 32) is exact (a power-of-two scale); NaN and negatives give 0 (no jump).
            const double q = d > 0.0 ? std::floor(d * 32.0) : 0.0;
            distQ[static_cast<std::size_t>(i)] = static_cast<std::uint16_t>(std::min(q, 65535.0));
        }
    }
    const Grid& g = vol->grid();
    for (int a = 0; a < 3; ++a) ax[a].build(g, a);
    nx = g.dim(0);
    ny = g.dim(1);
    nz = g.dim(2);
    ox = nx > 1 ? 1 : 0;
    oy = ny > 1 ? static_cast<std::size_t>(nx) : 0;
    oz = nz > 1 ? static_cast<std::size_t>(nx) * static_cast<std::size_t>(ny) : 0;
    extent = g.extent();
    simdRays = cpuHasAvx2();
    // approach8's gathers index the volume and the field with int32.
    simdApproach = dist && cpuHasAvx2() && nx >= 2 && ny >= 2 && nz >= 2 && ax[0].uniform && ax[1].uniform && ax[2].uniform &&
               vol->size() < (std::size_t{1} << 31);
    // H: the largest cell half-diagonal (blockSkipBeaten), from the largest gap per
    // axis (for a rectilinear grid these may come from different cells: an upper bound).
    const double gx = nx > 1 ? g.maxGap(0) : 0.0, gy = ny > 1 ? g.maxGap(1) : 0.0, gz = nz > 1 ? g.maxGap(2) : 0.0;
    halfDiagMax = 0.5 * std::sqrt(gx * gx + gy * gy + gz * gz);
    for (const auto& axis : ax)
        for (double gap : axis.gap) gapMax = std::max(gapMax, gap);
    // Float slack of a jump (see dfbFree): positions are doubles of magnitude <= the box size
    // plus the eye's distance, rounded to ~1e-16 relative; fractions are floats (~6e-8 relative
    // of a gap). 1e-3 mm plus 1e-7 of the largest extent dominates both by orders of magnitude.
    slackMm = 1e-3 + 1e-7 * std::max({extent.x, extent.y, extent.z, g.maxVoxelWidth() * 1e3});

    std::int16_t lo = 32767, hi = -32768;
    for (std::int16_t v : vol->values()) {
        lo = std::min(lo, v);
        hi = std::max(hi, v);
    }
    minHU = lo;
    maxHU = hi;
    const auto range = static_cast<std::size_t>(maxHU - minHU + 1);
    lutA.assign(range + 1, 0.0f);
    lutR.assign(range + 1, 0.0f);
    lutG.assign(range + 1, 0.0f);
    lutB.assign(range + 1, 0.0f);
    // Three entries of padding (kZero, never named by an HU): approach8 gathers 32 bits at
    // each byte entry.
    lutClass.assign(range + 4, detail::kZero);
    for (std::size_t h = 0; h <= range; ++h) {
        const double hu = static_cast<double>(minHU) + static_cast<double>(h);
        const glm::dvec3 col = tf.colorAt(hu);
        lutR[h] = static_cast<float>(col.r);
        lutG[h] = static_cast<float>(col.g);
        lutB[h] = static_cast<float>(col.b);
        // Classify the HU bucket [hu, hu + 1] against the exact piecewise-linear opacity:
        // zero on all of it, positive on all of it (then the interpolated table is positive
        // too: a blend of two positive floats), or mixed (evaluated exactly per sample).
        if (!tf.anyOpacityIn(hu, hu + 1.0)) {
            lutClass[h] = detail::kZero;
        } else {
            bool pos = tf.opacityAt(hu) > 0.0 && tf.opacityAt(hu + 1.0) > 0.0;
            for (const auto& [x, alpha] : tf.opacity)
                if (x > hu && x < hu + 1.0 && !(alpha > 0.0)) pos = false;
            lutClass[h] = pos ? detail::kPositive : detail::kMixed;
        }
    }
    // A band of HU with opacity > 0 that has HU with opacity 0 above it, within the volume's
    // range (LeapOptions::recordPassages; renderer_impl.hpp, historyCells): a whole bucket of
    // zero opacity, or a single integer HU of zero opacity between two visible stretches (cells
    // whose corners all have that HU are invisible; found by a review).
    closedBand = false;
    for (std::size_t h = 0, seenVisible = 0; h < range; ++h) {
        if (seenVisible && (lutClass[h] == detail::kZero || !(tf.opacityAt(static_cast<double>(minHU) + static_cast<double>(h)) > 0.0)))
            closedBand = true;
        if (lutClass[h] != detail::kZero) seenVisible = 1;
    }
    buildLut(0.5);
    buildCellVisibility();
}

void Renderer::Impl::buildCellVisibility() {
    // The tables of huRangeMayBeVisible (prefix counts over lutClass, and the points).
    const std::size_t range = static_cast<std::size_t>(maxHU - minHU + 1);
    visPrefix.assign(range + 1, 0);
    for (std::size_t h = 0; h < range; ++h) visPrefix[h + 1] = visPrefix[h] + (lutClass[h] != detail::kZero ? 1u : 0u);
    visPoint.resize(range);
    for (std::size_t h = 0; h < range; ++h)
        visPoint[h] = tf.opacityAt(static_cast<double>(minHU) + static_cast<double>(h)) > 0.0 ? 1 : 0;
    // Per cell a byte first (rows in parallel, no index arithmetic per cell: this runs for
    // every renderer, i.e. at every change of transfer function in the GUI), packed to bits
    // after. Only cells locate() can name get a 1: i <= nx-2 (or 0 on a one-voxel axis).
    const std::size_t n = vol->size();
    const std::size_t snx = static_cast<std::size_t>(nx), sxy = snx * static_cast<std::size_t>(ny);
    const std::int16_t* v = vol->data();
    const int ci = ox ? nx - 1 : 1, cj = oy ? ny - 1 : 1, ck = oz ? nz - 1 : 1;
    std::vector<std::uint8_t> a(n, 0), b(n);
#pragma omp parallel for collapse(2) schedule(static)
    for (int k = 0; k < ck; ++k)
        for (int j = 0; j < cj; ++j) {
            const std::size_t row = static_cast<std::size_t>(j) * snx + static_cast<std::size_t>(k) * sxy;
            const std::int16_t *r00 = v + row, *r10 = r00 + oy, *r01 = r00 + oz, *r11 = r00 + oy + oz;
            std::uint8_t* out = a.data() + row;
            for (int i = 0; i < ci; ++i) {
                const std::size_t x0 = static_cast<std::size_t>(i), x1 = x0 + ox;
                const std::int16_t lo = std::min(std::min(std::min(r00[x0], r00[x1]), std::min(r10[x0], r10[x1])),
                                                 std::min(std::min(r01[x0], r01[x1]), std::min(r11[x0], r11[x1])));
                const std::int16_t hi = std::max(std::max(std::max(r00[x0], r00[x1]), std::max(r10[x0], r10[x1])),
                                                 std::max(std::max(r01[x0], r01[x1]), std::max(r11[x0], r11[x1])));
                const std::size_t l = static_cast<std::size_t>(lo - minHU), h = static_cast<std::size_t>(hi - minHU);
                out[i] = huRangeMayBeVisible(l, h) ? 1 : 0;
            }
        }
    const long words = static_cast<long>((n + 63) / 64);
    cellVisible.assign(static_cast<std::size_t>(words), 0);
    auto pack = [&](std::vector<std::uint64_t>& bitsOut, std::uint8_t want) {
#pragma omp parallel for schedule(static)
        for (long wd = 0; wd < words; ++wd) {
            const std::size_t first = static_cast<std::size_t>(wd) * 64, last = std::min(n, first + 64);
            std::uint64_t bits = 0;
            for (std::size_t idx = first; idx < last; ++idx)
                if (a[idx] == want) bits |= std::uint64_t{1} << (idx - first);
            bitsOut[static_cast<std::size_t>(wd)] = bits;
        }
    };
    pack(cellVisible, 1);
    // Deep-empty: no visible cell in the 3x3x3 block, by separable OR-dilation of the bytes
    // along x, y and z (rows in parallel), then packed. Cells locate() never names (the last
    // grid line of an axis) stay 0.
    const std::size_t strides[3] = {1, snx, sxy};
    const int dims[3] = {nx, ny, nz};
    for (int q = 0; q < 3; ++q) {
        const std::size_t st = strides[q];
#pragma omp parallel for collapse(2) schedule(static)
        for (int k = 0; k < nz; ++k)
            for (int j = 0; j < ny; ++j) {
                const std::size_t row = static_cast<std::size_t>(j) * snx + static_cast<std::size_t>(k) * sxy;
                const int along = q == 1 ? j : k; // the row's coordinate on axis q (q > 0)
                const bool hasLo = q == 0 || along > 0, hasHi = q == 0 || along + 1 < dims[q];
                const std::uint8_t* in = a.data() + row;
                std::uint8_t* o = b.data() + row;
                if (q == 0) {
                    for (int i = 0; i < nx; ++i)
                        o[i] = static_cast<std::uint8_t>(in[i] | (i > 0 ? in[i - 1] : 0) | (i + 1 < nx ? in[i + 1] : 0));
                } else {
                    for (int i = 0; i < nx; ++i) {
                        std::uint8_t m = in[i];
                        if (hasLo) m = static_cast<std::uint8_t>(m | in[static_cast<std::ptrdiff_t>(i) - static_cast<std::ptrdiff_t>(st)]);
                        if (hasHi) m = static_cast<std::uint8_t>(m | in[static_cast<std::size_t>(i) + st]);
                        o[i] = m;
                    }
                }
            }
        a.swap(b);
    }
    // Mark the cells locate() can name that have no visible cell in their block with 2, then pack them.
#pragma omp parallel for collapse(2) schedule(static)
    for (int k = 0; k < ck; ++k)
        for (int j = 0; j < cj; ++j) {
            std::uint8_t* r = a.data() + static_cast<std::size_t>(j) * snx + static_cast<std::size_t>(k) * sxy;
            for (int i = 0; i < ci; ++i) r[i] = r[i] ? 1 : 2;
        }
    cellDeepEmpty.assign(static_cast<std::size_t>(words), 0);
    pack(cellDeepEmpty, 2);
}

void Renderer::Impl::visibleSubBox(std::size_t base, int i, int j, int k, const int parts[3], glm::dvec3& lo,
                                   glm::dvec3& hi) const {
    const std::int16_t* v = vol->data() + base;
    const double c[8] = {double(v[0]),  double(v[ox]),      double(v[oy]),      double(v[oy + ox]),
                         double(v[oz]), double(v[oz + ox]), double(v[oz + oy]), double(v[oz + oy + ox])};
    const detail::PartBox box = detail::visibleParts(c, parts, minHU, maxHU, [&](int l, int h) {
        return huRangeMayBeVisible(static_cast<std::size_t>(l - minHU), static_cast<std::size_t>(h - minHU));
    });
    if (!box.any) return; // nothing visible found (not expected for a recorded cell): keep the whole box
    const int cell[3] = {i, j, k};
    for (int q = 0; q < 3; ++q) {
        if (parts[q] <= 1) continue;
        const double gap = ax[q].gap[static_cast<std::size_t>(cell[q])], c0 = ax[q].coord[static_cast<std::size_t>(cell[q])];
        if (box.lo[q] > 0) lo[q] = c0 + gap * double(box.lo[q]) / parts[q];
        if (box.hi[q] + 1 < parts[q]) hi[q] = c0 + gap * double(box.hi[q] + 1) / parts[q];
    }
}

float Renderer::Impl::correctedAlpha(double a) const {
    // alpha_step = 1 - (1 - a)^(step/unit), written so that small a stays accurate, and kept
    // strictly positive (at least FLT_MIN) whenever a > 0: the zero set must be exactly the
    // transfer function's (empty-mask argument).
    if (!(a > 0.0)) return 0.0f;
    const double c = -std::expm1(alphaExponent * std::log1p(-std::min(a, 1.0)));
    const float cf = static_cast<float>(std::min(1.0, c));
    return std::max(cf, std::numeric_limits<float>::min());
}

void Renderer::Impl::buildLut(double step) {
    if (step == lutStep) return;
    lutStep = step;
    alphaExponent = step / tf.opacityUnitMm;
    for (std::size_t h = 0; h < lutA.size(); ++h)
        lutA[h] = correctedAlpha(tf.opacityAt(static_cast<double>(minHU) + static_cast<double>(h)));
}

bool Renderer::Impl::makeCtx(const ViewParams& view, const RenderSettings& s, FrameCtx& c) const {
    if (view.width <= 0 || view.height <= 0 || !(view.fovDeg > 0.0 && view.fovDeg < 180.0)) return false;
    if (!(std::isfinite(s.stepMm) && s.stepMm > 0.0)) return false;
    const CameraPose p = view.pose.orthonormalized();
    for (int q = 0; q < 3; ++q)
        if (!std::isfinite(p.eye[q])) return false;
    const Grid& g = vol->grid();
    const glm::dmat3 dt = glm::transpose(g.direction());
    c.eye = g.worldToLocal(p.eye);
    c.F = dt * p.forward;
    c.U = dt * p.up;
    c.R = dt * glm::cross(p.forward, p.up);
    c.W = view.width;
    c.H = view.height;
    c.fovDeg = view.fovDeg;
    c.f = (view.height * 0.5) / std::tan(view.fovDeg * 0.5 * 3.14159265358979323846 / 180.0);
    c.step = s.stepMm;
    c.et = static_cast<float>(std::clamp(s.earlyTermination, 0.0, 1.0));
    if (c.et <= 0.0f) c.et = std::numeric_limits<float>::min();
    const double cue = s.depthCueMm > 0.0 && std::isfinite(s.depthCueMm) ? s.depthCueMm : 0.0;
    c.cueInv2 = cue > 0.0 ? static_cast<float>(1.0 / (cue * cue)) : 0.0f;
    return true;
}

void Renderer::Impl::writePixel(Frame& out, std::size_t idx, const Accum& acc) const {
    auto q = [](float v) {
        const float x = std::clamp(v, 0.0f, 1.0f) * 255.0f + 0.5f;
        return static_cast<std::uint8_t>(x);
    };
    out.rgba[4 * idx + 0] = q(acc.r);
    out.rgba[4 * idx + 1] = q(acc.g);
    out.rgba[4 * idx + 2] = q(acc.b);
    out.rgba[4 * idx + 3] = q(acc.a);
    out.depth[idx] = acc.cell >= 0 ? acc.depth : -1.0f;
    out.cells[idx] = acc.cell;
    historyCells[idx] = acc.historyCell(recordPassages);
}

// PRC, DFB and ORACLE's timed pass: one ray per pixel, screen tiles taken dynamically.
void Renderer::Impl::renderTiles(const FrameCtx& c, const RenderSettings& s, Frame& out,
                                 const std::atomic<bool>* cancel, RenderMode mode) {
    const int threads = s.threads > 0 ? s.threads : omp_get_max_threads();
    if (mode == RenderMode::DFB) {
        detail::forEachTileRect(c.W, c.H, s.tileSize, threads, cancel, [&](int, int x0, int y0, int x1, int y1) {
            return dfbTile(
                c, out, x0, y0, x1, y1, [](std::size_t) { return false; },
                [](const Ray&, std::size_t) { return std::int64_t{0}; }, s.simd);
        }).addTo(out.stats);
        return;
    }
    // Four neighbouring pixels of a row at a time, for makeRays (the same rays as one by one).
    const detail::RayTotals totals = detail::forEachTileRect(
        c.W, c.H, s.tileSize, threads, cancel, [&](int tile, int x0, int y0, int x1, int y1) {
            detail::RayTotals t;
            for (int y = y0; y < y1; ++y)
                for (int xs = x0; xs < x1; xs += 4) {
                    const int m = std::min(4, x1 - xs);
                    int px[4], py[4];
                    for (int r = 0; r < m; ++r) {
                        px[r] = xs + r;
                        py[r] = y;
                    }
                    Ray rays[4];
                    makeRays(c, px, py, m, rays, s.simd);
                    if (mode == RenderMode::ORACLE && simdApproach && s.simd) {
                        std::uint32_t b[4], n[4];
                        Accum acc[4];
                        const std::size_t row = static_cast<std::size_t>(y) * static_cast<std::size_t>(c.W);
                        for (int r = 0; r < m; ++r) {
                            b[r] = oracleBegin[row + static_cast<std::size_t>(xs + r)];
                            n[r] = oracleCount[row + static_cast<std::size_t>(xs + r)];
                        }
                        oracle4(c, rays, oracleK[static_cast<std::size_t>(tile)].data(), b, n, acc, m);
                        for (int r = 0; r < m; ++r) {
                            writePixel(out, row + static_cast<std::size_t>(xs + r), acc[r]);
                            t.add(acc[r]);
                        }
                        continue;
                    }
                    for (int r = 0; r < m; ++r) {
                        const std::size_t idx = static_cast<std::size_t>(y) * static_cast<std::size_t>(c.W) +
                                                static_cast<std::size_t>(xs + r);
                        Accum acc;
                        if (mode == RenderMode::PRC) {
                            march<false>(c, rays[r], 0, acc);
                        } else { // ORACLE: exactly the visible samples PRC found
                            const auto& ks = oracleK[static_cast<std::size_t>(tile)];
                            const std::uint32_t b = oracleBegin[idx], e = b + oracleCount[idx];
                            for (std::uint32_t q = b; q < e; ++q)
                                if (visit(c, rays[r], ks[q], acc)) break;
                        }
                        writePixel(out, idx, acc);
                        t.add(acc);
                    }
                }
            return t;
        });
    totals.addTo(out.stats);
}

// ORACLE's untimed PRC pass: per ray, the k of every sample with opacity > 0 that PRC visits.
void Renderer::Impl::oracleRecord(const FrameCtx& c, const RenderSettings& s, Frame& out,
                                  const std::atomic<bool>* cancel) {
    const int ts = std::max(1, s.tileSize);
    const int tiles = ((c.W + ts - 1) / ts) * ((c.H + ts - 1) / ts);
    const int threads = s.threads > 0 ? s.threads : omp_get_max_threads();
    oracleK.resize(static_cast<std::size_t>(tiles));
    const std::size_t pixels = static_cast<std::size_t>(c.W) * static_cast<std::size_t>(c.H);
    oracleBegin.resize(pixels);
    oracleCount.resize(pixels);
    const detail::RayTotals totals = detail::forEachTile(
        c.W, c.H, s.tileSize, threads, cancel, [&](int tile) { oracleK[static_cast<std::size_t>(tile)].clear(); },
        [&](int tile, int x, int y, std::size_t idx) {
            auto& ks = oracleK[static_cast<std::size_t>(tile)];
            const Ray ray = makeRay(c, x, y);
            Accum acc;
            oracleBegin[idx] = static_cast<std::uint32_t>(ks.size());
            march<false>(c, ray, 0, acc, &ks);
            oracleCount[idx] = static_cast<std::uint32_t>(ks.size()) - oracleBegin[idx];
            return Accum{}; // untimed, uncounted: only the record is kept
        });
    out.stats.cancelled = out.stats.cancelled || totals.cancelled;
}

void Renderer::Impl::render(const ViewParams& view, const RenderSettings& s, Frame& out,
                            const std::atomic<bool>* cancel) {
    auto start = std::chrono::steady_clock::now();
    out.stats = FrameStats{};
    FrameCtx c;
    const bool ok = makeCtx(view, s, c);
    const int W = ok ? c.W : std::max(0, view.width), H = ok ? c.H : std::max(0, view.height);
    const std::size_t pixels = static_cast<std::size_t>(W) * static_cast<std::size_t>(H);
    out.width = W;
    out.height = H;
    out.rgba.resize(4 * pixels);
    out.depth.resize(pixels);
    out.cells.resize(pixels);
    historyCells.resize(pixels);
    if (!ok) { // invalid view or settings: a blank frame, never a throw from the render call
        std::fill(out.rgba.begin(), out.rgba.end(), std::uint8_t{0});
        std::fill(out.depth.begin(), out.depth.end(), -1.0f);
        std::fill(out.cells.begin(), out.cells.end(), std::int64_t{-1});
        hasHistory = false;
        return;
    }
    rayColA.resize(static_cast<std::size_t>(W));
    rayRowB.resize(static_cast<std::size_t>(H));
    for (int x = 0; x < W; ++x) rayColA[static_cast<std::size_t>(x)] = ((x + 0.5) - c.W * 0.5) / c.f;
    for (int y = 0; y < H; ++y) rayRowB[static_cast<std::size_t>(y)] = ((y + 0.5) - c.H * 0.5) / c.f;
    c.colA = rayColA.data();
    c.rowB = rayRowB.data();
    buildLut(c.step);
    cellSkip = s.cellSkip;
    recordPassages = s.leap.recordPassages && closedBand;
    static std::atomic<std::uint64_t> frames{0};
    frameNumber = frames.fetch_add(1, std::memory_order_relaxed) + 1;
    invStep = 1.0 / c.step;
    {
        const double beaten = std::ceil(6.0 * halfDiagMax * invStep) + 1.0;
        blockSkipBeaten = beaten < 1e15 ? static_cast<std::int64_t>(beaten) : std::numeric_limits<std::int64_t>::max();
    }
    RenderMode mode = s.mode;
    if ((mode == RenderMode::DFB || mode == RenderMode::LEAP) && !dist) mode = RenderMode::PRC;
    out.stats.rays = pixels;
    if (mode == RenderMode::ORACLE) {
        oracleRecord(c, s, out, cancel);
        // The timed pass starts with no gradient kept from the untimed one, as every mode does.
        frameNumber = frames.fetch_add(1, std::memory_order_relaxed) + 1;
        start = std::chrono::steady_clock::now(); // renderMs excludes the untimed pass
    }
    if (!out.stats.cancelled) {
        if (mode == RenderMode::LEAP) renderLeap(c, s, out, cancel);
        else renderTiles(c, s, out, cancel, mode);
    }
    out.stats.renderMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - start).count();
    if (out.stats.cancelled) {
        hasHistory = false;
        return;
    }
    // This frame's cell buffer is the next LEAP frame's history (paper sec. 2).
    prevCells.swap(historyCells);
    prevDepth.assign(out.depth.begin(), out.depth.end());
    prevCtx = c;
    prevCtx.colA = prevCtx.rowB = nullptr; // the tables are the next frame's by then
    hasHistory = true;
}

Renderer::Renderer(const Scene& scene) : impl_(std::make_unique<Impl>(scene)) {}
Renderer::~Renderer() = default;

void Renderer::render(const ViewParams& view, const RenderSettings& settings, Frame& out,
                      const std::atomic<bool>* cancel) noexcept {
    impl_->render(view, settings, out, cancel);
}

void Renderer::resetHistory() noexcept { impl_->hasHistory = false; }

} // namespace vcnav
