#include "vcnav/engine/errors.hpp"
#include "vcnav/engine/frame_metrics.hpp"

#include <cmath>
#include <gtest/gtest.h>

using namespace vcnav;

namespace {
std::vector<std::uint8_t> grey(std::size_t pixels, std::uint8_t v) {
    std::vector<std::uint8_t> img(pixels * 4, v);
    for (std::size_t p = 0; p < pixels; ++p) img[p * 4 + 3] = 255;
    return img;
}
} // namespace

TEST(FrameMetrics, IdenticalImagesHaveNoError) {
    const auto a = grey(64, 100);
    const FrameDiff d = compareImages(a, a);
    EXPECT_EQ(d.pixels, 64u);
    EXPECT_EQ(d.wrongPixels, 0u);
    EXPECT_EQ(d.maxAbsDiff, 0);
    EXPECT_EQ(d.wrongPixelFraction(), 0.0);
    EXPECT_EQ(d.mse(), 0.0);
    EXPECT_FALSE(d.psnrDb().has_value()); // infinite
}

TEST(FrameMetrics, OneLevelIsToleratedTwoIsWrong) {
    const auto a = grey(10, 100);
    auto b = a;
    b[0 * 4 + 0] = 101; // pixel 0, red +1: within 1/255
    b[3 * 4 + 2] = 98;  // pixel 3, blue -2: wrong
    b[5 * 4 + 3] = 0;   // pixel 5, alpha only: not compared
    const FrameDiff d = compareImages(a, b);
    EXPECT_EQ(d.wrongPixels, 1u);
    EXPECT_DOUBLE_EQ(d.wrongPixelFraction(), 0.1);
    EXPECT_EQ(d.maxAbsDiff, 2);
    // MSE over 30 channels: (1 + 4) / 30.
    EXPECT_DOUBLE_EQ(d.mse(), 5.0 / 30.0);
    ASSERT_TRUE(d.psnrDb().has_value());
    EXPECT_NEAR(*d.psnrDb(), 10.0 * std::log10(255.0 * 255.0 * 30.0 / 5.0), 1e-9);
}

TEST(FrameMetrics, PsnrOfAUniformOffset) {
    const auto a = grey(16, 50);
    const auto b = grey(16, 60); // every channel off by 10: MSE 100, PSNR = 20 log10(25.5)
    const FrameDiff d = compareImages(a, b);
    EXPECT_EQ(d.wrongPixels, 16u);
    EXPECT_EQ(d.maxAbsDiff, 10);
    EXPECT_NEAR(*d.psnrDb(), 20.0 * std::log10(25.5), 1e-9);
}

TEST(FrameMetrics, AccumulationPoolsPixels) {
    const auto a = grey(10, 100);
    auto b = a;
    b[0] = 110;
    FrameDiff total;
    total.add(compareImages(a, a));
    total.add(compareImages(a, b));
    EXPECT_EQ(total.frames, 2u);
    EXPECT_EQ(total.pixels, 20u);
    EXPECT_DOUBLE_EQ(total.wrongPixelFraction(), 1.0 / 20.0);
    EXPECT_DOUBLE_EQ(total.mse(), 100.0 / 60.0);
    EXPECT_EQ(total.maxAbsDiff, 10);
}

TEST(FrameMetrics, SizeMismatchIsAnError) {
    EXPECT_THROW((void)compareImages(grey(4, 0), grey(5, 0)), InputError);
    EXPECT_THROW((void)countMissedFirstHits({1.0f}, {1.0f, 2.0f}, 0.5), InputError);
}

TEST(FrameMetrics, MissedFirstHits) {
    const double step = 0.5;
    // reference:           hit 10, hit 10,  hit 10, hit 10,  none,  none, hit 10
    const std::vector<float> ref{10.0f, 10.0f, 10.0f, 10.0f, -1.0f, -1.0f, 10.0f};
    // test:                same,   +1 step, +2 st., none,    none,  hit,  earlier
    const std::vector<float> test{10.0f, 10.5f, 11.0f, -1.0f, -1.0f, 3.0f, 9.0f};
    EXPECT_EQ(countMissedFirstHits(ref, test, step), 2u); // +2 steps and the lost hit
    EXPECT_EQ(countMissedFirstHits(ref, ref, step), 0u);
    // Float rounding of a far t does not turn the next sample into a miss.
    const float t0 = 487.3f;
    const float t1 = static_cast<float>(double(t0) + 0.25);
    EXPECT_EQ(countMissedFirstHits({t0}, {t1}, 0.25), 0u);
    EXPECT_EQ(countMissedFirstHits({t0}, {static_cast<float>(double(t0) + 0.26)}, 0.25), 1u);
}

TEST(FrameMetrics, CompareFrameCountsFramesWithMisses) {
    const auto img = grey(2, 7);
    const FrameDiff ok = compareFrame(img, {1.0f, -1.0f}, img, {1.0f, -1.0f}, 0.5);
    EXPECT_EQ(ok.missedFirstHits, 0u);
    EXPECT_EQ(ok.framesWithMisses, 0u);
    const FrameDiff bad = compareFrame(img, {1.0f, 2.0f}, img, {1.0f, -1.0f}, 0.5);
    EXPECT_EQ(bad.missedFirstHits, 1u);
    EXPECT_EQ(bad.framesWithMisses, 1u);
}

TEST(FrameMetrics, TimingSummary) {
    EXPECT_EQ(summarizeTimes({}).count, 0u);
    const TimingSummary odd = summarizeTimes({5.0, 1.0, 3.0});
    EXPECT_DOUBLE_EQ(odd.median, 3.0);
    EXPECT_DOUBLE_EQ(odd.mean, 3.0);
    EXPECT_DOUBLE_EQ(odd.p95, 5.0);
    EXPECT_DOUBLE_EQ(odd.min, 1.0);
    const TimingSummary even = summarizeTimes({4.0, 1.0, 2.0, 3.0});
    EXPECT_DOUBLE_EQ(even.median, 2.5);
    std::vector<double> hundred;
    for (int i = 100; i >= 1; --i) hundred.push_back(i);
    const TimingSummary h = summarizeTimes(hundred);
    EXPECT_DOUBLE_EQ(h.p95, 95.0);
    EXPECT_DOUBLE_EQ(h.median, 50.5);
    EXPECT_DOUBLE_EQ(h.max, 100.0);
    EXPECT_DOUBLE_EQ(summarizeTimes({7.0}).p95, 7.0);
}

TEST(FrameMetrics, Saving) {
    EXPECT_DOUBLE_EQ(*leapSaving(100.0, 100.0, 20.0), 0.0); // no better than PRC
    EXPECT_DOUBLE_EQ(*leapSaving(100.0, 20.0, 20.0), 1.0);  // as good as the oracle
    EXPECT_DOUBLE_EQ(*leapSaving(100.0, 40.0, 20.0), 0.75);
    EXPECT_FALSE(leapSaving(20.0, 10.0, 20.0).has_value());
    EXPECT_FALSE(leapSaving(10.0, 10.0, 20.0).has_value());
}

TEST(FrameMetrics, PairedRatio) {
    // Mode a takes 1.5 times as long as mode b in every frame, but the machine slowed down
    // during a's fourth frame (twice as slow); the ratio of the two medians sees the drift, each
    // frame's ratio does not, apart from that one frame.
    const std::vector<double> a{30.0, 30.0, 30.0, 30.0, 15.0, 15.0, 15.0};
    const std::vector<double> b{20.0, 20.0, 20.0, 10.0, 10.0, 10.0, 10.0};
    EXPECT_DOUBLE_EQ(summarizeTimes(a).median / summarizeTimes(b).median, 3.0);
    EXPECT_DOUBLE_EQ(*pairedRatio(a, b), 1.5);
    EXPECT_DOUBLE_EQ(*pairedRatio({1.0, 2.0, 9.0}, {1.0, 1.0, 1.0}), 2.0); // the median of 1, 2, 9
    // Frames without a usable time are left out; nothing left, or lists of unequal length: no ratio.
    EXPECT_DOUBLE_EQ(*pairedRatio({4.0, 0.0, std::nan(""), 6.0}, {2.0, 5.0, 1.0, 0.0}), 2.0);
    EXPECT_FALSE(pairedRatio({}, {}).has_value());
    EXPECT_FALSE(pairedRatio({1.0}, {0.0}).has_value());
    EXPECT_FALSE(pairedRatio({1.0, 2.0}, {1.0}).has_value());
}
