#include "components.hpp"

#include <algorithm>
#include <numeric>

namespace vcnav::detail {

int RunSet::rowOfRun(std::size_t run) const {
    const auto it = std::upper_bound(rowStart.begin(), rowStart.end(), run);
    return static_cast<int>(it - rowStart.begin()) - 1;
}

RunSet extractRuns(const Mask& m, std::uint8_t bits) {
    const auto& d = m.dims();
    return extractRuns(m, bits, {0, 0, 0}, {d[0] - 1, d[1] - 1, d[2] - 1});
}

RunSet extractRuns(const Mask& m, std::uint8_t bits, std::array<int, 3> lo, std::array<int, 3> hi) {
    RunSet rs;
    rs.dims = m.dims();
    const int nx = rs.dims[0], ny = rs.dims[1], nz = rs.dims[2];
    const long rows = static_cast<long>(ny) * nz;
    std::vector<std::size_t> count(static_cast<std::size_t>(rows) + 1, 0);
    const std::uint8_t* data = m.data();
    auto inBox = [&](long r) {
        const int j = static_cast<int>(r % ny), k = static_cast<int>(r / ny);
        return j >= lo[1] && j <= hi[1] && k >= lo[2] && k <= hi[2];
    };
    // Two sweeps (count, then fill) so that the runs lie in row order without a merge.
#pragma omp parallel for schedule(static, 256)
    for (long r = 0; r < rows; ++r) {
        if (!inBox(r)) continue;
        const std::uint8_t* row = data + static_cast<std::size_t>(r) * static_cast<std::size_t>(nx);
        std::size_t c = 0;
        bool in = false;
        for (int i = lo[0]; i <= hi[0]; ++i) {
            const bool v = (row[i] & bits) != 0;
            c += v && !in;
            in = v;
        }
        count[static_cast<std::size_t>(r) + 1] = c;
    }
    rs.rowStart.resize(count.size());
    std::partial_sum(count.begin(), count.end(), rs.rowStart.begin());
    const std::size_t total = rs.rowStart.back();
    rs.x0.resize(total);
    rs.x1.resize(total);
#pragma omp parallel for schedule(static, 256)
    for (long r = 0; r < rows; ++r) {
        std::size_t at = rs.rowStart[static_cast<std::size_t>(r)];
        if (at == rs.rowStart[static_cast<std::size_t>(r) + 1]) continue;
        const std::uint8_t* row = data + static_cast<std::size_t>(r) * static_cast<std::size_t>(nx);
        int start = -1;
        for (int i = lo[0]; i <= hi[0] + 1; ++i) {
            const bool v = i <= hi[0] && (row[i] & bits) != 0;
            if (v && start < 0) start = i;
            if (!v && start >= 0) {
                rs.x0[at] = start;
                rs.x1[at] = i - 1;
                ++at;
                start = -1;
            }
        }
    }
    (void)nz;
    return rs;
}

namespace {
int findRoot(std::vector<int>& parent, int a) {
    while (parent[static_cast<std::size_t>(a)] != a) {
        parent[static_cast<std::size_t>(a)] = parent[static_cast<std::size_t>(parent[static_cast<std::size_t>(a)])];
        a = parent[static_cast<std::size_t>(a)];
    }
    return a;
}
void unite(std::vector<int>& parent, int a, int b) {
    a = findRoot(parent, a);
    b = findRoot(parent, b);
    if (a == b) return;
    if (a < b) std::swap(a, b);
    parent[static_cast<std::size_t>(a)] = b;
}
} // namespace

void labelRuns(RunSet& rs, bool connectivity26) {
    const int ny = rs.dims[1], nz = rs.dims[2];
    const std::size_t n = rs.runs();
    std::vector<int> parent(n);
    std::iota(parent.begin(), parent.end(), 0);
    const int slack = connectivity26 ? 1 : 0; // diagonal neighbours: x ranges may be 1 apart
    auto connectRows = [&](long ra, long rb) {
        std::size_t a = rs.rowStart[static_cast<std::size_t>(ra)], ae = rs.rowStart[static_cast<std::size_t>(ra) + 1];
        std::size_t b = rs.rowStart[static_cast<std::size_t>(rb)], be = rs.rowStart[static_cast<std::size_t>(rb) + 1];
        while (a < ae && b < be) {
            if (rs.x1[a] + slack >= rs.x0[b] && rs.x1[b] + slack >= rs.x0[a])
                unite(parent, static_cast<int>(a), static_cast<int>(b));
            if (rs.x1[a] < rs.x1[b]) ++a;
            else ++b;
        }
    };
    for (int k = 0; k < nz; ++k)
        for (int j = 0; j < ny; ++j) {
            const long r = j + static_cast<long>(ny) * k;
            if (rs.rowStart[static_cast<std::size_t>(r)] == rs.rowStart[static_cast<std::size_t>(r) + 1]) continue;
            // Runs within one row never touch (they are separated by at least one voxel).
            if (j > 0) connectRows(r, r - 1);
            if (k > 0) connectRows(r, r - ny);
            if (connectivity26 && k > 0) {
                if (j > 0) connectRows(r, r - ny - 1);
                if (j + 1 < ny) connectRows(r, r - ny + 1);
            }
        }
    rs.label.assign(n, -1);
    std::vector<int> id(n, -1);
    int next = 0;
    for (std::size_t i = 0; i < n; ++i) {
        const int root = findRoot(parent, static_cast<int>(i));
        if (id[static_cast<std::size_t>(root)] < 0) id[static_cast<std::size_t>(root)] = next++;
        rs.label[i] = id[static_cast<std::size_t>(root)];
    }
    rs.components = next;
}

std::vector<ComponentBox> componentBoxes(const RunSet& rs) {
    std::vector<ComponentBox> out(static_cast<std::size_t>(rs.components));
    const int ny = rs.dims[1];
    const long rows = static_cast<long>(rs.rowStart.size()) - 1;
    for (long r = 0; r < rows; ++r) {
        const int j = static_cast<int>(r % ny), k = static_cast<int>(r / ny);
        for (std::size_t q = rs.rowStart[static_cast<std::size_t>(r)]; q < rs.rowStart[static_cast<std::size_t>(r) + 1]; ++q) {
            ComponentBox& b = out[static_cast<std::size_t>(rs.label[q])];
            b.voxels += static_cast<std::size_t>(rs.x1[q] - rs.x0[q] + 1);
            b.lo = {std::min(b.lo[0], rs.x0[q]), std::min(b.lo[1], j), std::min(b.lo[2], k)};
            b.hi = {std::max(b.hi[0], rs.x1[q]), std::max(b.hi[1], j), std::max(b.hi[2], k)};
        }
    }
    return out;
}

int componentAt(const RunSet& rs, int i, int j, int k) {
    if (i < 0 || j < 0 || k < 0 || i >= rs.dims[0] || j >= rs.dims[1] || k >= rs.dims[2]) return -1;
    const std::size_t r = static_cast<std::size_t>(j) + static_cast<std::size_t>(rs.dims[1]) * static_cast<std::size_t>(k);
    for (std::size_t q = rs.rowStart[r]; q < rs.rowStart[r + 1]; ++q)
        if (rs.x0[q] <= i && i <= rs.x1[q]) return rs.label.empty() ? 0 : rs.label[q];
    return -1;
}

} // namespace vcnav::detail
