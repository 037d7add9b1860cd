// The camera on real CT: the trachea of ../shared/data/chest-ct-lungfcp (real noise, real
// partial-volume walls, 0.76 x 0.76 x 2 mm). The lumen and a centerline come from a crude
// test-only extractor (the trachea's air component tracked slice by slice from the top down to
// the carina), not from preprocessing; the test is about the camera on a real wall.
#include "scenes.hpp"
#include "support/support.hpp"
#include "vcnav/camera/camera.hpp"
#include "vcnav/io/volume_io.hpp"

#include <gtest/gtest.h>

using namespace vcnav;
using namespace vcnav::camera;

namespace {

struct Component {
    std::vector<int> pixels; // i + nx * j
    double area = 0;
    glm::dvec2 centroid{0.0};
    bool touchesBorder = false;
};

std::vector<Component> airComponents(const Volume& v, int k, int threshold) {
    const int nx = v.dims()[0], ny = v.dims()[1];
    std::vector<int> label(static_cast<std::size_t>(nx * ny), -1);
    std::vector<Component> comps;
    for (int s = 0; s < nx * ny; ++s) {
        if (label[static_cast<std::size_t>(s)] >= 0 || v.at(s % nx, s / nx, k) >= threshold) continue;
        Component c;
        std::vector<int> stack{s};
        label[static_cast<std::size_t>(s)] = static_cast<int>(comps.size());
        while (!stack.empty()) {
            const int p = stack.back();
            stack.pop_back();
            c.pixels.push_back(p);
            const int i = p % nx, j = p / nx;
            if (i == 0 || j == 0 || i == nx - 1 || j == ny - 1) c.touchesBorder = true;
            const int nb[4][2] = {{1, 0}, {-1, 0}, {0, 1}, {0, -1}};
            for (const auto& d : nb) {
                const int a = i + d[0], b = j + d[1];
                if (a < 0 || b < 0 || a >= nx || b >= ny) continue;
                const int q = a + nx * b;
                if (label[static_cast<std::size_t>(q)] >= 0 || v.at(a, b, k) >= threshold) continue;
                label[static_cast<std::size_t>(q)] = static_cast<int>(comps.size());
                stack.push_back(q);
            }
        }
        comps.push_back(std::move(c));
    }
    return comps;
}

TEST(RealCt, FliesTheTracheaKeepingTheClearance) {
    const auto dir = test::sharedData("chest-ct-lungfcp");
    if (!dir) GTEST_SKIP() << "../shared/data/chest-ct-lungfcp not present";
    Volume ct;
    try {
        ct = io::loadVolume(*dir).volume;
    } catch (const std::exception& e) {
        if (std::string(e.what()).find("not implemented") != std::string::npos)
            GTEST_SKIP() << "this build cannot read DICOM yet: " << e.what();
        throw;
    }
    const Grid& g = ct.grid();
    const int nx = ct.dims()[0], nz = ct.dims()[2];
    const double pixelArea = g.spacing(0) * g.spacing(1);
    const int threshold = -800;
    // The top slice: the one with the largest patient z (superior).
    const bool zUp = g.indexToWorld(glm::dvec3(0, 0, nz - 1)).z > g.indexToWorld(glm::dvec3(0)).z;
    const int k0 = zUp ? nz - 1 : 0, dk = zUp ? -1 : 1;
    // Seed: in the first slice from the top that has one, an enclosed air blob of trachea size
    // near the image's centre column; then follow it down.
    Mask lumen(g, 0);
    std::vector<glm::dvec3> center;
    std::vector<char> prev;
    for (int k = k0; k >= 0 && k < nz; k += dk) {
        std::vector<Component> comps = airComponents(ct, k, threshold);
        const Component* pick = nullptr;
        for (auto& c : comps) {
            if (c.touchesBorder) continue;
            c.area = static_cast<double>(c.pixels.size()) * pixelArea;
            for (int p : c.pixels) c.centroid += glm::dvec2(p % nx, p / nx);
            c.centroid /= static_cast<double>(c.pixels.size());
            if (prev.empty()) {
                if (c.area < 150 || c.area > 600 || std::abs(c.centroid.x - nx / 2.0) > 40) continue;
                if (!pick || std::abs(c.centroid.x - nx / 2.0) < std::abs(pick->centroid.x - nx / 2.0)) pick = &c;
            } else {
                int overlap = 0;
                for (int p : c.pixels) overlap += prev[static_cast<std::size_t>(p)];
                if (overlap > 10 && (!pick || c.pixels.size() > pick->pixels.size()))
                    pick = &c;
            }
        }
        if (!pick && prev.empty()) continue; // above the trachea's top: keep looking
        if (!pick) {
            std::printf("trachea lost at slice %d\n", k);
            break;
        }
        // Stop at the carina or where the component leaks (area jumps).
        if (!prev.empty() && pick->area > 900) {
            std::printf("trachea ends at slice %d (area %.0f mm2)\n", k, pick->area);
            break;
        }
        prev.assign(static_cast<std::size_t>(nx * ct.dims()[1]), 0);
        for (int p : pick->pixels) {
            prev[static_cast<std::size_t>(p)] = 1;
            lumen.at(p % nx, p / nx, k) = 1;
        }
        center.push_back(g.indexToWorld(glm::dvec3(pick->centroid.x, pick->centroid.y, k)));
    }
    ASSERT_GT(center.size(), 20u) << "trachea not found";
    const FloatField edt = test::wallEdt(lumen);
    const ClearanceField field = ClearanceField::fromLumen(lumen);
    FlightOptions o;
    o.speed = 20.0;
    o.fps = 30.0;
    const FlightReport rep = flyAutopilot(field, test::polylinePath(center), o);
    std::printf("trachea: %zu slices, flew %.1f mm, min clearance %.2f mm (%.2f voxels), %s\n", center.size(),
                rep.lengthMm, rep.minClearanceMm, rep.minClearanceVoxels, rep.finalMessage.c_str());
    EXPECT_GE(rep.minClearanceMm, field.required());
    EXPECT_GT(rep.lengthMm, 0.6 * glm::length(center.back() - center.front()));
    for (std::size_t i = 0; i < rep.path.frames.size(); ++i) {
        const glm::dvec3 e = rep.path.frames[i].pose.eye;
        ASSERT_GE(sampleTrilinear(edt, g.worldToIndex(e)), field.required()) << "frame " << i;
        ASSERT_GE(test::exactWallDistanceBelow(lumen, e, field.required() + 1.0), field.required()) << "frame " << i;
    }
}

} // namespace
