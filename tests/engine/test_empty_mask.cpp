#include "vcnav/engine/renderer.hpp"

#include <gtest/gtest.h>
#include <random>

using namespace vcnav;

// Brute force of the definition: a voxel is empty iff no cell it belongs to has a corner HU
// interval on which the transfer function is positive (checked by dense sampling of the TF).
TEST(EmptyMask, MatchesDefinitionOnRandomVolumes) {
    std::mt19937 rng(3);
    for (int trial = 0; trial < 10; ++trial) {
        TransferFunction tf;
        const double a = std::uniform_real_distribution<double>(-800, 0)(rng);
        tf.opacity = {{-1024, 0.0}, {a, 0.0}, {a + 0.5, 0.3}, {a + 100, 1.0}, {3071, 1.0}};
        tf.color = {{-1024, {1, 1, 1}}};
        Volume v(Grid::uniform({7, 6, 5}, glm::dvec3(1.0)));
        std::uniform_int_distribution<int> hu(-1000, 200);
        for (auto& x : v.values()) x = static_cast<std::int16_t>(hu(rng));
        const Mask m = computeEmptyMask(v, tf);
        for (int k = 0; k < 5; ++k)
            for (int j = 0; j < 6; ++j)
                for (int i = 0; i < 7; ++i) {
                    bool visible = false;
                    for (int dk = -1; dk <= 0; ++dk)
                        for (int dj = -1; dj <= 0; ++dj)
                            for (int di = -1; di <= 0; ++di) {
                                const int ci = i + di, cj = j + dj, ck = k + dk;
                                if (ci < 0 || cj < 0 || ck < 0 || ci >= 6 || cj >= 5 || ck >= 4) continue;
                                int lo = 32767, hi = -32768;
                                for (int c = 0; c < 8; ++c) {
                                    const int h = v.at(ci + (c & 1), cj + ((c >> 1) & 1), ck + (c >> 2));
                                    lo = std::min(lo, h);
                                    hi = std::max(hi, h);
                                }
                                for (double x = lo; x <= hi; x += 0.25)
                                    if (tf.opacityAt(x) > 0) visible = true;
                            }
                    EXPECT_EQ(m.at(i, j, k), visible ? 0 : 1) << i << "," << j << "," << k;
                }
    }
}
