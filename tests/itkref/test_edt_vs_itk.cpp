// The exact EDT against ITK's SignedMaurerDistanceMapImageFilter on larger random volumes
// (cubic and regular grids: Maurer takes a spacing per axis; rectilinear grids through a fine
// uniform grid that holds every rectilinear grid point, see below) and against brute force on
// a rectilinear grid.
#include "vcnav/engine/distance_transform.hpp"

#include <gtest/gtest.h>
#include <itkImage.h>
#include <itkSignedMaurerDistanceMapImageFilter.h>

#include <cmath>
#include <cstring>
#include <random>

using namespace vcnav;

namespace {

// Random spheres and single voxels: long feature runs and isolated sites, as in CT masks.
Mask randomMask(const Grid& g, std::uint32_t seed) {
    Mask m(g);
    std::mt19937 rng(seed);
    const auto& d = g.dims();
    for (int s = 0; s < 12; ++s) {
        const double cx = std::uniform_real_distribution<double>(0, d[0])(rng),
                     cy = std::uniform_real_distribution<double>(0, d[1])(rng),
                     cz = std::uniform_real_distribution<double>(0, d[2])(rng),
                     r = std::uniform_real_distribution<double>(1, 9)(rng);
        for (int k = 0; k < d[2]; ++k)
            for (int j = 0; j < d[1]; ++j)
                for (int i = 0; i < d[0]; ++i)
                    if ((i - cx) * (i - cx) + (j - cy) * (j - cy) + (k - cz) * (k - cz) < r * r) m.at(i, j, k) = 1;
    }
    std::bernoulli_distribution dot(0.0005);
    for (auto& v : m.values())
        if (dot(rng)) v = 1;
    return m;
}

// Maurer with double output (its float output computes in float and is off by ~1e-5).
std::vector<double> maurer(const Mask& m) {
    using In = itk::Image<unsigned char, 3>;
    using Out = itk::Image<double, 3>;
    auto img = In::New();
    In::SizeType size;
    In::SpacingType sp;
    for (unsigned a = 0; a < 3; ++a) {
        size[a] = static_cast<itk::SizeValueType>(m.grid().dim(static_cast<int>(a)));
        sp[a] = m.grid().spacing(static_cast<int>(a));
    }
    img->SetRegions(In::RegionType(size));
    img->SetSpacing(sp);
    img->Allocate();
    std::memcpy(img->GetBufferPointer(), m.data(), m.size());
    auto f = itk::SignedMaurerDistanceMapImageFilter<In, Out>::New();
    f->SetInput(img);
    f->SetUseImageSpacing(true);
    f->SetSquaredDistance(false);
    f->SetInsideIsPositive(false);
    f->SetBackgroundValue(0);
    f->Update();
    const double* p = f->GetOutput()->GetBufferPointer();
    std::vector<double> out(p, p + m.size());
    for (double& v : out) v = std::max(0.0, v); // inside the feature set: ours is 0
    return out;
}

void expectMatchesMaurer(const Grid& g, std::uint32_t seed) {
    const Mask m = randomMask(g, seed);
    const FloatField ours = distanceTransform(m);
    const std::vector<double> ref = maurer(m);
    std::size_t checked = 0;
    for (std::size_t i = 0; i < m.size(); ++i) {
        const double o = ours.values()[i], r = ref[i];
        // Float rounding: ours is the exact value rounded toward zero (a few ulps of float).
        ASSERT_NEAR(o, r, 4e-7 * std::max(1.0, r)) << "voxel " << i;
        checked += r > 0.0;
    }
    EXPECT_GT(checked, m.size() / 2); // most voxels are background: the test is not vacuous
}

} // namespace

TEST(EdtVsItk, CubicGridEqualsMaurer) { expectMatchesMaurer(Grid::uniform({96, 80, 64}, glm::dvec3(0.8)), 1); }

TEST(EdtVsItk, RegularGridEqualsMaurer) {
    expectMatchesMaurer(Grid::uniform({90, 77, 61}, glm::dvec3(0.7, 0.7, 1.25)), 2);
    expectMatchesMaurer(Grid::uniform({33, 70, 50}, glm::dvec3(1.5, 0.45, 0.9)), 3);
}

TEST(EdtVsItk, RectilinearGridEqualsBruteForce) {
    std::mt19937 rng(9);
    std::array<std::vector<double>, 3> c;
    const std::array<int, 3> n{44, 37, 30};
    for (int a = 0; a < 3; ++a) {
        double x = 0;
        for (int i = 0; i < n[static_cast<std::size_t>(a)]; ++i) {
            c[static_cast<std::size_t>(a)].push_back(x);
            x += std::uniform_real_distribution<double>(0.3, 2.5)(rng);
        }
    }
    const Grid g = Grid::rectilinear(c);
    Mask m(g);
    std::bernoulli_distribution on(0.002);
    std::vector<std::array<int, 3>> sites;
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i)
                if (on(rng)) {
                    m.at(i, j, k) = 1;
                    sites.push_back({i, j, k});
                }
    for (int j = 0; j < n[1]; ++j) { // a wall of feature voxels: long runs
        m.at(30, j, 10) = 1;
        sites.push_back({30, j, 10});
    }
    const FloatField ours = distanceTransform(m);
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) {
                double best = INFINITY;
                for (const auto& s : sites) {
                    const double dx = g.coord(0, s[0]) - g.coord(0, i), dy = g.coord(1, s[1]) - g.coord(1, j),
                                 dz = g.coord(2, s[2]) - g.coord(2, k);
                    best = std::min(best, dx * dx + dy * dy + dz * dz);
                }
                const double exact = std::sqrt(best), o = ours.at(i, j, k);
                ASSERT_LE(o, exact * (1 + 1e-12)) << i << "," << j << "," << k; // rounded toward zero
                ASSERT_NEAR(o, exact, 4e-7 * std::max(1.0, exact)) << i << "," << j << "," << k;
            }
}

// Maurer has no rectilinear grids, but a rectilinear grid whose coordinates are all multiples
// of a unit u per axis is a subset of the uniform grid of spacing u. Put the rectilinear mask's
// values at those points and background everywhere else: the features are then exactly the
// rectilinear features, at the same positions, so Maurer's distance at an embedded point is
// the rectilinear grid's exact EDT there.
TEST(EdtVsItk, RectilinearGridEqualsMaurerOnAnEmbeddingGrid) {
    std::mt19937 rng(21);
    const glm::dvec3 unit(0.35, 0.5, 0.25);
    const std::array<int, 3> n{56, 47, 40};
    std::array<std::vector<double>, 3> c;
    std::array<std::vector<int>, 3> fineIndex;
    std::array<int, 3> fineDims{};
    for (int a = 0; a < 3; ++a) {
        int f = 0;
        for (int i = 0; i < n[static_cast<std::size_t>(a)]; ++i) {
            fineIndex[static_cast<std::size_t>(a)].push_back(f);
            c[static_cast<std::size_t>(a)].push_back(f * unit[a]);
            f += std::uniform_int_distribution<int>(1, 6)(rng); // gaps of 1 to 6 units
        }
        fineDims[static_cast<std::size_t>(a)] = fineIndex[static_cast<std::size_t>(a)].back() + 1;
    }
    const Grid g = Grid::rectilinear(c);
    ASSERT_EQ(g.kind(), GridKind::Rectilinear);
    const Mask m = randomMask(g, 22);
    Mask fine(Grid::uniform(fineDims, unit), 0);
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i)
                fine.at(fineIndex[0][static_cast<std::size_t>(i)], fineIndex[1][static_cast<std::size_t>(j)],
                        fineIndex[2][static_cast<std::size_t>(k)]) = m.at(i, j, k);
    const FloatField ours = distanceTransform(m);
    const std::vector<double> ref = maurer(fine);
    std::size_t checked = 0;
    for (int k = 0; k < n[2]; ++k)
        for (int j = 0; j < n[1]; ++j)
            for (int i = 0; i < n[0]; ++i) {
                const std::size_t fi = static_cast<std::size_t>(fineIndex[0][static_cast<std::size_t>(i)]) +
                                       static_cast<std::size_t>(fineDims[0]) *
                                           (static_cast<std::size_t>(fineIndex[1][static_cast<std::size_t>(j)]) +
                                            static_cast<std::size_t>(fineDims[1]) *
                                                static_cast<std::size_t>(fineIndex[2][static_cast<std::size_t>(k)]));
                const double o = ours.at(i, j, k), r = ref[fi];
                ASSERT_NEAR(o, r, 4e-7 * std::max(1.0, r)) << i << "," << j << "," << k;
                checked += r > 0.0;
            }
    EXPECT_GT(checked, m.size() / 2);
}
