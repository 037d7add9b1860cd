#pragma once
// How far a rendered frame is from a reference frame (DESIGN.md sec. 6: the error figures of
// `vcnav-cli bench`), and the timing summaries of a benchmark. Kept in the engine so that the
// renderer's own tests and the CLI measure error by one definition.
//
// Units: colour differences are in 8-bit levels (0..255) of the R, G and B channels (alpha is
// not compared); depths and steps in mm.
#include <cstdint>
#include <optional>
#include <vector>

namespace vcnav {

struct FrameDiff {
    std::uint64_t pixels = 0;
    std::uint64_t wrongPixels = 0;     // some RGB channel differs by more than 1 level (> 1/255)
    int maxAbsDiff = 0;                // largest RGB channel difference, in levels
    double sumSquaredError = 0.0;      // over RGB channels, levels^2
    std::uint64_t missedFirstHits = 0; // see countMissedFirstHits
    std::uint64_t frames = 0;          // frames accumulated
    std::uint64_t framesWithMisses = 0;

    // Accumulates another frame's (or run's) figures: fractions and PSNR then cover all pixels.
    void add(const FrameDiff& other);
    [[nodiscard]] double wrongPixelFraction() const;
    // Mean squared error over all RGB channels of all pixels.
    [[nodiscard]] double mse() const;
    // 10 log10(255^2 / MSE); nullopt when the images are identical (infinite PSNR).
    [[nodiscard]] std::optional<double> psnrDb() const;
};

// Colour error of an RGBA8 image against a reference of the same size (row-major, 4 bytes per
// pixel). Throws InputError when the sizes differ.
[[nodiscard]] FrameDiff compareImages(const std::vector<std::uint8_t>& reference,
                                      const std::vector<std::uint8_t>& test);

// Pixels whose first hit the test frame missed: the reference hit something (depth >= 0) and
// the test did not (depth < 0), or the test's first hit lies more than one step beyond the
// reference's. "More than one step" has a tolerance of 1e-3 mm for float rounding of depths, so
// a first hit on the next sample (exactly one step later) is not a miss. Throws InputError
// when the sizes differ.
[[nodiscard]] std::uint64_t countMissedFirstHits(const std::vector<float>& referenceDepth,
                                                 const std::vector<float>& testDepth,
                                                 double stepMm);

// Both of the above for one frame (frames = 1).
[[nodiscard]] FrameDiff compareFrame(const std::vector<std::uint8_t>& referenceRgba,
                                     const std::vector<float>& referenceDepth,
                                     const std::vector<std::uint8_t>& testRgba,
                                     const std::vector<float>& testDepth, double stepMm);

struct TimingSummary {
    std::size_t count = 0;
    double median = 0.0;
    double p95 = 0.0; // nearest-rank 95th percentile
    double mean = 0.0;
    double min = 0.0;
    double max = 0.0;
};
// Zeros for an empty list.
[[nodiscard]] TimingSummary summarizeTimes(std::vector<double> values);

// saving = (PRC - mode) / (PRC - ORACLE) (DESIGN.md sec. 4): the share of PRC's empty-space
// cost that a mode removes. nullopt when PRC is not slower than ORACLE (no cost to remove).
[[nodiscard]] std::optional<double> leapSaving(double prcMs, double modeMs, double oracleMs);

// The paired ratio of two modes' per-frame times: the median over frames i of a[i] / b[i]
// (frames where either time is not positive and finite are left out; nullopt when none is
// left or the lists differ in length). bench's modes take turns on every frame, so the two
// times of one frame were measured seconds apart at most: their ratio cancels a drift of the
// machine's speed that the ratio of the two medians (each over the whole run) does not.
[[nodiscard]] std::optional<double> pairedRatio(const std::vector<double>& a, const std::vector<double>& b);

} // namespace vcnav
