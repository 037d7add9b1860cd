// The recovery copy of a recording (app/gui: rewritten once a second while recording) at a
// recording's length in minutes (30 frames per second): the GUI thread's cost per copy, the
// whole path formatted by serializePath against PathText (the second's 30 new frames formatted,
// the text copied). The file write itself runs off the GUI thread and is not timed. And the
// reverse: a path file of that length parsed (parsePath; what opening it for playback costs),
// and by parsePath's checked route alone.
//
//   bench_recovery_copy [--benchmark_filter=...]
#include "vcnav/io/json_files.hpp"

#include <benchmark/benchmark.h>

using namespace vcnav;

namespace {

Path recording(std::int64_t frames) {
    Path p;
    for (std::int64_t i = 0; i < frames; ++i) {
        const double t = static_cast<double>(i) / 30.0;
        p.frames.push_back({t, {{10.0 + 0.37 * t, 20.123456789 - 0.01 * t, 30.5}, {0.0, 0.6, 0.8}, {0.0, 0.8, -0.6}}});
    }
    return p;
}

void BM_SerializeWhole(benchmark::State& state) {
    const Path p = recording(state.range(0) * 60 * 30);
    for (auto _ : state) {
        std::string text = io::serializePath(p);
        benchmark::DoNotOptimize(text.data());
    }
}

void BM_PathTextSecond(benchmark::State& state) {
    Path p = recording(state.range(0) * 60 * 30);
    io::PathText text;
    text.update(p);
    for (auto _ : state) {
        // One second more of the recording, then the copy as the GUI makes it.
        state.PauseTiming();
        const std::size_t n = p.frames.size();
        for (int i = 0; i < 30; ++i) p.frames.push_back({static_cast<double>(n + static_cast<std::size_t>(i)) / 30.0, p.frames.back().pose});
        state.ResumeTiming();
        text.update(p);
        std::string copy = text.text(p, 90.0);
        benchmark::DoNotOptimize(copy.data());
    }
}

template <Path (*parse)(std::string_view)>
void parseWhole(benchmark::State& state) {
    const std::string text = io::serializePath(recording(state.range(0) * 60 * 30));
    for (auto _ : state) {
        Path p = parse(text);
        benchmark::DoNotOptimize(p.frames.data());
    }
    state.SetBytesProcessed(static_cast<std::int64_t>(state.iterations()) * static_cast<std::int64_t>(text.size()));
}
// parsePath (its fast route takes these files) and its checked route alone (nlohmann's tree),
// which every path file took before the fast route.
void BM_ParseWhole(benchmark::State& state) { parseWhole<io::parsePath>(state); }
void BM_ParseCheckedRoute(benchmark::State& state) { parseWhole<io::detail::parsePathChecked>(state); }

} // namespace

BENCHMARK(BM_ParseWhole)->Arg(1)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_ParseCheckedRoute)->Arg(1)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_SerializeWhole)->Arg(1)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond);
BENCHMARK(BM_PathTextSecond)->Arg(1)->Arg(10)->Arg(60)->Unit(benchmark::kMillisecond);
BENCHMARK_MAIN();
