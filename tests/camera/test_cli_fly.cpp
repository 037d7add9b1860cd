// vcnav-cli fly end to end on a preprocessed folder (lumen.mha + centerline.json): the path
// file it writes is checked independently (EDT of the lumen read back, ends reached, times).
#include "scenes.hpp"
#include "support/support.hpp"
#include "vcnav/io/json_files.hpp"
#include "vcnav/io/volume_io.hpp"

#include <gtest/gtest.h>

using namespace vcnav;
using vcnav::test::GridVariant;

namespace {

TEST(CliFly, FliesEndToEndBothWaysOnAnAnisotropicVolume) {
    test::TempDir tmp;
    const GridVariant v = GridVariant::Anisotropic;
    const Grid g = test::makeGrid(v, glm::dvec3(0.0), glm::dvec3(56.0, 56.0, 48.0));
    std::vector<glm::dvec3> curve;
    for (const glm::dvec3& p : test::helixCurve(glm::dvec3(28, 28, 8), 18.0, 24.0, 1.25, 300))
        curve.push_back(test::boxToWorld(v, p));
    const Mask lumen = test::tubeLumen(g, curve, [](std::size_t) { return 5.0; });
    std::filesystem::create_directories(tmp / "pre");
    io::writeMha(tmp / "pre" / "lumen.mha", lumen);
    io::writePath(tmp / "pre" / "centerline.json", test::polylinePath(curve));
    const FloatField edt = test::wallEdt(lumen);
    const double required = 2.0 * g.maxVoxelWidth();

    for (const char* dir : {"antegrade", "retrograde"}) {
        const auto out = tmp / (std::string(dir) + ".json");
        std::string log;
        const std::string cmd = test::cliPath().string() + " fly " + (tmp / "pre").string() + " -o " + out.string() +
                                " --direction " + dir + " --speed 30 --fps 24";
        ASSERT_EQ(test::runCommand(cmd, &log), 0) << log;
        EXPECT_NE(log.find("minimum clearance"), std::string::npos) << log;
        EXPECT_NE(log.find("arrived"), std::string::npos) << log;
        const Path p = io::readPath(out);
        ASSERT_GT(p.frames.size(), 50u);
        const bool ante = std::string(dir) == "antegrade";
        EXPECT_LT(glm::length(p.frames.front().pose.eye - (ante ? curve.front() : curve.back())), 3.0);
        EXPECT_LT(glm::length(p.frames.back().pose.eye - (ante ? curve.back() : curve.front())), 6.0);
        for (std::size_t i = 0; i < p.frames.size(); ++i) {
            ASSERT_NEAR(p.frames[i].t, static_cast<double>(i) / 24.0, 1e-9);
            ASSERT_GE(sampleTrilinear(edt, g.worldToIndex(p.frames[i].pose.eye)), required) << "frame " << i;
            ASSERT_GE(test::exactWallDistanceBelow(lumen, p.frames[i].pose.eye, required + 1.0), required);
            if (i > 0) {
                const double turn = std::acos(std::clamp(
                    glm::dot(glm::normalize(p.frames[i].pose.forward), glm::normalize(p.frames[i - 1].pose.forward)),
                    -1.0, 1.0));
                ASSERT_LT(turn, 6.0 / 24.0 + 1e-6) << "sudden flip at frame " << i;
            }
        }
    }
}

TEST(CliFly, BadInputIsAOneLineErrorWithExitCode2) {
    test::TempDir tmp;
    std::string log;
    const std::string cli = test::cliPath().string();
    EXPECT_EQ(test::runCommand(cli + " fly --help", &log), 0);
    EXPECT_NE(log.find("usage: vcnav-cli fly"), std::string::npos);
    EXPECT_EQ(test::runCommand(cli + " fly " + (tmp / "missing").string() + " -o " + (tmp / "o.json").string(), &log), 2);
    EXPECT_EQ(test::runCommand(cli + " fly " + tmp.path().string(), &log), 2) << log; // no -o
    EXPECT_EQ(test::runCommand(cli + " fly x -o y.json --direction sideways", &log), 2);
    EXPECT_EQ(test::runCommand(cli + " fly x -o y.json --speed -3", &log), 2);
    EXPECT_EQ(test::runCommand(cli + " fly x -o y.json --speed 0.0001", &log), 2); // once a false "no progress" stop
    EXPECT_NE(log.find("--speed must be between 1 and 150"), std::string::npos) << log;
    EXPECT_EQ(test::runCommand(cli + " fly x -o y.json --fps 0", &log), 2);
    EXPECT_FALSE(std::filesystem::exists(tmp / "o.json"));
}

} // namespace

#include "vcnav/engine/phantom.hpp"
#include "vcnav/engine/preprocess.hpp"

namespace {

// The done-when: `vcnav-cli fly` on the colon phantom, both directions, every frame's eye
// at least two voxel widths from the wall by an independent distance transform (of the lumen
// that preprocessing segments, which the camera flew in, and of the phantom's true lumen), the
// flight reaching the far end, no sudden flips.
TEST(CliFly, ColonPhantomEndToEndBothWays) {
    test::TempDir tmp;
    ColonPhantomOptions po;
    po.scale = 0.5;
    const Phantom ph = makeColonPhantom(po);
    const PreprocessResult pre = preprocess(ph.volume, PreprocessOptions{});
    const Grid& g = ph.volume.grid();
    const double required = 2.0 * g.maxVoxelWidth();
    const FloatField edtSeg = test::wallEdt(pre.lumen);
    const FloatField edtTrue = test::wallEdt(ph.lumen);
    ASSERT_FALSE(pre.centerline.frames.empty());
    const glm::dvec3 first = pre.centerline.frames.front().pose.eye, last = pre.centerline.frames.back().pose.eye;
    for (const char* dir : {"antegrade", "retrograde"}) {
        const auto out = tmp / (std::string(dir) + ".json");
        std::string log;
        const std::string cmd = test::cliPath().string() + " fly phantom:colon:scale=0.5 -o " + out.string() +
                                " --direction " + dir + " --speed 40 --fps 12";
        ASSERT_EQ(test::runCommand(cmd, &log), 0) << log;
        EXPECT_NE(log.find("arrived"), std::string::npos) << log;
        const Path p = io::readPath(out);
        ASSERT_GT(p.frames.size(), 100u);
        const bool ante = std::string(dir) == "antegrade";
        // The far end: within a few voxel widths of the centerline's end (its tip lies in the
        // closing cap of the lumen, closer to the wall than the clearance allows).
        EXPECT_LT(glm::length(p.frames.back().pose.eye - (ante ? last : first)), 8.0 * g.maxVoxelWidth()) << log;
        double minSeg = 1e9, minTrue = 1e9, maxTurn = 0.0;
        for (std::size_t i = 0; i < p.frames.size(); ++i) {
            const glm::dvec3 e = p.frames[i].pose.eye;
            minSeg = std::min(minSeg, static_cast<double>(sampleTrilinear(edtSeg, g.worldToIndex(e))));
            minTrue = std::min(minTrue, static_cast<double>(sampleTrilinear(edtTrue, g.worldToIndex(e))));
            ASSERT_GE(test::exactWallDistanceBelow(pre.lumen, e, required + 1.0), required) << "frame " << i;
            if (i > 0)
                maxTurn = std::max(maxTurn, std::acos(std::clamp(glm::dot(glm::normalize(p.frames[i].pose.forward),
                                                                          glm::normalize(p.frames[i - 1].pose.forward)),
                                                                 -1.0, 1.0)));
        }
        std::printf("%s: %zu frames, min EDT clearance %.2f mm (segmented lumen), %.2f mm (true lumen), "
                    "required %.2f mm, largest turn between frames %.3f rad\n",
                    dir, p.frames.size(), minSeg, minTrue, required, maxTurn);
        EXPECT_GE(minSeg, required);
        EXPECT_GE(minTrue, required);
        EXPECT_LE(maxTurn, 6.0 / 12.0 + 1e-6);
    }
}

} // namespace
