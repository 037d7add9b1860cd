#include "vcnav/engine/frame_metrics.hpp"

#include "vcnav/engine/errors.hpp"

#include <algorithm>
#include <cmath>
#include <cstdlib>
#include <numeric>
#include <string>

namespace vcnav {

void FrameDiff::add(const FrameDiff& other) {
    pixels += other.pixels;
    wrongPixels += other.wrongPixels;
    maxAbsDiff = std::max(maxAbsDiff, other.maxAbsDiff);
    sumSquaredError += other.sumSquaredError;
    missedFirstHits += other.missedFirstHits;
    frames += other.frames;
    framesWithMisses += other.framesWithMisses;
}

double FrameDiff::wrongPixelFraction() const {
    return pixels == 0 ? 0.0 : static_cast<double>(wrongPixels) / static_cast<double>(pixels);
}

double FrameDiff::mse() const {
    return pixels == 0 ? 0.0 : sumSquaredError / (3.0 * static_cast<double>(pixels));
}

std::optional<double> FrameDiff::psnrDb() const {
    const double e = mse();
    if (e <= 0.0) return std::nullopt;
    return 10.0 * std::log10(255.0 * 255.0 / e);
}

FrameDiff compareImages(const std::vector<std::uint8_t>& reference, const std::vector<std::uint8_t>& test) {
    if (reference.size() != test.size() || reference.size() % 4 != 0)
        throw InputError("compareImages: images of different sizes (" + std::to_string(reference.size()) +
                         " and " + std::to_string(test.size()) + " bytes)");
    FrameDiff d;
    d.frames = 1;
    d.pixels = reference.size() / 4;
    for (std::size_t p = 0; p < reference.size(); p += 4) {
        int worst = 0;
        for (std::size_t c = 0; c < 3; ++c) {
            const int diff = std::abs(int(reference[p + c]) - int(test[p + c]));
            worst = std::max(worst, diff);
            d.sumSquaredError += double(diff) * double(diff);
        }
        if (worst > 1) ++d.wrongPixels;
        d.maxAbsDiff = std::max(d.maxAbsDiff, worst);
    }
    return d;
}

std::uint64_t countMissedFirstHits(const std::vector<float>& referenceDepth, const std::vector<float>& testDepth,
                                   double stepMm) {
    if (referenceDepth.size() != testDepth.size())
        throw InputError("countMissedFirstHits: depth maps of different sizes");
    // Depths are float32 t values of samples on the t_k grid (DESIGN.md sec. 3); the same sample
    // in two modes has the same t bit for bit, the next one is exactly one step later up to the
    // float rounding of t (about 1e-5 mm at t = 500 mm), hence the 1e-3 mm tolerance.
    const double limit = stepMm + 1e-3;
    std::uint64_t missed = 0;
    for (std::size_t i = 0; i < referenceDepth.size(); ++i) {
        const float r = referenceDepth[i], t = testDepth[i];
        if (!(r >= 0.0f)) continue; // the reference hit nothing: nothing to miss
        if (!(t >= 0.0f) || double(t) - double(r) > limit) ++missed;
    }
    return missed;
}

FrameDiff compareFrame(const std::vector<std::uint8_t>& referenceRgba, const std::vector<float>& referenceDepth,
                       const std::vector<std::uint8_t>& testRgba, const std::vector<float>& testDepth,
                       double stepMm) {
    FrameDiff d = compareImages(referenceRgba, testRgba);
    d.missedFirstHits = countMissedFirstHits(referenceDepth, testDepth, stepMm);
    d.framesWithMisses = d.missedFirstHits > 0 ? 1 : 0;
    return d;
}

TimingSummary summarizeTimes(std::vector<double> values) {
    TimingSummary s;
    s.count = values.size();
    if (values.empty()) return s;
    std::sort(values.begin(), values.end());
    const std::size_t n = values.size();
    s.median = n % 2 == 1 ? values[n / 2] : 0.5 * (values[n / 2 - 1] + values[n / 2]);
    // Nearest rank: the smallest value with at least 95 % of the values at or below it.
    const auto rank = static_cast<std::size_t>(std::ceil(0.95 * static_cast<double>(n)));
    s.p95 = values[std::clamp<std::size_t>(rank, 1, n) - 1];
    s.mean = std::accumulate(values.begin(), values.end(), 0.0) / static_cast<double>(n);
    s.min = values.front();
    s.max = values.back();
    return s;
}

std::optional<double> leapSaving(double prcMs, double modeMs, double oracleMs) {
    const double room = prcMs - oracleMs;
    if (!(room > 0.0)) return std::nullopt;
    return (prcMs - modeMs) / room;
}

std::optional<double> pairedRatio(const std::vector<double>& a, const std::vector<double>& b) {
    if (a.size() != b.size()) return std::nullopt;
    std::vector<double> r;
    r.reserve(a.size());
    for (std::size_t i = 0; i < a.size(); ++i)
        if (a[i] > 0.0 && b[i] > 0.0 && std::isfinite(a[i]) && std::isfinite(b[i])) r.push_back(a[i] / b[i]);
    if (r.empty()) return std::nullopt;
    return summarizeTimes(std::move(r)).median;
}

} // namespace vcnav
