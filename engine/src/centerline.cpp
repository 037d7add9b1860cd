#include "vcnav/engine/centerline.hpp"

#include "components.hpp"
#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <sstream>

namespace vcnav {

double navClearanceAt(const FloatField& nav, glm::dvec3 world) {
    const Grid& g = nav.grid();
    const glm::dvec3 idx = g.worldToIndex(world);
    if (!g.containsIndex(idx)) return 0.0;
    const glm::dvec3 local = g.worldToLocal(world);
    int c0[3], c1[3];
    for (int a = 0; a < 3; ++a) {
        c0[a] = std::clamp(static_cast<int>(std::floor(idx[a])), 0, g.dim(a) - 1);
        c1[a] = std::min(c0[a] + 1, g.dim(a) - 1);
    }
    // d(p) >= d(c) - |p - c| for each corner c; the best of these bounds.
    double best = 0.0;
    for (int corner = 0; corner < 8; ++corner) {
        const int i = corner & 1 ? c1[0] : c0[0], j = corner & 2 ? c1[1] : c0[1], k = corner & 4 ? c1[2] : c0[2];
        const glm::dvec3 q(g.coord(0, i), g.coord(1, j), g.coord(2, k));
        best = std::max(best, static_cast<double>(nav.at(i, j, k)) - glm::length(local - q));
    }
    return best;
}

namespace {

using detail::RunSet;

// The graph the path is searched on: the navigation box taken every `stride` voxels (dense
// arrays over that coarse box, so a neighbour is an index offset). A coarse voxel is passable
// when its (exact, it is a voxel of the fine field) distance to the wall exceeds half the
// longest step between coarse neighbours: then the straight step between two passable
// neighbours never crosses non-lumen voxels (the distance is 1-Lipschitz), so coarsening cannot
// leak through a thin wall. Stride 1 (every lumen voxel passable) on small lumens; 2 or 3 on
// CT-colonography-sized ones, where the graph would otherwise have millions of voxels.
struct CoarseGraph {
    int s = 1;
    std::array<int, 3> n{0, 0, 0};
    std::vector<float> d;     // fine distance at the coarse voxel
    std::vector<int> label;   // component (fine lumen run label) of passable voxels, else -1
    [[nodiscard]] std::size_t idx(int i, int j, int k) const {
        return static_cast<std::size_t>(i) + static_cast<std::size_t>(n[0]) * (static_cast<std::size_t>(j) + static_cast<std::size_t>(n[1]) * static_cast<std::size_t>(k));
    }
    [[nodiscard]] glm::ivec3 coord(std::size_t id) const {
        const std::size_t nx = static_cast<std::size_t>(n[0]), ny = static_cast<std::size_t>(n[1]);
        return {static_cast<int>(id % nx), static_cast<int>((id / nx) % ny), static_cast<int>(id / (nx * ny))};
    }
};

CoarseGraph buildGraph(const FloatField& nav, std::size_t lumenVoxels, const RunSet& fineRuns) {
    CoarseGraph cg;
    cg.s = lumenVoxels <= 1500000 ? 1 : lumenVoxels <= 12000000 ? 2 : 3;
    const Grid& g = nav.grid();
    for (int a = 0; a < 3; ++a) cg.n[static_cast<std::size_t>(a)] = (g.dim(a) + cg.s - 1) / cg.s;
    const std::size_t total = static_cast<std::size_t>(cg.n[0]) * static_cast<std::size_t>(cg.n[1]) * static_cast<std::size_t>(cg.n[2]);
    cg.d.assign(total, 0.0f);
    cg.label.assign(total, -1);
    double maxStep = 0.0;
    for (int a = 0; a < 3; ++a) maxStep += std::pow(cg.s * g.maxGap(a), 2.0);
    const float pass = cg.s == 1 ? 0.0f : static_cast<float>(0.5 * std::sqrt(maxStep));
#pragma omp parallel for schedule(dynamic, 1)
    for (int k = 0; k < cg.n[2]; ++k)
        for (int j = 0; j < cg.n[1]; ++j)
            for (int i = 0; i < cg.n[0]; ++i) {
                const float v = nav.at(i * cg.s, j * cg.s, k * cg.s);
                const std::size_t id = cg.idx(i, j, k);
                cg.d[id] = v;
                if (v > pass) cg.label[id] = detail::componentAt(fineRuns, i * cg.s, j * cg.s, k * cg.s);
            }
    return cg;
}

// Breadth-first sweep (6-neighbours) over the passable voxels of one label; returns the last
// voxel reached (a farthest one in hop count).
std::size_t farthestByBfs(const CoarseGraph& cg, std::size_t start, std::vector<int>& hops, std::vector<std::size_t>& queue) {
    const int label = cg.label[start];
    queue.clear();
    queue.push_back(start);
    hops[start] = 0;
    std::size_t head = 0, last = start;
    static const int kN[6][3] = {{1, 0, 0}, {-1, 0, 0}, {0, 1, 0}, {0, -1, 0}, {0, 0, 1}, {0, 0, -1}};
    while (head < queue.size()) {
        const std::size_t v = queue[head++];
        last = v;
        const glm::ivec3 c = cg.coord(v);
        for (const auto& nb : kN) {
            const int i = c.x + nb[0], j = c.y + nb[1], k = c.z + nb[2];
            if (i < 0 || j < 0 || k < 0 || i >= cg.n[0] || j >= cg.n[1] || k >= cg.n[2]) continue;
            const std::size_t u = cg.idx(i, j, k);
            if (cg.label[u] != label || hops[u] >= 0) continue;
            hops[u] = hops[v] + 1;
            queue.push_back(u);
        }
    }
    for (std::size_t v : queue) hops[v] = -1; // reset for the next sweep
    return last;
}

// Shortest path from a to b (26-neighbours) with edge cost length / (eps + d)^2, d the mean
// distance to the wall of the two voxels: the path prefers the middle of the lumen.
std::vector<std::size_t> centeredPath(const CoarseGraph& cg, const Grid& g, std::size_t a, std::size_t b) {
    const int label = cg.label[a];
    std::vector<float> dist(cg.d.size(), std::numeric_limits<float>::infinity());
    std::vector<int> parent(cg.d.size(), -1);
    using Item = std::pair<float, std::size_t>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> heap;
    dist[a] = 0.0f;
    heap.push({0.0f, a});
    constexpr double kEps = 0.25; // mm
    while (!heap.empty()) {
        const auto [dv, v] = heap.top();
        heap.pop();
        if (dv > dist[v]) continue;
        if (v == b) break;
        const glm::ivec3 c = cg.coord(v);
        const double nv = cg.d[v];
        for (int dk = -1; dk <= 1; ++dk)
            for (int dj = -1; dj <= 1; ++dj)
                for (int di = -1; di <= 1; ++di) {
                    if (!di && !dj && !dk) continue;
                    const int i = c.x + di, j = c.y + dj, k = c.z + dk;
                    if (i < 0 || j < 0 || k < 0 || i >= cg.n[0] || j >= cg.n[1] || k >= cg.n[2]) continue;
                    const std::size_t u = cg.idx(i, j, k);
                    if (cg.label[u] != label) continue;
                    const int s = cg.s;
                    const double lx = g.coord(0, i * s) - g.coord(0, c.x * s), ly = g.coord(1, j * s) - g.coord(1, c.y * s),
                                 lz = g.coord(2, k * s) - g.coord(2, c.z * s);
                    const double len = std::sqrt(lx * lx + ly * ly + lz * lz);
                    const double dm = kEps + 0.5 * (nv + cg.d[u]);
                    const float nd = static_cast<float>(dv + len / (dm * dm));
                    if (nd < dist[u]) {
                        dist[u] = nd;
                        parent[u] = static_cast<int>(v);
                        heap.push({nd, u});
                    }
                }
    }
    std::vector<std::size_t> path;
    if (parent[b] < 0 && a != b) return path;
    for (long v = static_cast<long>(b); v >= 0; v = v == static_cast<long>(a) ? -1 : parent[static_cast<std::size_t>(v)])
        path.push_back(static_cast<std::size_t>(v));
    std::reverse(path.begin(), path.end());
    return path;
}

std::vector<glm::dvec3> resample(const std::vector<glm::dvec3>& p, double step) {
    std::vector<glm::dvec3> out;
    if (p.empty()) return out;
    out.push_back(p.front());
    double carry = 0.0; // arc length since the last output point
    for (std::size_t i = 1; i < p.size(); ++i) {
        const glm::dvec3 a = p[i - 1], b = p[i];
        const double len = glm::length(b - a);
        double s = step - carry;
        while (s <= len) {
            out.push_back(a + (b - a) * (s / len));
            s += step;
        }
        carry = len - (s - step);
    }
    if (glm::length(out.back() - p.back()) > 1e-9) out.push_back(p.back());
    return out;
}

double requiredClearance(const FloatField& nav, glm::dvec3 world, double voxels, double step) {
    // Strictly more than `voxels` voxel widths, plus half a sample step so that the straight
    // segment between two samples keeps it as well (the distance is 1-Lipschitz).
    return voxels * nav.grid().voxelWidthAt(nav.grid().worldToIndex(world)) * 1.01 + 0.5 * step;
}

// Smooth (Gaussian, sigma in samples) and project back: a smoothed point that comes too close to
// the wall is moved back toward the unsmoothed one until it is clear.
std::vector<glm::dvec3> smoothClear(const std::vector<glm::dvec3>& p, const FloatField& nav, double sigmaSamples,
                                    double clearVoxels, double step, int* unclear) {
    const int n = static_cast<int>(p.size());
    const int half = static_cast<int>(std::ceil(3.0 * sigmaSamples));
    std::vector<double> w(static_cast<std::size_t>(half) + 1);
    for (int i = 0; i <= half; ++i) w[static_cast<std::size_t>(i)] = std::exp(-0.5 * i * i / (sigmaSamples * sigmaSamples));
    std::vector<glm::dvec3> out(p.size());
    *unclear = 0;
    for (int i = 0; i < n; ++i) {
        // Symmetric window that shrinks at the ends, so the ends stay where they are.
        const int h = std::min({half, i, n - 1 - i});
        glm::dvec3 s(0.0);
        double ws = 0.0;
        for (int d = -h; d <= h; ++d) {
            s += p[static_cast<std::size_t>(i + d)] * w[static_cast<std::size_t>(std::abs(d))];
            ws += w[static_cast<std::size_t>(std::abs(d))];
        }
        s /= ws;
        const glm::dvec3 o = p[static_cast<std::size_t>(i)];
        glm::dvec3 best = o;
        for (int t = 10; t >= 0; --t) {
            const glm::dvec3 q = o + (s - o) * (t / 10.0);
            if (navClearanceAt(nav, q) >= requiredClearance(nav, q, clearVoxels, step)) {
                best = q;
                break;
            }
            if (t == 0) ++*unclear;
        }
        out[static_cast<std::size_t>(i)] = best;
    }
    return out;
}

glm::dvec3 rotateLike(glm::dvec3 v, glm::dvec3 from, glm::dvec3 to) {
    // Rotation taking unit `from` to unit `to` (the minimal one), applied to v: parallel transport.
    const glm::dvec3 axis = glm::cross(from, to);
    const double s = glm::length(axis), c = glm::dot(from, to);
    if (s < 1e-12) return v;
    const glm::dvec3 k = axis / s;
    return v * c + glm::cross(k, v) * s + k * glm::dot(k, v) * (1.0 - c);
}

} // namespace

CenterlineResult computeCenterline(const Mask& lumen, const FloatField& nav, std::array<int, 3> off,
                                   const std::vector<std::array<int, 3>>& componentVoxels, const CenterlineOptions& o,
                                   Progress* progress) {
    static const char* kStage = "centerline";
    CenterlineResult res;
    res.path.fovDeg = o.fovDeg;
    (void)lumen;
    if (nav.empty() || componentVoxels.empty()) return res;
    const Grid& g = nav.grid();
    Mask fineLumen(g, 0);
    std::size_t lumenVoxels = 0;
    for (std::size_t i = 0; i < nav.size(); ++i) {
        fineLumen.values()[i] = nav.values()[i] > 0.0f ? 1 : 0;
        lumenVoxels += fineLumen.values()[i];
    }
    RunSet fineRuns = detail::extractRuns(fineLumen, 1);
    labelRuns(fineRuns, false);
    fineLumen = Mask();
    const CoarseGraph cg = buildGraph(nav, lumenVoxels, fineRuns);
    std::vector<int> hops(cg.d.size(), -1);
    std::vector<std::size_t> queue;
    const double step = std::min(0.5, 0.5 * o.sampleMm);

    std::vector<std::vector<glm::dvec3>> lines;
    std::vector<int> seenLabels;
    for (std::size_t ci = 0; ci < componentVoxels.size(); ++ci) {
        if (isCancelled(progress)) throw Cancelled();
        const auto& cv = componentVoxels[ci];
        const int label = detail::componentAt(fineRuns, cv[0] - off[0], cv[1] - off[1], cv[2] - off[2]);
        if (label < 0) {
            res.notes.push_back("component " + std::to_string(ci + 1) + ": its voxel is not in the lumen");
            continue;
        }
        if (std::find(seenLabels.begin(), seenLabels.end(), label) != seenLabels.end()) continue;
        seenLabels.push_back(label);
        // Start at the component's deepest passable voxel; double sweep from there: the farthest
        // voxel from it is one end, the farthest from that end the other.
        long start = -1;
        for (std::size_t id = 0; id < cg.d.size(); ++id)
            if (cg.label[id] == label && (start < 0 || cg.d[id] > cg.d[static_cast<std::size_t>(start)])) start = static_cast<long>(id);
        if (start < 0) {
            res.notes.push_back("component " + std::to_string(ci + 1) + ": too narrow for a path, skipped");
            continue;
        }
        const std::size_t a = farthestByBfs(cg, static_cast<std::size_t>(start), hops, queue);
        const std::size_t b = farthestByBfs(cg, a, hops, queue);
        const std::vector<std::size_t> ids = centeredPath(cg, g, a, b);
        std::vector<glm::dvec3> pts;
        for (std::size_t id : ids) pts.push_back(g.indexToWorld(glm::dvec3(cg.coord(id) * cg.s)));
        if (pts.size() < 2) continue;
        // The ends of the sweep lie at the tips of the lumen, against the wall: trim them back to
        // where the path is clear of the wall.
        std::vector<glm::dvec3> fine = resample(pts, step);
        auto clear = [&](glm::dvec3 q) { return navClearanceAt(nav, q) >= requiredClearance(nav, q, o.clearanceVoxels, step); };
        std::size_t first = 0, last = fine.size();
        while (first < fine.size() && !clear(fine[first])) ++first;
        while (last > first && !clear(fine[last - 1])) --last;
        if (last - first < 2) {
            res.notes.push_back("component " + std::to_string(ci + 1) + ": too narrow for the clearance, skipped");
            continue;
        }
        fine = std::vector<glm::dvec3>(fine.begin() + static_cast<long>(first), fine.begin() + static_cast<long>(last));
        int unclear = 0;
        std::vector<glm::dvec3> smooth = smoothClear(fine, nav, o.smoothMm / step, o.clearanceVoxels, step, &unclear);
        smooth = smoothClear(smooth, nav, 0.5 * o.smoothMm / step, o.clearanceVoxels, step, &unclear);
        if (unclear > 0)
            res.notes.push_back("component " + std::to_string(ci + 1) + ": " + std::to_string(unclear) +
                                " samples where the lumen is narrower than the clearance");
        lines.push_back(resample(smooth, o.sampleMm));
        reportProgress(progress, kStage, static_cast<double>(ci + 1) / static_cast<double>(componentVoxels.size()));
    }
    if (lines.empty()) return res;

    // Orientation: a single component runs from its inferior end (rectum, world z lower in LPS);
    // in a chain each component starts at its end nearest to the previous component's end.
    if (lines.size() == 1) {
        if (lines[0].front().z > lines[0].back().z) std::reverse(lines[0].begin(), lines[0].end());
    } else {
        const auto& n1 = lines[1];
        auto dn = [&](glm::dvec3 p) { return std::min(glm::length(p - n1.front()), glm::length(p - n1.back())); };
        if (dn(lines[0].front()) < dn(lines[0].back())) std::reverse(lines[0].begin(), lines[0].end());
        for (std::size_t i = 1; i < lines.size(); ++i) {
            const glm::dvec3 prev = lines[i - 1].back();
            if (glm::length(lines[i].back() - prev) < glm::length(lines[i].front() - prev))
                std::reverse(lines[i].begin(), lines[i].end());
        }
    }

    // Frames: forward = tangent, up parallel-transported along the path (no flips), starting
    // from the patient's anterior (-y in LPS: up on the screen for a supine patient).
    double t = 0.0;
    glm::dvec3 up(0.0, -1.0, 0.0), prevF(0.0);
    res.minClearanceVoxels = std::numeric_limits<double>::infinity();
    for (std::size_t li = 0; li < lines.size(); ++li) {
        const auto& L = lines[li];
        const std::size_t n = L.size();
        if (li > 0) t += glm::length(L.front() - lines[li - 1].back()) / o.speedMmPerS;
        for (std::size_t i = 0; i < n; ++i) {
            const std::size_t i0 = i >= 2 ? i - 2 : 0, i1 = std::min(n - 1, i + 2);
            glm::dvec3 f = L[i1] - L[i0];
            f = glm::length(f) > 1e-12 ? glm::normalize(f) : (prevF == glm::dvec3(0.0) ? glm::dvec3(0, 0, 1) : prevF);
            if (prevF == glm::dvec3(0.0)) {
                up = up - f * glm::dot(up, f);
                if (glm::length(up) < 1e-6) up = glm::dvec3(0, 0, 1) - f * f.z;
            } else {
                up = rotateLike(up, prevF, f);
                up -= f * glm::dot(up, f);
            }
            up = glm::normalize(up);
            prevF = f;
            if (i > 0) {
                const double seg = glm::length(L[i] - L[i - 1]);
                t += seg / o.speedMmPerS;
                res.lengthMm += seg;
            }
            PathFrame fr;
            fr.t = t;
            fr.pose.eye = L[i];
            fr.pose.forward = f;
            fr.pose.up = up;
            res.path.frames.push_back(fr);
            const double w = g.voxelWidthAt(g.worldToIndex(L[i]));
            res.minClearanceVoxels = std::min(res.minClearanceVoxels, navClearanceAt(nav, L[i]) / w);
        }
    }
    res.components = static_cast<int>(lines.size());
    reportProgress(progress, kStage, 1.0);
    return res;
}

} // namespace vcnav
