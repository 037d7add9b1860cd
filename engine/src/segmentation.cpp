#include "vcnav/engine/segmentation.hpp"

#include "components.hpp"
#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <cmath>
#include <numbers>
#include <sstream>

namespace vcnav {
namespace {

using detail::RunSet;

// Bits of the working mask (one byte per voxel for every intermediate set: the whole
// segmentation needs one byte per voxel besides the result).
constexpr std::uint8_t kAir = 1;       // HU < airHu
constexpr std::uint8_t kOutside = 2;   // air connected to the slice border (outside the body)
constexpr std::uint8_t kInterior = 4;  // air inside the body
constexpr std::uint8_t kFluid = 8;     // HU > fluidHu (tagged fluid candidates; bone too)
constexpr std::uint8_t kNearAir = 16;  // within r voxels (box) of interior air
constexpr std::uint8_t kNearFluid = 32; // within r voxels of kept fluid
constexpr std::uint8_t kTmp = 64;
constexpr std::uint8_t kCand = 128;    // lumen candidate

using Box = std::array<int, 3>;

// The row kernels of dilateBit, as functions of their own: with every bound and pointer a
// by-value argument (and restrict where the rows are distinct), the compiler vectorises them.
// Written inline in the lambda below they ran one byte at a time: the bounds were captured by
// reference, and a byte store may alias anything, so each iteration reloaded them.
void orRow(std::uint8_t* __restrict acc, const std::uint8_t* __restrict src, int n, std::uint8_t from) {
    for (int i = 0; i < n; ++i) acc[i] |= src[i] & from;
}
void setBitWhere(std::uint8_t* __restrict row, const std::uint8_t* __restrict acc, int n, std::uint8_t to) {
    const std::uint8_t keep = static_cast<std::uint8_t>(~to);
    for (int i = 0; i < n; ++i) row[i] = static_cast<std::uint8_t>((row[i] & keep) | (acc[i] ? to : 0));
}
void moveTmpTo(std::uint8_t* row, int n, std::uint8_t dst, std::uint8_t tmp) {
    for (int i = 0; i < n; ++i)
        row[i] = static_cast<std::uint8_t>(((row[i] & tmp) ? (row[i] | dst) : (row[i] & ~dst)) & ~tmp);
}

// Box dilation of bit src into bit dst (radius r[a] voxels along axis a) inside [lo, hi]: what
// lies outside the box is not read. Separable: three passes of (2r[a]+1)-wide ORs along x, y,
// z, each done on whole rows (vectorisable) and split over the axis it does not read along, so
// no thread reads a row that another one writes.
void dilateBit(Mask& m, std::uint8_t src, std::uint8_t dst, Box radius, Box lo, Box hi) {
    const auto& d = m.dims();
    const long nx = d[0], nxy = static_cast<long>(d[0]) * d[1];
    std::uint8_t* p = m.data();
    const int x0 = lo[0], w = hi[0] - lo[0] + 1;
    auto pass = [&](std::uint8_t from, std::uint8_t to, int axis) {
        const int r = radius[static_cast<std::size_t>(axis)];
        const int par = axis == 2 ? 1 : 2, other = axis == 2 ? 2 : 1;
#pragma omp parallel
        {
            std::vector<std::uint8_t> acc(static_cast<std::size_t>(w));
#pragma omp for schedule(dynamic, 1)
            for (int a = lo[static_cast<std::size_t>(par)]; a <= hi[static_cast<std::size_t>(par)]; ++a)
                for (int b = lo[static_cast<std::size_t>(other)]; b <= hi[static_cast<std::size_t>(other)]; ++b) {
                    const int j = par == 1 ? a : b, k = par == 1 ? b : a;
                    std::uint8_t* row = p + x0 + nx * j + nxy * k;
                    std::fill(acc.begin(), acc.end(), 0);
                    if (axis == 0) {
                        for (int s = -r; s <= r; ++s) {
                            const int i0 = std::max(0, -s), i1 = std::min(w, w - s);
                            // acc and row are distinct buffers (acc is the thread's own).
                            if (i1 > i0) orRow(acc.data() + i0, row + i0 + s, i1 - i0, from);
                        }
                    } else {
                        const int pos = axis == 1 ? j : k;
                        const long stride = axis == 1 ? nx : nxy;
                        const int q0 = std::max(pos - r, lo[static_cast<std::size_t>(axis)]),
                                  q1 = std::min(pos + r, hi[static_cast<std::size_t>(axis)]);
                        for (int q = q0; q <= q1; ++q) {
                            orRow(acc.data(), row + (q - pos) * stride, w, from);
                        }
                    }
                    setBitWhere(row, acc.data(), w, to);
                }
        }
    };
    pass(src, kTmp, 0);
    pass(kTmp, dst, 1);
    pass(dst, kTmp, 2); // the z pass reads dst and writes kTmp ...
#pragma omp parallel for schedule(static)
    for (int k = lo[2]; k <= hi[2]; ++k) // ... and kTmp becomes dst
        for (int j = lo[1]; j <= hi[1]; ++j) moveTmpTo(p + x0 + nx * j + nxy * k, w, dst, kTmp);
}
void dilateBit(Mask& m, std::uint8_t src, std::uint8_t dst, int r, Box lo, Box hi) { dilateBit(m, src, dst, Box{r, r, r}, lo, hi); }

// Air connected to the border of its axial slice is outside the body. Done per 2-D slice, not
// in 3-D: a rectal catheter or a gap in the body outline links the lumen to the outside in a
// few slices only, and then only those slices are lost, not the whole colon.
//
// Scan-line flood fill (4-neighbours in the slice): a popped seed grows to the whole run of open
// (air, not yet outside) pixels along u, the run is marked, and each open sub-run of the two
// neighbouring lines within the run's extent gets one seed (its first pixel). Every open pixel
// 4-connected to a border pixel is reached, exactly as by a pixel-by-pixel fill, but with one
// stack entry per run instead of per pixel (outside air is half of a CT slice).
void markOutside(Mask& work, int axialAxis) {
    const auto& d = work.dims();
    const int a = axialAxis, u = a == 0 ? 1 : 0, w = a == 2 ? 1 : 2;
    const long st[3] = {1, d[0], static_cast<long>(d[0]) * d[1]};
    const int nu = d[static_cast<std::size_t>(u)], nw = d[static_cast<std::size_t>(w)];
    std::uint8_t* p = work.data();
#pragma omp parallel
    {
        std::vector<std::pair<int, int>> stack;
#pragma omp for schedule(dynamic, 1)
        for (int s = 0; s < d[static_cast<std::size_t>(a)]; ++s) {
            const long base = s * st[a];
            auto at = [&](int x, int y) -> std::uint8_t& { return p[base + x * st[u] + y * st[w]]; };
            auto open = [&](int x, int y) {
                const std::uint8_t v = at(x, y);
                return (v & kAir) && !(v & kOutside);
            };
            auto fillFrom = [&](int x0, int y0) {
                if (!open(x0, y0)) return;
                stack.emplace_back(x0, y0);
                while (!stack.empty()) {
                    const auto [x, y] = stack.back();
                    stack.pop_back();
                    if (!open(x, y)) continue; // filled since it was pushed
                    int l = x, r = x;
                    while (l > 0 && open(l - 1, y)) --l;
                    while (r + 1 < nu && open(r + 1, y)) ++r;
                    for (int i = l; i <= r; ++i) at(i, y) |= kOutside;
                    for (const int yn : {y - 1, y + 1}) {
                        if (yn < 0 || yn >= nw) continue;
                        bool inRun = false;
                        for (int i = l; i <= r; ++i) {
                            const bool o = open(i, yn);
                            if (o && !inRun) stack.emplace_back(i, yn);
                            inRun = o;
                        }
                    }
                }
            };
            for (int x = 0; x < nu; ++x) {
                fillFrom(x, 0);
                fillFrom(x, nw - 1);
            }
            for (int y = 0; y < nw; ++y) {
                fillFrom(0, y);
                fillFrom(nu - 1, y);
            }
        }
    }
}

struct CompStats {
    std::size_t voxels = 0, airVoxels = 0;
    double airHuSum = 0.0;
    glm::dvec3 idxSum{0.0};
    Box lo{1 << 30, 1 << 30, 1 << 30}, hi{-1, -1, -1};
};

std::vector<CompStats> componentStats(const RunSet& rs, const Volume& ct, double airHu) {
    std::vector<CompStats> out(static_cast<std::size_t>(rs.components));
    const int ny = rs.dims[1];
    const long rows = static_cast<long>(rs.rowStart.size()) - 1;
    for (long r = 0; r < rows; ++r) {
        const int j = static_cast<int>(r % ny), k = static_cast<int>(r / ny);
        for (std::size_t q = rs.rowStart[static_cast<std::size_t>(r)]; q < rs.rowStart[static_cast<std::size_t>(r) + 1]; ++q) {
            CompStats& c = out[static_cast<std::size_t>(rs.label[q])];
            const std::size_t n = static_cast<std::size_t>(rs.x1[q] - rs.x0[q] + 1);
            c.voxels += n;
            c.idxSum += glm::dvec3(0.5 * (rs.x0[q] + rs.x1[q]) * static_cast<double>(n), static_cast<double>(j) * n,
                                   static_cast<double>(k) * n);
            c.lo = {std::min(c.lo[0], rs.x0[q]), std::min(c.lo[1], j), std::min(c.lo[2], k)};
            c.hi = {std::max(c.hi[0], rs.x1[q]), std::max(c.hi[1], j), std::max(c.hi[2], k)};
            const std::int16_t* row = &ct.at(0, j, k);
            for (int i = rs.x0[q]; i <= rs.x1[q]; ++i)
                if (row[i] < airHu) {
                    ++c.airVoxels;
                    c.airHuSum += row[i];
                }
        }
    }
    return out;
}

void paintComponent(Mask& m, const RunSet& rs, int comp, std::uint8_t value) {
    const int ny = rs.dims[1];
    const long rows = static_cast<long>(rs.rowStart.size()) - 1;
#pragma omp parallel for schedule(static, 256)
    for (long r = 0; r < rows; ++r) {
        const int j = static_cast<int>(r % ny), k = static_cast<int>(r / ny);
        for (std::size_t q = rs.rowStart[static_cast<std::size_t>(r)]; q < rs.rowStart[static_cast<std::size_t>(r) + 1]; ++q)
            if (rs.label[q] == comp)
                std::fill(&m.at(rs.x0[q], j, k), &m.at(rs.x1[q], j, k) + 1, value);
    }
}

// The component at index p, or the component of the nearest set voxel within radiusMm.
int componentNear(const RunSet& rs, const Grid& g, glm::dvec3 idx, double radiusMm) {
    const glm::ivec3 c(static_cast<int>(std::lround(idx.x)), static_cast<int>(std::lround(idx.y)),
                       static_cast<int>(std::lround(idx.z)));
    if (int comp = detail::componentAt(rs, c.x, c.y, c.z); comp >= 0) return comp;
    const glm::dvec3 local = g.indexToLocal(idx);
    int best = -1;
    double bestD = radiusMm * radiusMm;
    const int rx = static_cast<int>(std::ceil(radiusMm / g.minGap(0))) + 1,
              ry = static_cast<int>(std::ceil(radiusMm / g.minGap(1))) + 1,
              rz = static_cast<int>(std::ceil(radiusMm / g.minGap(2))) + 1;
    for (int k = std::max(0, c.z - rz); k <= std::min(g.dim(2) - 1, c.z + rz); ++k)
        for (int j = std::max(0, c.y - ry); j <= std::min(g.dim(1) - 1, c.y + ry); ++j)
            for (int i = std::max(0, c.x - rx); i <= std::min(g.dim(0) - 1, c.x + rx); ++i) {
                const glm::dvec3 q(g.coord(0, i), g.coord(1, j), g.coord(2, k));
                const glm::dvec3 dq = q - local;
                const double dd = glm::dot(dq, dq);
                if (dd > bestD) continue;
                const int comp = detail::componentAt(rs, i, j, k);
                if (comp < 0) continue;
                best = comp;
                bestD = dd;
            }
    return best;
}

double voxelVolumeMm3(const Grid& g) {
    return g.spacing(0) * g.spacing(1) * g.spacing(2); // rectilinear axes: the mean gap
}

std::string worldText(glm::dvec3 p) {
    std::ostringstream s;
    s << p.x << "," << p.y << "," << p.z;
    return s.str();
}

// Per component of rs that `wanted` names, the fraction of its voxels that have air outside the
// body (kOutside) within radiusMm in their own axial slice; 0 for the others. "Within" is a shape
// closer to the disc of that radius than a square: the union of three boxes, radiusMm x 0.414
// radiusMm along either in-plane axis and 0.707 radiusMm square. Every point of it lies within
// 1.09 radiusMm; along the axes and diagonals it reaches radiusMm, between them (near 30
// degrees) only 0.82 radiusMm. A square would reach 1.41 radiusMm on its diagonals and took a
// narrow loop under a thin abdominal wall for a pocket; the bound of 0.75 was measured with this
// shape. On rectilinear
// axes the voxel radii use the smallest gap, so at least that far. Uses bit kNearAir of work,
// which nothing reads after the candidates are made (step 3); the dilations cover the wanted
// components' boxes only.
std::vector<double> fractionBesideTheBody(Mask& work, const RunSet& rs, const std::vector<CompStats>& stats,
                                          const std::vector<char>& wanted, const Grid& g, int axial, double radiusMm) {
    std::vector<double> out(static_cast<std::size_t>(rs.components), 0.0);
    if (rs.components == 0 || !(radiusMm > 0.0) || !std::isfinite(radiusMm)) return out;
    const auto& d = g.dims();
    const int u = axial == 0 ? 1 : 0, v = axial == 2 ? 1 : 2; // the in-plane axes
    auto voxels = [&](int axis, double mm) {
        return static_cast<int>(std::min<double>(d[static_cast<std::size_t>(axis)], std::ceil(mm / g.minGap(axis) - 1e-9)));
    };
    const double kTan = 0.41421356237, kCos = 0.70710678119; // tan 22.5, cos 45 degrees
    std::array<Box, 3> boxes{};
    const double extents[3][2] = {{radiusMm, kTan * radiusMm}, {kTan * radiusMm, radiusMm}, {kCos * radiusMm, kCos * radiusMm}};
    for (std::size_t b = 0; b < 3; ++b) {
        boxes[b][static_cast<std::size_t>(u)] = voxels(u, extents[b][0]);
        boxes[b][static_cast<std::size_t>(v)] = voxels(v, extents[b][1]);
    }
    Box lo{1 << 30, 1 << 30, 1 << 30}, hi{-1, -1, -1};
    const Box reach{voxels(0, radiusMm), voxels(1, radiusMm), voxels(2, radiusMm)};
    for (std::size_t c = 0; c < stats.size(); ++c)
        if (wanted[c])
            for (std::size_t a = 0; a < 3; ++a) {
                const int r = static_cast<int>(a) == axial ? 0 : reach[a];
                lo[a] = std::min(lo[a], std::max(0, stats[c].lo[a] - r));
                hi[a] = std::max(hi[a], std::min(d[a] - 1, stats[c].hi[a] + r));
            }
    if (hi[0] < 0) return out;
    // The wanted components' voxels in run order, each marked once any box reaches outside air.
    std::size_t wantedVoxels = 0;
    for (std::size_t c = 0; c < stats.size(); ++c) wantedVoxels += wanted[c] ? stats[c].voxels : 0;
    std::vector<char> near(wantedVoxels, 0);
    for (const Box& box : boxes) {
        dilateBit(work, kOutside, kNearAir, box, lo, hi);
        std::size_t at = 0;
        const int ny = rs.dims[1];
        for (long r = 0; r + 1 < static_cast<long>(rs.rowStart.size()); ++r) {
            const int j = static_cast<int>(r % ny), k = static_cast<int>(r / ny);
            const std::uint8_t* row = &work.at(0, j, k);
            for (std::size_t q = rs.rowStart[static_cast<std::size_t>(r)]; q < rs.rowStart[static_cast<std::size_t>(r) + 1]; ++q) {
                if (!wanted[static_cast<std::size_t>(rs.label[q])]) continue;
                for (int i = rs.x0[q]; i <= rs.x1[q]; ++i, ++at)
                    near[at] = static_cast<char>(near[at] | ((row[i] & kNearAir) != 0));
            }
        }
    }
    std::vector<std::size_t> count(out.size(), 0);
    std::size_t at = 0;
    for (std::size_t q = 0; q < rs.label.size(); ++q) {
        if (!wanted[static_cast<std::size_t>(rs.label[q])]) continue;
        for (int i = rs.x0[q]; i <= rs.x1[q]; ++i, ++at) count[static_cast<std::size_t>(rs.label[q])] += near[at] != 0;
    }
    for (std::size_t c = 0; c < out.size(); ++c)
        out[c] = stats[c].voxels ? static_cast<double>(count[c]) / static_cast<double>(stats[c].voxels) : 0.0;
    return out;
}

} // namespace

Segmentation segmentLumen(const Volume& ct, const SegmentationOptions& o, Volume* cleanse, Progress* progress) {
    static const char* kStage = "segmentation";
    const Grid& g = ct.grid();
    const auto& d = g.dims();
    Segmentation out;
    out.lumen = Mask(g, 0);
    if (ct.empty()) return out;
    const Box full{d[0] - 1, d[1] - 1, d[2] - 1};
    const double voxMm3 = voxelVolumeMm3(g);
    if (!std::isfinite(o.upWorld.x) || !std::isfinite(o.upWorld.y) || !std::isfinite(o.upWorld.z) ||
        glm::dot(o.upWorld, o.upWorld) == 0.0)
        throw InputError("segmentation: the up direction (against gravity) must be a finite, non-zero vector");

    // 1. Air and fluid candidates.
    Mask work(g, 0);
    {
        const std::int16_t* v = ct.data();
        std::uint8_t* w = work.data();
        const double fluidHu = o.cleansing ? o.fluidHu : 1e9;
#pragma omp parallel for schedule(static)
        for (long i = 0; i < static_cast<long>(ct.size()); ++i)
            w[i] = static_cast<std::uint8_t>((v[i] < o.airHu ? kAir : 0) | (v[i] > fluidHu ? kFluid : 0));
    }
    if (isCancelled(progress)) throw Cancelled();
    reportProgress(progress, kStage, 0.1);

    // 2. Outside air, per axial slice. The axial axis is the image axis closest to the patient's
    // superior direction (world z in LPS), so sagittal or coronal acquisitions work too.
    int axial = 2;
    {
        double bestZ = -1.0;
        for (int a = 0; a < 3; ++a) {
            const double z = std::abs(g.direction()[a][2]);
            if (z > bestZ) {
                bestZ = z;
                axial = a;
            }
        }
    }
    markOutside(work, axial);
    Box airLo{1 << 30, 1 << 30, 1 << 30}, airHi{-1, -1, -1};
    {
        std::uint8_t* w = work.data();
#pragma omp parallel for schedule(static)
        for (long i = 0; i < static_cast<long>(work.size()); ++i)
            if ((w[i] & kAir) && !(w[i] & kOutside)) w[i] |= kInterior | kCand;
        const RunSet interiorRuns = detail::extractRuns(work, kInterior);
        const int ny = d[1];
        for (long r = 0; r + 1 < static_cast<long>(interiorRuns.rowStart.size()); ++r) {
            if (interiorRuns.rowStart[static_cast<std::size_t>(r)] == interiorRuns.rowStart[static_cast<std::size_t>(r) + 1]) continue;
            const int j = static_cast<int>(r % ny), k = static_cast<int>(r / ny);
            airLo = {std::min(airLo[0], interiorRuns.x0[interiorRuns.rowStart[static_cast<std::size_t>(r)]]), std::min(airLo[1], j),
                     std::min(airLo[2], k)};
            airHi = {std::max(airHi[0], interiorRuns.x1[interiorRuns.rowStart[static_cast<std::size_t>(r) + 1] - 1]),
                     std::max(airHi[1], j), std::max(airHi[2], k)};
        }
    }
    if (airHi[0] < 0) {
        out.notes.push_back("no air inside the body");
        if (!o.seedsWorld.empty()) throw InputError("no air inside the body: the seeds select nothing");
        return out;
    }
    if (isCancelled(progress)) throw Cancelled();
    reportProgress(progress, kStage, 0.3);

    // 3. Electronic cleansing, segmentation part: fluid pools touching interior air (within 2
    // voxels: the air-fluid level has a partial-volume layer between them) join the lumen,
    // and so does that layer (voxels next to both air and kept fluid).
    constexpr int kTouch = 2;
    Box fLo{}, fHi{};
    bool anyFluid = false;
    if (o.cleansing) {
        for (int a = 0; a < 3; ++a) {
            fLo[static_cast<std::size_t>(a)] = std::max(0, airLo[static_cast<std::size_t>(a)] - 2 * kTouch);
            fHi[static_cast<std::size_t>(a)] = std::min(full[static_cast<std::size_t>(a)], airHi[static_cast<std::size_t>(a)] + 2 * kTouch);
        }
        RunSet fluid = detail::extractRuns(work, kFluid, fLo, fHi);
        if (fluid.runs() > 0) {
            labelRuns(fluid, false);
            // A pool lies below the air (gravity): keep a fluid component when interior air is
            // within kTouch + 1 voxels straight above one of its voxels, "above" being the image
            // axis closest to o.upWorld (anterior, world -y, for a supine patient; posterior for
            // a prone one; a side for a decubitus scan). Bone next to the lungs or the bowel
            // has no air above it in that sense and is not taken for fluid.
            // (Axis 1 first, then 0 and 2: a tie goes where it went when up was always -y.)
            int ay = 1;
            for (int a : {0, 2})
                if (std::abs(glm::dot(g.direction()[a], o.upWorld)) > std::abs(glm::dot(g.direction()[ay], o.upWorld))) ay = a;
            const int up = glm::dot(g.direction()[ay], o.upWorld) > 0 ? 1 : -1; // index step toward upWorld
            const long strideUp = (ay == 0 ? 1L : ay == 1 ? static_cast<long>(d[0]) : static_cast<long>(d[0]) * d[1]) * up;
            std::vector<char> keep(static_cast<std::size_t>(fluid.components), 0);
            const int ny = d[1];
            for (long r = 0; r + 1 < static_cast<long>(fluid.rowStart.size()); ++r) {
                const int j = static_cast<int>(r % ny), k = static_cast<int>(r / ny);
                for (std::size_t q = fluid.rowStart[static_cast<std::size_t>(r)]; q < fluid.rowStart[static_cast<std::size_t>(r) + 1]; ++q) {
                    if (keep[static_cast<std::size_t>(fluid.label[q])]) continue;
                    for (int i = fluid.x0[q]; i <= fluid.x1[q] && !keep[static_cast<std::size_t>(fluid.label[q])]; ++i) {
                        const int c[3] = {i, j, k};
                        const long v = static_cast<long>(work.index(i, j, k));
                        for (int t = 1; t <= kTouch + 1; ++t) {
                            const int ct2 = c[ay] + t * up;
                            if (ct2 < 0 || ct2 >= d[static_cast<std::size_t>(ay)]) break;
                            if (work.data()[v + t * strideUp] & kInterior) {
                                keep[static_cast<std::size_t>(fluid.label[q])] = 1;
                                break;
                            }
                        }
                    }
                }
            }
            // Drop fluid bits of components that do not touch air (bone, calcifications).
            for (long r = 0; r + 1 < static_cast<long>(fluid.rowStart.size()); ++r) {
                const int j = static_cast<int>(r % ny), k = static_cast<int>(r / ny);
                for (std::size_t q = fluid.rowStart[static_cast<std::size_t>(r)]; q < fluid.rowStart[static_cast<std::size_t>(r) + 1]; ++q) {
                    std::uint8_t* row = &work.at(0, j, k);
                    const bool kept = keep[static_cast<std::size_t>(fluid.label[q])] != 0;
                    for (int i = fluid.x0[q]; i <= fluid.x1[q]; ++i) {
                        if (kept) {
                            row[i] |= kCand;
                            anyFluid = true;
                        } else {
                            row[i] &= static_cast<std::uint8_t>(~kFluid);
                        }
                    }
                }
            }
            if (anyFluid) {
                // The air-fluid layer: next (3x3x3) to both interior air and kept fluid.
                dilateBit(work, kInterior, kNearAir, 1, fLo, fHi);
                dilateBit(work, kFluid, kNearFluid, 1, fLo, fHi);
                std::uint8_t* w = work.data();
#pragma omp parallel for schedule(static)
                for (long i = 0; i < static_cast<long>(work.size()); ++i)
                    if ((w[i] & kNearAir) && (w[i] & kNearFluid)) w[i] |= kCand;
            }
        }
    }
    if (isCancelled(progress)) throw Cancelled();
    reportProgress(progress, kStage, 0.5);

    // 4. Components of the candidates (6-connectivity: air does not leak through a wall that is
    // one voxel thick along a diagonal).
    RunSet cand = detail::extractRuns(work, kCand);
    labelRuns(cand, false);
    const std::vector<CompStats> stats = componentStats(cand, ct, o.airHu);
    auto meanAir = [&](int c) {
        const CompStats& s = stats[static_cast<std::size_t>(c)];
        return s.airVoxels ? s.airHuSum / static_cast<double>(s.airVoxels) : 0.0;
    };
    // The superior end of the axial axis (world z grows toward the head in LPS).
    const int supSlice = g.direction()[axial][2] >= 0.0 ? d[static_cast<std::size_t>(axial)] - 1 : 0;
    auto lungLike = [&](int c) {
        const CompStats& s = stats[static_cast<std::size_t>(c)];
        if (meanAir(c) <= o.lungMeanHu) return false;
        const double ml = static_cast<double>(s.voxels) * voxMm3 / 1000.0;
        const bool superior = supSlice == 0 ? s.lo[static_cast<std::size_t>(axial)] == 0
                                            : s.hi[static_cast<std::size_t>(axial)] == supSlice;
        return ml > o.lungMinMl || superior;
    };
    auto describe = [&](const CompStats& s, double mean, std::string reason) {
        LumenComponent lc;
        lc.voxels = s.voxels;
        lc.volumeMl = static_cast<double>(s.voxels) * voxMm3 / 1000.0;
        lc.meanAirHu = mean;
        lc.centroidWorld = g.indexToWorld(s.idxSum / static_cast<double>(std::max<std::size_t>(1, s.voxels)));
        lc.lo = s.lo;
        lc.hi = s.hi;
        lc.reason = std::move(reason);
        return lc;
    };

    // Airway rule: the components of dark air (< airwayHu) inside the body, within one
    // candidate component (or everywhere when comp < 0).
    auto airwayRuns = [&](int comp) {
        std::uint8_t* w = work.data();
        const std::int16_t* v = ct.data();
        Box lo = comp >= 0 ? stats[static_cast<std::size_t>(comp)].lo : Box{0, 0, 0};
        Box hi = comp >= 0 ? stats[static_cast<std::size_t>(comp)].hi : full;
#pragma omp parallel for schedule(static)
        for (long i = 0; i < static_cast<long>(work.size()); ++i) {
            const bool dark = (w[i] & kInterior) && v[i] < o.airwayHu;
            w[i] = static_cast<std::uint8_t>(dark ? (w[i] | kTmp) : (w[i] & ~kTmp));
        }
        RunSet rs = detail::extractRuns(work, kTmp, lo, hi);
        labelRuns(rs, false);
        return rs;
    };

    struct Pick {
        const RunSet* runs;
        int comp;
        LumenComponent info;
    };
    std::vector<Pick> picks;
    std::vector<RunSet> airwaySets; // owned here so that Pick may point into them
    airwaySets.reserve(o.seedsWorld.size() + 1);

    if (!o.seedsWorld.empty()) {
        for (std::size_t s = 0; s < o.seedsWorld.size(); ++s) {
            const glm::dvec3 idx = g.worldToIndex(o.seedsWorld[s]);
            const int comp = componentNear(cand, g, idx, 5.0);
            if (comp < 0)
                throw InputError("seed " + worldText(o.seedsWorld[s]) +
                                 " is not within 5 mm of any air inside the body");
            const std::string why = "seed " + std::to_string(s + 1);
            if (lungLike(comp)) {
                // The seed is in air that is joined to the lungs (an airway): grow the dark air.
                airwaySets.push_back(airwayRuns(comp));
                const RunSet& rs = airwaySets.back();
                const int ac = componentNear(rs, g, idx, 5.0);
                if (ac >= 0) {
                    const std::vector<CompStats> as = componentStats(rs, ct, o.airHu);
                    picks.push_back({&rs, ac, describe(as[static_cast<std::size_t>(ac)], 0.0, why + " (airway)")});
                    picks.back().info.meanAirHu = as[static_cast<std::size_t>(ac)].airHuSum /
                                                  static_cast<double>(std::max<std::size_t>(1, as[static_cast<std::size_t>(ac)].airVoxels));
                    continue;
                }
                out.notes.push_back(why + ": lung-like air, no darker airway at the seed; the whole region kept");
            }
            bool dup = false;
            for (const Pick& p : picks) dup |= p.runs == &cand && p.comp == comp;
            if (!dup) picks.push_back({&cand, comp, describe(stats[static_cast<std::size_t>(comp)], meanAir(comp), why)});
        }
    } else {
        std::vector<char> eligible(static_cast<std::size_t>(cand.components), 0);
        for (int c = 0; c < cand.components; ++c) {
            const CompStats& s = stats[static_cast<std::size_t>(c)];
            const double ml = static_cast<double>(s.voxels) * voxMm3 / 1000.0;
            // Not bubbles or noise, not lungs, and air (fluid without air is not a lumen we can tell).
            eligible[static_cast<std::size_t>(c)] = ml >= o.minComponentMl && !lungLike(c) && s.airVoxels > 0;
        }
        const std::vector<double> besideBody = fractionBesideTheBody(work, cand, stats, eligible, g, axial, o.besideBodyMm);
        std::vector<char> dropped(eligible.size(), 0);
        int droppedBeside = 0;
        double droppedBesideMl = 0.0;
        for (int c = 0; c < cand.components; ++c) {
            if (!eligible[static_cast<std::size_t>(c)]) continue;
            const CompStats& s = stats[static_cast<std::size_t>(c)];
            if (besideBody[static_cast<std::size_t>(c)] > o.besideBodyMaxFraction) {
                dropped[static_cast<std::size_t>(c)] = 1;
                ++droppedBeside;
                droppedBesideMl += static_cast<double>(s.voxels) * voxMm3 / 1000.0;
                continue;
            }
            picks.push_back({&cand, c, describe(s, meanAir(c), "air")});
        }
        if (droppedBeside > 0) {
            // No longer interior air: the airway rule below, which takes the largest region of
            // dark interior air, would otherwise take such a pocket back.
            const int ny = d[1];
            for (long r = 0; r + 1 < static_cast<long>(cand.rowStart.size()); ++r) {
                const int j = static_cast<int>(r % ny), k = static_cast<int>(r / ny);
                std::uint8_t* row = &work.at(0, j, k);
                for (std::size_t q = cand.rowStart[static_cast<std::size_t>(r)]; q < cand.rowStart[static_cast<std::size_t>(r) + 1]; ++q)
                    if (dropped[static_cast<std::size_t>(cand.label[q])])
                        for (int i = cand.x0[q]; i <= cand.x1[q]; ++i) row[i] &= static_cast<std::uint8_t>(~kInterior);
            }
            std::ostringstream note;
            note.setf(std::ios::fixed);
            note.precision(1);
            note << droppedBeside << " air pocket(s) beside the body left out (" << droppedBesideMl << " ml; over "
                 << std::lround(100.0 * o.besideBodyMaxFraction) << "% of each within " << o.besideBodyMm
                 << " mm of the air outside in its slice)";
            out.notes.push_back(note.str());
        }
        if (picks.empty()) {
            // No bowel-like air (e.g. a chest CT): the airway tree, the largest dark-air region.
            airwaySets.push_back(airwayRuns(-1));
            const RunSet& rs = airwaySets.back();
            if (rs.components > 0) {
                const std::vector<CompStats> as = componentStats(rs, ct, o.airHu);
                int best = 0;
                for (int c = 1; c < rs.components; ++c)
                    if (as[static_cast<std::size_t>(c)].voxels > as[static_cast<std::size_t>(best)].voxels) best = c;
                const CompStats& s = as[static_cast<std::size_t>(best)];
                if (static_cast<double>(s.voxels) * voxMm3 / 1000.0 >= o.minComponentMl) {
                    picks.push_back({&rs, best, describe(s, s.airHuSum / static_cast<double>(std::max<std::size_t>(1, s.airVoxels)), "airway")});
                    out.notes.push_back("no bowel-like air: the airway rule was used");
                }
            }
        }
        // Order along the colon course: rectum (inferior, midline) -> descending colon (patient
        // left, +x in LPS) -> transverse (superior) -> ascending (patient right) -> caecum, i.e.
        // by the angle of the centroid in the coronal plane around the centre of all of them,
        // starting at the bottom and turning towards the patient's left.
        if (picks.size() > 1) {
            glm::dvec3 c(0.0);
            double w = 0.0;
            for (const Pick& p : picks) {
                c += p.info.centroidWorld * static_cast<double>(p.info.voxels);
                w += static_cast<double>(p.info.voxels);
            }
            c /= w;
            auto angle = [&](const Pick& p) {
                const glm::dvec3 r = p.info.centroidWorld - c;
                double a = std::atan2(r.z, r.x) + 0.5 * std::numbers::pi; // bottom = 0
                while (a < 0) a += 2.0 * std::numbers::pi;
                while (a >= 2.0 * std::numbers::pi) a -= 2.0 * std::numbers::pi;
                return a;
            };
            std::stable_sort(picks.begin(), picks.end(), [&](const Pick& a, const Pick& b) { return angle(a) < angle(b); });
        }
    }
    if (isCancelled(progress)) throw Cancelled();
    reportProgress(progress, kStage, 0.7);

    for (const Pick& p : picks) {
        paintComponent(out.lumen, *p.runs, p.comp, 1);
        out.components.push_back(p.info);
        const auto q = static_cast<std::size_t>(std::find(p.runs->label.begin(), p.runs->label.end(), p.comp) - p.runs->label.begin());
        const int row = p.runs->rowOfRun(q);
        out.components.back().voxel = {p.runs->x0[q], row % d[1], row / d[1]};
    }

    // 5. Clean-up: enclosed islands of non-lumen voxels (noise specks, 26-connected, the dual of
    // the 6-connected lumen) of at most maxSpeckMm3 are filled. Polyps and folds are attached
    // to the wall, so they are never enclosed by the lumen and are never touched.
    if (!picks.empty()) {
        Box lo{1 << 30, 1 << 30, 1 << 30}, hi{-1, -1, -1};
        for (const auto& c : out.components)
            for (std::size_t a = 0; a < 3; ++a) {
                lo[a] = std::min(lo[a], c.lo[a]);
                hi[a] = std::max(hi[a], c.hi[a]);
            }
        std::uint8_t* w = work.data();
        const std::uint8_t* l = out.lumen.data();
#pragma omp parallel for schedule(static)
        for (long i = 0; i < static_cast<long>(work.size()); ++i)
            w[i] = static_cast<std::uint8_t>(l[i] ? (w[i] & ~kTmp) : (w[i] | kTmp));
        RunSet rest = detail::extractRuns(work, kTmp, lo, hi);
        labelRuns(rest, true);
        const std::vector<detail::ComponentBox> boxes = detail::componentBoxes(rest);
        for (int c = 0; c < rest.components; ++c) {
            const auto& b = boxes[static_cast<std::size_t>(c)];
            bool touchesBox = false;
            for (std::size_t a = 0; a < 3; ++a) touchesBox |= b.lo[a] <= lo[a] || b.hi[a] >= hi[a];
            if (touchesBox || static_cast<double>(b.voxels) * voxMm3 > o.maxSpeckMm3) continue;
            paintComponent(out.lumen, rest, c, 1);
        }
    }
    reportProgress(progress, kStage, 0.85);

    // 6. Electronic cleansing of the render volume. Every voxel of the lumen or of the band
    // (2 voxels) around the kept fluid that is not plain air is mapped by its fluid fraction:
    // with soft tissue at T and fluid at F, a voxel of HU v holds alpha = (v - T) / (F - T) of
    // fluid, and becomes what it would be with air instead of fluid: T + alpha * (air - T).
    // This is continuous in v, so the partial-volume edge between fluid and wall turns into a
    // smooth air-wall edge at the same place, and tissue (v <= T) is left untouched. Lumen
    // voxels of the air-fluid layer (v below T) become air.
    if (o.cleansing && anyFluid) {
        double fSum = 0.0;
        std::size_t fN = 0;
        for (long i = 0; i < static_cast<long>(work.size()); ++i)
            if ((work.data()[i] & kFluid) && out.lumen.data()[i]) {
                fSum += ct.data()[i];
                ++fN;
            }
        out.fluidVoxels = fN;
        if (fN > 0 && cleanse) {
            constexpr double kTissue = 40.0, kAirHu = -1000.0;
            const double fluidLevel = std::max(o.fluidHu + 100.0, fSum / static_cast<double>(fN));
            // Band around the fluid that is in the lumen.
            std::uint8_t* w = work.data();
            const std::uint8_t* l = out.lumen.data();
#pragma omp parallel for schedule(static)
            for (long i = 0; i < static_cast<long>(work.size()); ++i)
                if (!l[i]) w[i] &= static_cast<std::uint8_t>(~kFluid);
            dilateBit(work, kFluid, kNearFluid, 2, fLo, fHi);
            std::int16_t* cv = cleanse->data();
            const std::int16_t* v = ct.data();
#pragma omp parallel for schedule(static)
            for (long i = 0; i < static_cast<long>(work.size()); ++i) {
                const bool inLumen = l[i] != 0;
                if (!(w[i] & kNearFluid) && !(inLumen && !(w[i] & kAir))) continue;
                if (w[i] & kAir) continue;
                const double hu = v[i];
                double nv = hu;
                if (hu > kTissue) {
                    const double alpha = std::min(1.0, (hu - kTissue) / (fluidLevel - kTissue));
                    nv = kTissue + alpha * (kAirHu - kTissue);
                } else if (inLumen) {
                    nv = kAirHu;
                }
                cv[i] = static_cast<std::int16_t>(std::lround(nv));
            }
        }
    }
    reportProgress(progress, kStage, 1.0);
    return out;
}

} // namespace vcnav
