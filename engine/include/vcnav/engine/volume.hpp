#pragma once
// Volume grids (DESIGN.md sec. 2). A voxel is a grid point; a cell is the box between eight
// neighbouring grid points. Three grid kinds, as in the paper: cubic (one spacing), regular
// (one spacing per axis) and rectilinear (explicit strictly increasing coordinates per axis).
//
// Spaces:
//   index  - continuous voxel index (i, j, k); voxel centres at integers.
//   local  - millimetres along the grid axes, relative to the origin: local.x = coord_x(i).
//   world  - patient space (LPS, mm): world = origin + direction * local.
// direction is orthonormal (columns are the axis directions), so distances in local and world
// space are equal; the renderer marches rays in local space.
#include <array>
#include <cstddef>
#include <cstdint>
#include <glm/glm.hpp>
#include <string>
#include <vector>

namespace vcnav {

enum class GridKind { Cubic, Regular, Rectilinear };
[[nodiscard]] const char* toString(GridKind kind);

class Grid {
public:
    Grid() = default;
    // Cubic or regular grid: uniform spacing per axis (all > 0, finite).
    static Grid uniform(std::array<int, 3> dims, glm::dvec3 spacing, glm::dvec3 origin = glm::dvec3(0.0),
                        glm::dmat3 direction = glm::dmat3(1.0));
    // Rectilinear grid: coords[a] has dims[a] strictly increasing entries (mm). An axis whose
    // gaps are all equal (to 1e-6 relative) is stored as uniform. Coordinates are relative to
    // coords[a][0]; the first coordinate is folded into the origin along the axis direction.
    static Grid rectilinear(std::array<std::vector<double>, 3> coords, glm::dvec3 origin = glm::dvec3(0.0),
                            glm::dmat3 direction = glm::dmat3(1.0));

    [[nodiscard]] const std::array<int, 3>& dims() const { return dims_; }
    [[nodiscard]] int dim(int axis) const { return dims_[static_cast<std::size_t>(axis)]; }
    [[nodiscard]] std::size_t voxelCount() const;
    [[nodiscard]] GridKind kind() const;
    [[nodiscard]] bool axisUniform(int axis) const { return uniform_[static_cast<std::size_t>(axis)]; }
    // Uniform spacing of an axis; for a rectilinear axis the mean gap.
    [[nodiscard]] double spacing(int axis) const { return spacing_[static_cast<std::size_t>(axis)]; }
    [[nodiscard]] glm::dvec3 spacingVec() const { return {spacing_[0], spacing_[1], spacing_[2]}; }
    // Coordinate (mm, local) of grid line i on an axis; i in [0, dim).
    [[nodiscard]] double coord(int axis, int i) const {
        return coords_[static_cast<std::size_t>(axis)][static_cast<std::size_t>(i)];
    }
    [[nodiscard]] const std::vector<double>& coords(int axis) const {
        return coords_[static_cast<std::size_t>(axis)];
    }
    // Gap between grid lines i and i+1 on an axis.
    [[nodiscard]] double gap(int axis, int i) const { return coord(axis, i + 1) - coord(axis, i); }
    [[nodiscard]] double minGap(int axis) const { return minGap_[static_cast<std::size_t>(axis)]; }
    [[nodiscard]] double maxGap(int axis) const { return maxGap_[static_cast<std::size_t>(axis)]; }
    // Local extent of the grid (the bounding box of all voxel centres) is [0, extent].
    [[nodiscard]] glm::dvec3 extent() const;

    [[nodiscard]] const glm::dvec3& origin() const { return origin_; }
    [[nodiscard]] const glm::dmat3& direction() const { return direction_; }

    // Continuous index <-> local mm. Outside the grid, uniform axes extrapolate linearly and
    // rectilinear axes extrapolate with the first/last gap.
    [[nodiscard]] double indexToLocal(int axis, double idx) const;
    [[nodiscard]] double localToIndex(int axis, double local) const;
    [[nodiscard]] glm::dvec3 indexToLocal(glm::dvec3 idx) const;
    [[nodiscard]] glm::dvec3 localToIndex(glm::dvec3 local) const;
    [[nodiscard]] glm::dvec3 localToWorld(glm::dvec3 local) const { return origin_ + direction_ * local; }
    [[nodiscard]] glm::dvec3 worldToLocal(glm::dvec3 world) const {
        return glm::transpose(direction_) * (world - origin_);
    }
    [[nodiscard]] glm::dvec3 indexToWorld(glm::dvec3 idx) const { return localToWorld(indexToLocal(idx)); }
    [[nodiscard]] glm::dvec3 worldToIndex(glm::dvec3 world) const { return localToIndex(worldToLocal(world)); }

    // True when a continuous index lies inside [0, dim-1] on every axis.
    [[nodiscard]] bool containsIndex(glm::dvec3 idx) const;
    // "Voxel width" for clearance (DESIGN.md sec. 2): the largest spacing at that place, i.e.
    // the largest of the gaps of the cell containing idx (clamped into the grid).
    [[nodiscard]] double voxelWidthAt(glm::dvec3 idx) const;
    // Largest gap anywhere in the grid.
    [[nodiscard]] double maxVoxelWidth() const;

    [[nodiscard]] bool sameGeometry(const Grid& other) const;

private:
    void finish();
    std::array<int, 3> dims_{0, 0, 0};
    std::array<std::vector<double>, 3> coords_;
    std::array<bool, 3> uniform_{true, true, true};
    std::array<double, 3> spacing_{1.0, 1.0, 1.0};
    std::array<double, 3> minGap_{1.0, 1.0, 1.0};
    std::array<double, 3> maxGap_{1.0, 1.0, 1.0};
    glm::dvec3 origin_{0.0};
    glm::dmat3 direction_{1.0};
};

namespace detail {
// Asks the kernel to back [p, p + bytes) with transparent huge pages (Linux madvise
// MADV_HUGEPAGE on the 2 MiB-aligned interior; no-op for small buffers and elsewhere). Call it
// on memory that is allocated but not yet touched. Why: on this project's machines (virtual
// machines) a 4 KiB page fault costs ~14 us, so first touching a 430 MB distance field costs
// 1.5 s of faults, against 0.05 s with 2 MiB pages (measured). The CLI gets the same effect by
// re-executing itself with GLIBC_TUNABLES=glibc.malloc.hugetlb=1; doing it here makes every
// user of the engine (GUI, tests, benchmarks) get it for the big buffers.
void adviseHugePages(void* p, std::size_t bytes);
} // namespace detail

// A scalar image on a grid, x fastest: index = i + nx * (j + ny * k).
// The buffer is reserved first (malloc maps large blocks without touching them), advised to use
// huge pages, and only then filled, so that the first touch already faults in huge pages.
template <class T> class Image3 {
public:
    Image3() = default;
    explicit Image3(Grid grid, T fill = T{}) : grid_(std::move(grid)) {
        const std::size_t n = grid_.voxelCount();
        data_.reserve(n);
        detail::adviseHugePages(data_.data(), n * sizeof(T));
        data_.assign(n, fill);
    }
    Image3(const Image3& o) : grid_(o.grid_) {
        data_.reserve(o.data_.size());
        detail::adviseHugePages(data_.data(), o.data_.size() * sizeof(T));
        data_.assign(o.data_.begin(), o.data_.end());
    }
    Image3& operator=(const Image3& o) {
        if (this != &o) {
            Image3 copy(o);
            *this = std::move(copy);
        }
        return *this;
    }
    Image3(Image3&&) noexcept = default;
    Image3& operator=(Image3&&) noexcept = default;
    ~Image3() = default;

    [[nodiscard]] const Grid& grid() const { return grid_; }
    [[nodiscard]] const std::array<int, 3>& dims() const { return grid_.dims(); }
    [[nodiscard]] std::size_t size() const { return data_.size(); }
    [[nodiscard]] bool empty() const { return data_.empty(); }
    [[nodiscard]] std::size_t index(int i, int j, int k) const {
        const auto& d = grid_.dims();
        return static_cast<std::size_t>(i) +
               static_cast<std::size_t>(d[0]) *
                   (static_cast<std::size_t>(j) + static_cast<std::size_t>(d[1]) * static_cast<std::size_t>(k));
    }
    [[nodiscard]] T& at(int i, int j, int k) { return data_[index(i, j, k)]; }
    [[nodiscard]] const T& at(int i, int j, int k) const { return data_[index(i, j, k)]; }
    [[nodiscard]] T* data() { return data_.data(); }
    [[nodiscard]] const T* data() const { return data_.data(); }
    [[nodiscard]] std::vector<T>& values() { return data_; }
    [[nodiscard]] const std::vector<T>& values() const { return data_; }

private:
    Grid grid_;
    std::vector<T> data_;
};

using Volume = Image3<std::int16_t>; // HU
using Mask = Image3<std::uint8_t>;   // 0/1
using FloatField = Image3<float>;    // distances (mm) and other float data

// Trilinear sample at a continuous index, clamped to the grid (the index is clamped into
// [0, dim-1] per axis first). Works for every grid kind because interpolation weights are
// taken in index space, where the rectilinear local->index mapping is already per cell linear.
[[nodiscard]] float sampleTrilinear(const Volume& v, glm::dvec3 idx);
[[nodiscard]] float sampleTrilinear(const FloatField& f, glm::dvec3 idx);
// Trilinear sample at a world point.
[[nodiscard]] float sampleWorld(const Volume& v, glm::dvec3 world);

// Refuses (InputError with a clear message) a volume whose memory need is absurd: a dimension
// <= 0 or above 65536, a product that overflows, or more bytes than this machine's physical
// memory allows (bytesPerVoxel * voxels * headroom). Returns the voxel count.
std::size_t checkVolumeSize(std::array<std::int64_t, 3> dims, std::size_t bytesPerVoxel, double headroom = 4.0);
// Physical memory of this machine in bytes (sysconf), or 0 if unknown.
[[nodiscard]] std::size_t physicalMemoryBytes();

} // namespace vcnav
