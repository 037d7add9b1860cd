#pragma once
// `vcnav-cli bench` internals shared by cmd_bench.cpp (the per-mode benchmark) and
// bench_sweep.cpp (the speed-versus-error study).
#include "cli/json_out.hpp"
#include "vcnav/engine/frame_metrics.hpp"
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/renderer.hpp"

#include <filesystem>
#include <string>
#include <vector>

namespace vcnav::cli::bench {

struct Job {
    const Scene* scene = nullptr;
    const Path* path = nullptr;
    std::size_t firstFrame = 0, endFrame = 0; // [first, end)
    int width = 256, height = 256;
    double fovDeg = 90.0;
    RenderSettings base; // step, early termination, threads, LEAP options of the run
};

[[nodiscard]] inline ViewParams viewOf(const Job& job, std::size_t frame) {
    ViewParams v;
    v.pose = job.path->frames[frame].pose;
    v.fovDeg = job.fovDeg;
    v.width = job.width;
    v.height = job.height;
    return v;
}

// The 1-minute load average (/proc/loadavg), negative if unknown: every timing is reported
// with it, since the machine may be shared.
[[nodiscard]] double loadAverage1m();

[[nodiscard]] Json leapOptionsJson(const LeapOptions& o);
// "paper-depth=0,epsilon=1,eps-voxels=1,hole-check=0,new-objects=1,square=1" style.
[[nodiscard]] LeapOptions parseLeapOptions(const std::string& text, LeapOptions base);
[[nodiscard]] std::string describeLeapOptions(const LeapOptions& o);

struct SweepOptions {
    std::vector<double> steps{0.25, 0.5, 1.0, 1.5, 2.0};
    std::vector<double> terminations{0.90, 0.95, 0.98, 0.99, 1.0};
    double referenceStep = 0.0; // 0: a quarter of the smallest step swept (and of the base step)
    std::filesystem::path outJson, outSvg, outText;
};

// A jerky flight from a smooth one: frame f's view turned about its up vector by -swing/2 (even
// f) or +swing/2 (odd f), so consecutive frames differ by a turn of swingDeg; eyes unchanged.
void jerkPath(Path& path, double swingDeg);

// InputError when the study's buffers at this image size would not fit in memory.
void checkSweepFits(const Job& job, const SweepOptions& options);
// Runs the speed-versus-error study and writes its three files. Returns the JSON written.
Json runSweep(const Job& job, const SweepOptions& options, const Json& context);

} // namespace vcnav::cli::bench
