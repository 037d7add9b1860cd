// `vcnav-cli bench --sweep`: time against error (issue 5). Each configuration (a mode with a
// step, an early-termination threshold and LEAP options) flies the same frames; its error is
// measured twice: against a fine PRC reference (a quarter of the smallest step, early
// termination at the largest threshold), which is the image quality a reader gets, and against
// PRC at the configuration's own settings, which isolates what the skipping scheme costs.
#include "cli/args.hpp"
#include "cli/bench.hpp"
#include "cli/svg_plot.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/atomic_file.hpp"

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <map>
#include <memory>
#include <sstream>

namespace vcnav::cli::bench {
namespace {

struct Config {
    std::string label; // short, for the plot
    std::vector<std::string> studies;
    RenderSettings s;
    std::unique_ptr<Renderer> renderer;
    Frame frame;
    std::vector<double> ms;
    FrameDiff vsRef, vsPrc;
    std::size_t prc = 0; // index of the PRC config with the same step and early termination
    std::uint64_t rays = 0, samples = 0, jumps = 0, fellBack = 0;
};

std::string key(const RenderSettings& s) {
    std::ostringstream k;
    k << toString(s.mode) << "|" << s.stepMm << "|" << s.earlyTermination;
    if (s.mode == RenderMode::LEAP) k << "|" << describeLeapOptions(s.leap);
    return k.str();
}

std::string num(double v) {
    char buf[32];
    std::snprintf(buf, sizeof buf, "%g", v);
    return buf;
}

std::string sci(double v) {
    if (v == 0.0) return "0";
    char buf[32];
    std::snprintf(buf, sizeof buf, "%.2e", v);
    return buf;
}

Json diffJson(const FrameDiff& d) {
    Json j = Json::object();
    j.set("wrong_pixel_fraction", d.wrongPixelFraction())
        .set("max_abs_diff", d.maxAbsDiff)
        .set("psnr_db", d.psnrDb())
        .set("missed_first_hits", d.missedFirstHits)
        .set("frames_with_missed_first_hits", d.framesWithMisses);
    return j;
}

} // namespace

namespace {
// The configurations of the study, PRC ones first (see runSweep), without renderers.
std::vector<Config> buildConfigs(const Job& job, const SweepOptions& options, std::map<std::string, std::size_t>& byKey) {
    std::vector<Config> configs;
    auto add = [&](RenderSettings s, const std::string& study, const std::string& label) {
        const std::string k = key(s);
        auto it = byKey.find(k);
        if (it == byKey.end()) {
            Config c;
            c.s = s;
            c.label = label;
            byKey.emplace(k, configs.size());
            configs.push_back(std::move(c));
            it = byKey.find(k);
        }
        Config& c = configs[it->second];
        if (!study.empty() && std::find(c.studies.begin(), c.studies.end(), study) == c.studies.end())
            c.studies.push_back(study);
        return it->second;
    };
    const RenderSettings base = job.base;
    auto with = [&](RenderMode m, double step, double et, const LeapOptions& lo) {
        RenderSettings s = base;
        s.mode = m;
        s.stepMm = step;
        s.earlyTermination = et;
        s.leap = lo;
        return s;
    };
    // PRC configurations first: every other configuration compares against the PRC frame of
    // its own settings rendered just before it.
    for (double st : options.steps) add(with(RenderMode::PRC, st, base.earlyTermination, base.leap), "step", num(st) + "mm");
    for (double et : options.terminations) add(with(RenderMode::PRC, base.stepMm, et, base.leap), "early_termination", "et" + num(et));
    add(with(RenderMode::PRC, base.stepMm, base.earlyTermination, base.leap), "", "base");
    for (double st : options.steps) {
        add(with(RenderMode::DFB, st, base.earlyTermination, base.leap), "step", num(st) + "mm");
        add(with(RenderMode::LEAP, st, base.earlyTermination, base.leap), "step", num(st) + "mm");
    }
    for (double et : options.terminations)
        add(with(RenderMode::LEAP, base.stepMm, et, base.leap), "early_termination", "et" + num(et));
    {
        const LeapOptions d = base.leap;
        add(with(RenderMode::LEAP, base.stepMm, base.earlyTermination, d), "leap_options", "default");
        struct Toggle {
            const char* name;
            bool LeapOptions::*field;
        };
        const Toggle toggles[] = {{"paper-depth", &LeapOptions::paperDepth},
                                  {"epsilon", &LeapOptions::useEpsilon},
                                  {"hole-check", &LeapOptions::holeCheck},
                                  {"new-objects", &LeapOptions::newObjectDetection},
                                  {"hole-borders", &LeapOptions::holeBorders},
                                  {"passages", &LeapOptions::recordPassages},
                                  {"square", &LeapOptions::square},
                                  {"tight", &LeapOptions::tightFootprint},
                                  {"exact-depth", &LeapOptions::exactCellDepth},
                                  {"sub-depth", &LeapOptions::subCellDepth},
                                  {"mesh", &LeapOptions::hitMesh}};
        for (const auto& t : toggles) {
            LeapOptions o = d;
            o.*t.field = !(d.*t.field);
            std::string label = std::string(t.name) + (o.*t.field ? "=1" : "=0");
            // square vs circle is a choice within the paper's footprint only.
            if (t.field == &LeapOptions::square && o.tightFootprint) {
                o.tightFootprint = false;
                label += ",tight=0";
            }
            add(with(RenderMode::LEAP, base.stepMm, base.earlyTermination, o), "leap_options", label);
        }
        {   // The conservative depth's margin widened to a voxel (LeapOptions::marginVoxels).
            LeapOptions o = d;
            o.marginVoxels = d.marginVoxels >= 1.0 ? 0.0 : 1.0;
            add(with(RenderMode::LEAP, base.stepMm, base.earlyTermination, o), "leap_options",
                o.marginVoxels > 0.0 ? "margin-voxels=1" : "margin-voxels=0");
        }
        LeapOptions cons = d;
        cons.marginVoxels = std::max(1.0, d.marginVoxels);
        cons.paperDepth = false;
        cons.useEpsilon = false;
        cons.holeCheck = true;
        cons.newObjectDetection = true;
        cons.square = true;
        cons.tightFootprint = false; // the paper's square covers a superset of the tight box
        add(with(RenderMode::LEAP, base.stepMm, base.earlyTermination, cons), "leap_options", "conservative");
    }
    return configs;
}
} // namespace

void checkSweepFits(const Job& job, const SweepOptions& options) {
    std::map<std::string, std::size_t> byKey;
    const std::size_t n = buildConfigs(job, options, byKey).size();
    // Every configuration keeps its frame (RGBA, depth, cells: 16 bytes a pixel) and a renderer
    // with buffers of about the same size; refuse what this machine cannot hold.
    const double pixels = static_cast<double>(job.width) * static_cast<double>(job.height);
    const double need = static_cast<double>(n + 1) * pixels * 16.0 * 3.0;
    const double have = static_cast<double>(physicalMemoryBytes());
    if (have > 0.0 && need > 0.5 * have)
        throw InputError("--sweep at " + std::to_string(job.width) + "x" + std::to_string(job.height) + " needs about " +
                         std::to_string(static_cast<long long>(need / 1e9 + 1)) +
                         " GB for its " + std::to_string(n) + " configurations; use a smaller --size");
}

Json runSweep(const Job& job, const SweepOptions& options, const Json& context) {
    checkSweepFits(job, options);
    std::map<std::string, std::size_t> byKey;
    std::vector<Config> configs = buildConfigs(job, options, byKey);
    const RenderSettings base = job.base;
    for (auto& c : configs) {
        RenderSettings p = c.s;
        p.mode = RenderMode::PRC;
        p.leap = base.leap;
        const auto it = byKey.find(key(p));
        c.prc = it->second; // every (step, ET) pair above has its PRC configuration
        c.renderer = std::make_unique<Renderer>(*job.scene);
    }

    double smallest = base.stepMm;
    for (double st : options.steps) smallest = std::min(smallest, st);
    double largestEt = base.earlyTermination;
    for (double et : options.terminations) largestEt = std::max(largestEt, et);
    RenderSettings refSettings = base;
    refSettings.mode = RenderMode::PRC;
    refSettings.stepMm = options.referenceStep > 0.0 ? options.referenceStep : smallest / 4.0;
    refSettings.earlyTermination = largestEt;
    Renderer refRenderer(*job.scene);
    Frame ref;

    const double load0 = loadAverage1m();
    std::printf("sweep: %zu configurations, reference PRC step %g mm, early termination %g; %zu frames\n",
                configs.size(), refSettings.stepMm, refSettings.earlyTermination, job.endFrame - job.firstFrame);
    std::fflush(stdout);
    for (auto& c : configs) { // warm-up, then a clean history
        c.renderer->render(viewOf(job, job.firstFrame), c.s, c.frame);
        c.renderer->resetHistory();
    }
    for (std::size_t f = job.firstFrame; f < job.endFrame; ++f) {
        const ViewParams view = viewOf(job, f);
        refRenderer.render(view, refSettings, ref);
        for (auto& c : configs) {
            c.renderer->render(view, c.s, c.frame);
            c.ms.push_back(c.frame.stats.renderMs);
            c.rays += c.frame.stats.rays;
            c.samples += c.frame.stats.samples;
            c.jumps += c.frame.stats.jumps;
            c.fellBack += c.frame.stats.leapFellBack ? 1 : 0;
            // Missed first hits are judged on the configuration's own step.
            c.vsRef.add(compareFrame(ref.rgba, ref.depth, c.frame.rgba, c.frame.depth, c.s.stepMm));
            const Config& p = configs[c.prc];
            c.vsPrc.add(compareFrame(p.frame.rgba, p.frame.depth, c.frame.rgba, c.frame.depth, c.s.stepMm));
        }
    }
    const double load1 = loadAverage1m();

    // ---- table
    std::ostringstream table;
    char line[512];
    std::snprintf(line, sizeof line, "%-4s %-6s %6s %5s %-14s %9s %8s %9s | %10s %7s %7s | %10s %7s %7s  %s\n", "#",
                  "mode", "step", "ET", "label", "median_ms", "p95_ms", "samp/ray", "wrong_ref", "psnr_ref",
                  "miss_ref", "wrong_prc", "psnr_prc", "miss_prc", "studies");
    table << line;
    Json list = Json::array();
    for (std::size_t i = 0; i < configs.size(); ++i) {
        const Config& c = configs[i];
        const TimingSummary t = summarizeTimes(c.ms);
        const double rays = c.rays ? static_cast<double>(c.rays) : 1.0;
        std::string studies;
        for (const auto& s : c.studies) studies += (studies.empty() ? "" : ",") + s;
        const auto pr = c.vsRef.psnrDb(), pp = c.vsPrc.psnrDb();
        std::snprintf(line, sizeof line, "%-4zu %-6s %6g %5g %-14s %9.2f %8.2f %9.1f | %10s %7s %7llu | %10s %7s %7llu  %s\n",
                      i, toString(c.s.mode), c.s.stepMm, c.s.earlyTermination, c.label.c_str(), t.median, t.p95,
                      static_cast<double>(c.samples) / rays, sci(c.vsRef.wrongPixelFraction()).c_str(),
                      pr ? num(std::round(*pr * 10) / 10).c_str() : "inf",
                      static_cast<unsigned long long>(c.vsRef.missedFirstHits),
                      sci(c.vsPrc.wrongPixelFraction()).c_str(), pp ? num(std::round(*pp * 10) / 10).c_str() : "inf",
                      static_cast<unsigned long long>(c.vsPrc.missedFirstHits), studies.c_str());
        table << line;
        Json j = Json::object();
        j.set("id", static_cast<std::uint64_t>(i))
            .set("mode", toString(c.s.mode))
            .set("label", c.label)
            .set("studies", c.studies)
            .set("step_mm", c.s.stepMm)
            .set("early_termination", c.s.earlyTermination);
        if (c.s.mode == RenderMode::LEAP) j.set("leap", leapOptionsJson(c.s.leap));
        j.set("median_ms", t.median).set("p95_ms", t.p95).set("mean_ms", t.mean);
        j.set("samples_per_ray", static_cast<double>(c.samples) / rays);
        j.set("jumps_per_ray", static_cast<double>(c.jumps) / rays);
        if (c.s.mode == RenderMode::LEAP) j.set("fallback_frames", c.fellBack);
        j.set("vs_reference", diffJson(c.vsRef));
        j.set("vs_prc_same_settings", diffJson(c.vsPrc));
        j.set("frame_ms", c.ms);
        list.push(j);
    }
    std::snprintf(line, sizeof line,
                  "reference: PRC, step %g mm, early termination %g. *_ref: against it; *_prc: against PRC at the "
                  "same step and ET. miss = missed first hits (pixels, all frames). load average %.2f -> %.2f\n",
                  refSettings.stepMm, refSettings.earlyTermination, load0, load1);
    table << line;
    std::fputs(table.str().c_str(), stdout);

    Json out = Json::object();
    out.set("format", "vcnav-sweep").set("version", 1).set("context", context);
    out.set("reference", Json::object()
                             .set("mode", "prc")
                             .set("step_mm", refSettings.stepMm)
                             .set("early_termination", refSettings.earlyTermination));
    out.set("load_average_1m", Json::object().set("start", load0).set("end", load1));
    out.set("configs", list);

    // ---- plot: median time against error, one point per configuration and study.
    std::vector<PlotSeries> series = {
        {"PRC, step sweep", "#1f77b4", "circle"},          {"DFB, step sweep", "#ff7f0e", "circle"},
        {"LEAP, step sweep", "#2ca02c", "circle"},         {"PRC, early-termination sweep", "#1f77b4", "square"},
        {"LEAP, early-termination sweep", "#2ca02c", "square"}, {"LEAP, approximations on/off", "#d62728", "diamond"},
    };
    auto seriesOf = [](RenderMode m, const std::string& study) -> int {
        if (study == "step") return m == RenderMode::PRC ? 0 : m == RenderMode::DFB ? 1 : 2;
        if (study == "early_termination") return m == RenderMode::PRC ? 3 : 4;
        return 5;
    };
    PlotPanel wrongRef{"Error against the fine reference", "wrong-pixel fraction (log)", "median ms per frame",
                       true, "0", true, {}};
    PlotPanel psnrRef{"PSNR against the fine reference", "PSNR (dB)", "median ms per frame", false, "identical",
                      false, {}};
    PlotPanel wrongPrc{"Skipping error: against PRC, same settings", "wrong-pixel fraction (log)",
                       "median ms per frame", true, "0", true, {}};
    for (const auto& c : configs) {
        const double y = summarizeTimes(c.ms).median;
        const bool missed = c.vsPrc.missedFirstHits > 0;
        for (const auto& study : c.studies) {
            const int s = seriesOf(c.s.mode, study);
            wrongRef.points.push_back({c.vsRef.wrongPixels ? std::optional<double>(c.vsRef.wrongPixelFraction())
                                                           : std::nullopt,
                                       y, s, c.label, missed});
            psnrRef.points.push_back({c.vsRef.psnrDb(), y, s, c.label, missed});
            if (c.s.mode != RenderMode::PRC)
                wrongPrc.points.push_back({c.vsPrc.wrongPixels ? std::optional<double>(c.vsPrc.wrongPixelFraction())
                                                               : std::nullopt,
                                           y, s, c.label, missed});
        }
    }
    std::ostringstream foot1, foot2;
    foot1 << "Reference: PRC at step " << refSettings.stepMm << " mm, early termination "
          << refSettings.earlyTermination << "; base step " << base.stepMm << " mm, ET " << base.earlyTermination
          << "; " << job.width << "x" << job.height << ", " << (job.endFrame - job.firstFrame) << " frames, threads "
          << base.threads << ", load average " << load0 << " -> " << load1 << ".";
    foot2 << "Red ring: the configuration missed first hits against PRC at its own settings (counts in "
             "the table/JSON). Wrong pixel: an RGB channel off by more than 1/255.";
    const std::string svg = renderScatterSvg("vcnav: time per frame against error", series,
                                             {wrongRef, psnrRef, wrongPrc}, {foot1.str(), foot2.str()});
    io::writeFileAtomic(options.outText, table.str());
    io::writeFileAtomic(options.outJson, out.dump());
    io::writeFileAtomic(options.outSvg, svg);
    return out;
}

} // namespace vcnav::cli::bench
