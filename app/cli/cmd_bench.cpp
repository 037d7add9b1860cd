// vcnav-cli bench (DESIGN.md sec. 6): every frame of a path in every mode, timed, with the
// error of each mode against PRC of the same frame; and with --sweep the speed-versus-error
// study. The renderer is the engine's, the same code path as `render` and the GUI.
#include "cli/args.hpp"
#include "cli/bench.hpp"
#include "cli/commands.hpp"
#include "cli/volume_source.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/json_files.hpp"
#include "vcnav/io/volume_io.hpp"

#ifdef VCNAV_HAVE_VTKBENCH
#include "vtkbench/vtk_peer.hpp"
#endif

#include <algorithm>
#include <chrono>
#include <cmath>
#include <cstdio>
#include <ctime>
#include <fstream>
#include <map>
#include <memory>
#include <optional>
#include <sstream>
#include <thread>

namespace vcnav::cli {
namespace bench {

double loadAverage1m() {
    std::ifstream f("/proc/loadavg");
    double v = -1.0;
    if (!(f >> v)) return -1.0;
    return v;
}

Json leapOptionsJson(const LeapOptions& o) {
    Json j = Json::object();
    j.set("paper_depth", o.paperDepth)
        .set("use_epsilon", o.useEpsilon)
        .set("epsilon_voxels", o.epsilonVoxels)
        .set("hole_check", o.holeCheck)
        .set("new_object_detection", o.newObjectDetection)
        .set("hole_borders", o.holeBorders)
        .set("record_passages", o.recordPassages)
        .set("margin_voxels", o.marginVoxels)
        .set("square", o.square)
        .set("tight_footprint", o.tightFootprint)
        .set("exact_cell_depth", o.exactCellDepth)
        .set("sub_cell_depth", o.subCellDepth)
        .set("sub_cells_max", o.subCellsMax)
        .set("hit_mesh", o.hitMesh)
        .set("mesh_margin_voxels", o.meshMarginVoxels)
        .set("mesh_margin_px", o.meshMarginPx)
        .set("footprint_margin_px", o.footprintMarginPx)
        .set("fallback_angle_deg", o.fallbackAngleDeg)
        .set("fallback_translation_mm", o.fallbackTranslationMm)
        .set("fallback_clearance", o.fallbackClearance)
        .set("fallback_pixel_deg", o.fallbackPixelDeg);
    return j;
}

std::string describeLeapOptions(const LeapOptions& o) {
    std::ostringstream s;
    s << "paper-depth=" << o.paperDepth << ",epsilon=" << o.useEpsilon << ",eps-voxels=" << o.epsilonVoxels
      << ",hole-check=" << o.holeCheck << ",new-objects=" << o.newObjectDetection
      << ",hole-borders=" << o.holeBorders << ",passages=" << o.recordPassages << ",margin-voxels=" << o.marginVoxels << ",square=" << o.square
      << ",tight=" << o.tightFootprint << ",exact-depth=" << o.exactCellDepth
      << ",sub-depth=" << o.subCellDepth << ",sub-cells=" << o.subCellsMax << ",mesh=" << o.hitMesh
      << ",mesh-margin=" << o.meshMarginVoxels << ",mesh-px=" << o.meshMarginPx << ",margin-px=" << o.footprintMarginPx
      << ",fallback-deg=" << o.fallbackAngleDeg << ",fallback-mm=" << o.fallbackTranslationMm
      << ",fallback-clear=" << o.fallbackClearance << ",fallback-px-deg=" << o.fallbackPixelDeg;
    return s.str();
}

LeapOptions parseLeapOptions(const std::string& text, LeapOptions o) {
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        if (item.empty()) continue;
        const auto eq = item.find('=');
        if (eq == std::string::npos) throw UsageError("--leap: '" + item + "' must be key=value");
        const std::string k = item.substr(0, eq), v = item.substr(eq + 1);
        auto flag = [&]() {
            if (v == "1" || v == "on" || v == "true") return true;
            if (v == "0" || v == "off" || v == "false") return false;
            throw UsageError("--leap " + k + ": expected 0 or 1, got '" + v + "'");
        };
        if (k == "paper-depth") o.paperDepth = flag();
        else if (k == "epsilon") o.useEpsilon = flag();
        else if (k == "eps-voxels") {
            o.epsilonVoxels = parseNumber(v, "--leap eps-voxels");
            if (!(o.epsilonVoxels > 0.0)) throw UsageError("--leap eps-voxels must be > 0");
        } else if (k == "hole-check") o.holeCheck = flag();
        else if (k == "new-objects") o.newObjectDetection = flag();
        else if (k == "hole-borders") o.holeBorders = flag();
        else if (k == "passages") o.recordPassages = flag();
        else if (k == "margin-voxels") {
            o.marginVoxels = parseNumber(v, "--leap margin-voxels");
            if (!(o.marginVoxels >= 0.0 && o.marginVoxels <= 64.0)) throw UsageError("--leap margin-voxels must be in [0, 64]");
        }
        else if (k == "square") o.square = flag();
        else if (k == "tight") o.tightFootprint = flag();
        else if (k == "exact-depth") o.exactCellDepth = flag();
        else if (k == "sub-depth") o.subCellDepth = flag();
        else if (k == "sub-cells") {
            const double n = parseNumber(v, "--leap sub-cells");
            if (!(n >= 1.0 && n <= 4.0 && n == std::floor(n))) throw UsageError("--leap sub-cells must be 1, 2, 3 or 4");
            o.subCellsMax = static_cast<int>(n);
        }
        else if (k == "mesh") o.hitMesh = flag();
        else if (k == "mesh-margin") {
            o.meshMarginVoxels = parseNumber(v, "--leap mesh-margin");
            if (!(o.meshMarginVoxels >= 0.0 && o.meshMarginVoxels <= 64.0))
                throw UsageError("--leap mesh-margin must be in [0, 64]");
        } else if (k == "mesh-px") {
            const double n = parseNumber(v, "--leap mesh-px");
            if (!(n >= 0.0 && n <= 16.0 && n == std::floor(n))) throw UsageError("--leap mesh-px must be a whole number in [0, 16]");
            o.meshMarginPx = static_cast<int>(n);
        } else if (k == "margin-px") {
            o.footprintMarginPx = parseNumber(v, "--leap margin-px");
            if (!(o.footprintMarginPx >= 0.0 && o.footprintMarginPx <= 64.0))
                throw UsageError("--leap margin-px must be in [0, 64]");
        } else if (k == "fallback-deg") {
            o.fallbackAngleDeg = parseNumber(v, "--leap fallback-deg");
            if (!(o.fallbackAngleDeg >= 0.0 && o.fallbackAngleDeg <= 180.0))
                throw UsageError("--leap fallback-deg must be in [0, 180]");
        } else if (k == "fallback-mm") {
            o.fallbackTranslationMm = parseNumber(v, "--leap fallback-mm");
            if (!(o.fallbackTranslationMm >= 0.0)) throw UsageError("--leap fallback-mm must be >= 0");
        } else if (k == "fallback-clear") {
            o.fallbackClearance = parseNumber(v, "--leap fallback-clear");
            if (!(o.fallbackClearance >= 0.0 && o.fallbackClearance <= 1e6))
                throw UsageError("--leap fallback-clear must be in [0, 1e6] (0: off)");
        } else if (k == "fallback-px-deg") {
            o.fallbackPixelDeg = parseNumber(v, "--leap fallback-px-deg");
            if (!(o.fallbackPixelDeg >= 0.0 && o.fallbackPixelDeg <= 180.0))
                throw UsageError("--leap fallback-px-deg must be in [0, 180] (180: off)");
        } else
            throw UsageError("--leap: unknown option '" + k +
                             "' (paper-depth, epsilon, eps-voxels, hole-check, new-objects, hole-borders, passages, margin-voxels, square, tight, "
                             "exact-depth, sub-depth, sub-cells, mesh, mesh-margin, mesh-px, margin-px, fallback-deg, fallback-mm, "
                             "fallback-clear, fallback-px-deg)");
    }
    return o;
}

void jerkPath(Path& path, double swingDeg) {
    for (std::size_t f = 0; f < path.frames.size(); ++f) {
        CameraPose& p = path.frames[f].pose;
        const CameraPose o = p.orthonormalized();
        const double a = ((f % 2) ? 0.5 : -0.5) * swingDeg * (3.14159265358979323846 / 180.0);
        p.forward = std::cos(a) * o.forward + std::sin(a) * o.right();
        p.up = o.up;
    }
}

} // namespace bench

namespace {

using namespace bench;

const char* kUsage = R"(usage: vcnav-cli bench VOLUME [--path P.json] [--size WxH] [--modes prc,dfb,leap,oracle,vtk]
          [--threads N] [--simd 0|1] [--step MM] [--early-termination A] [--tf TF.json] [--frames A:B]
          [--fov DEG] [--leap OPTIONS] [--repeat R] [--json OUT.json]
          [--sweep] [--sweep-out DIR] [--sweep-steps LIST] [--sweep-et LIST] [--sweep-ref-step MM]

Renders every frame of the path in every mode and reports per mode the time of the render
call (median_ms, p95_ms, mean_ms: FrameStats::renderMs, in-process wall time; ORACLE: its
timed pass only), samples_per_ray and jumps_per_ray, and against PRC of the same frame:
wrong_pixel_fraction (pixels with an RGB channel off by more than 1/255), max_abs_diff (8-bit
levels), psnr_db (null = identical), missed_first_hits (pixels whose first hit lies more than
one step beyond PRC's, or that PRC hit and the mode did not; summed over frames). LEAP adds
hole_pixels, reprojected_cells, new_object_pixels, passage_rays (means per frame; rays that
went through visible cells without a hit before their first hit or hit nothing after them,
and record the first of those cells for the next frame), fallback_frames, and
reprojection_ms, detection_ms (mean wall time per frame of those stages, first repeat; the rest
of LEAP's time is the final cast). Each mode also gets
saving = (PRC - mode) / (PRC - ORACLE) and speed-ups, from the median times, and
paired_vs_oracle, paired_vs_leap: the median over frames of its time over ORACLE's (LEAP's)
in the same frame, which a drift of the machine's speed during the run moves less.

VOLUME    a volume file or DICOM folder, or a built-in phantom with its own flight path:
          phantom:pipe[:seed=N,scale=S,noise=0|1]   phantom:floating[:seed=N]
          phantom:colon[:seed=N,scale=S,anisotropic=0|1,tagged=0|1,prone=0|1,noise=0|1]
--path    path file (DESIGN.md sec. 5); required unless VOLUME is a phantom
--size    image size (default 256x256)
--modes   comma list (default prc,dfb,leap,oracle; add vtk for VTK's vtkFixedPointVolumeRayCast-
          Mapper on the same volume, camera, transfer function, step, size and threads: time only,
          its shading differs). PRC always runs: it is the reference.
          vtk needs an X display: on a headless machine run under `xvfb-run -a`.
--threads render threads (default 0: OpenMP's default)
--step    sample spacing along rays in mm (default 0.5)
--simd    1 (default): DFB's and LEAP's approach to the first hit eight rays at a time with AVX2
          where the CPU has it (uniform grids), and every mode's ray setup four rays at a time;
          0: one ray at a time. The same images either way
--early-termination  accumulated opacity that ends a ray (default 0.98)
--tf      transfer function file (default: the colon preset)
--frames  A:B renders frames A..B-1 of the path (either side may be left out; default all)
--fov     vertical field of view, 1..170 degrees, overriding the path's
--jerk    DEG: a jerky flight: every frame's view is turned about its up vector by -DEG/2 and
          +DEG/2 alternately, so consecutive frames differ by a turn of DEG (eyes unchanged)
--leap    LEAP options, e.g. paper-depth=0,epsilon=1,eps-voxels=1,hole-check=0,new-objects=1,
          hole-borders=1,passages=1,margin-voxels=0,square=1,tight=0,exact-depth=0,sub-depth=0,
          sub-cells=4,mesh=0,mesh-margin=1,mesh-px=3,margin-px=1,fallback-deg=20,fallback-mm=10,
          fallback-clear=0.4,fallback-px-deg=2.5 (the defaults; renderer.hpp; fallback-clear: a
          frame whose eye moved more than that fraction of its distance to the nearest visible
          voxel is rendered by DFB, 0 = off; fallback-px-deg: so is a frame whose centre pixel
          subtends more than that angle, 180 = off; margin-voxels: the conservative depth's
          margin at least that many voxels; passages: under a transfer function with a closed
          opacity band, a ray that went through visible cells without a hit records the first of
          them for the next frame)
--repeat  fly the path R times (LEAP's history restarts each time); a frame's time is the
          median of its R times (default 1). Errors come from the first pass.
--json    write the report as JSON (atomically)
--save-frames DIR  write the last frame of each mode as DIR/MODE.png (and MODE-depth.mha)
--sweep   also run the speed-versus-error study: step sizes (--sweep-steps, default
          0.25,0.5,1,1.5,2) for PRC, DFB and LEAP, early-termination thresholds (--sweep-et,
          default 0.9,0.95,0.98,0.99,1) for PRC and LEAP, and each LEAP approximation switched
          against the defaults, all measured against a fine PRC reference (step --sweep-ref-step,
          default a quarter of the smallest step; early termination at the largest threshold)
          and against PRC at the same settings. Writes a table, JSON and an SVG plot to
          --sweep-out DIR (sweep.txt, sweep.json, sweep.svg) or next to --json
          (OUT.sweep.txt, OUT.sweep.json, OUT.sweep.svg).
Every timing is printed with the machine's 1-minute load average. The output files (--json,
--save-frames, the sweep's) are checked before the work and put in place together at the end:
a run that fails writes none of them and leaves earlier ones as they were.
)";

struct Range {
    std::size_t begin = 0, end = 0;
};

Range parseFrames(const std::optional<std::string>& text, std::size_t total) {
    Range r{0, total};
    if (!text) return r;
    const auto colon = text->find(':');
    if (colon == std::string::npos) throw UsageError("--frames: expected A:B, got '" + *text + "'");
    const std::string a = text->substr(0, colon), b = text->substr(colon + 1);
    if (!a.empty()) {
        const int v = parseInt(a, "--frames");
        if (v < 0) throw UsageError("--frames: A must be >= 0");
        r.begin = static_cast<std::size_t>(v);
    }
    if (!b.empty()) {
        const int v = parseInt(b, "--frames");
        if (v < 0) throw UsageError("--frames: B must be >= 0");
        r.end = static_cast<std::size_t>(v);
    }
    if (r.end > total)
        throw UsageError("--frames " + *text + ": the path has only " + std::to_string(total) + " frames");
    if (r.begin >= r.end) throw UsageError("--frames " + *text + ": no frame in that range");
    return r;
}

std::vector<double> parseList(const std::string& text, const std::string& what, double lo, double hi) {
    std::vector<double> out;
    std::stringstream ss(text);
    std::string item;
    while (std::getline(ss, item, ',')) {
        const double v = parseNumber(item, what);
        if (!(v >= lo && v <= hi))
            throw UsageError(what + ": " + item + " is outside [" + std::to_string(lo) + ", " + std::to_string(hi) + "]");
        out.push_back(v);
    }
    if (out.empty()) throw UsageError(what + ": empty list");
    return out;
}

struct ModeRun {
    std::string name;
    bool vtk = false;
    RenderMode mode = RenderMode::PRC;
    std::unique_ptr<Renderer> renderer;
    Frame frame;
    std::vector<std::vector<double>> ms; // [frame][repeat]: FrameStats::renderMs (VTK: mapper time)
    std::vector<double> callMs;          // wall time of the whole call, first pass (ORACLE: with its PRC pass)
    FrameDiff diff;
    std::vector<std::uint64_t> frameMissed;
    std::vector<double> frameWrong;
    std::uint64_t rays = 0, samples = 0, shaded = 0, jumps = 0, approach = 0;
    std::uint64_t reprojected = 0, holes = 0, newObjects = 0, fellBack = 0, passages = 0;
    double reprojectMs = 0.0, detectMs = 0.0, leapMs = 0.0; // LEAP stage times (first repeat)
    TimingSummary t;
    std::vector<double> frameMedianMs;
};

std::vector<std::string> parseModes(const std::string& text) {
    std::vector<std::string> out{"prc"};
    std::stringstream ss(text);
    std::string item;
    bool any = false;
    while (std::getline(ss, item, ',')) {
        if (item.empty()) continue;
        any = true;
        if (item != "prc" && item != "dfb" && item != "leap" && item != "oracle" && item != "vtk")
            throw UsageError("--modes: unknown mode '" + item + "' (prc, dfb, leap, oracle, vtk)");
        if (std::find(out.begin(), out.end(), item) == out.end()) out.push_back(item);
    }
    // ("" once ran PRC alone without a word: an unset variable in a script, most likely.)
    if (!any) throw UsageError("--modes: no mode given (prc, dfb, leap, oracle, vtk)");
    return out;
}

std::string fmt(double v, int prec = 2) {
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.*f", prec, v);
    return buf;
}
std::string fmtOpt(const std::optional<double>& v, int prec = 2, const char* none = "-") {
    return v ? fmt(*v, prec) : std::string(none);
}
std::string fmtSci(double v) {
    if (v == 0.0) return "0";
    char buf[48];
    std::snprintf(buf, sizeof buf, "%.2e", v);
    return buf;
}

std::string isoTimeNow() {
    const std::time_t now = std::time(nullptr);
    std::tm tm{};
    gmtime_r(&now, &tm);
    char buf[32];
    std::strftime(buf, sizeof buf, "%Y-%m-%dT%H:%M:%SZ", &tm);
    return buf;
}

} // namespace

int cmdBench(const ArgList& argv) {
    OptionSpec spec;
    spec.valued = {"--path", "--size", "--modes", "--threads", "--step", "--tf", "--frames", "--json",
                   "--repeat", "--fov", "--early-termination", "--leap", "--sweep-out", "--sweep-steps",
                   "--sweep-et", "--sweep-ref-step", "--save-frames", "--jerk", "--simd"};
    spec.flags = {"--sweep"};
    const Args args(argv, spec);
    if (args.help()) {
        std::fputs(kUsage, stdout);
        return 0;
    }
    args.expectPositional(1, "one VOLUME (a file, a DICOM folder or phantom:NAME)");
    const std::string volumeSpec = args.positional()[0];

    // Validate every option before the (long) loading work.
    const auto size = args.size("--size", {256, 256});
    const std::vector<std::string> modes = parseModes(args.value("--modes").value_or("prc,dfb,leap,oracle"));
    const int threads = args.integer("--threads", 0);
    if (threads < 0 || threads > 1024) throw UsageError("--threads must be between 0 and 1024");
    const double step = args.number("--step", 0.5);
    if (!(step >= 0.01 && step <= 100.0)) throw UsageError("--step must be between 0.01 and 100 mm");
    const double et = args.number("--early-termination", 0.98);
    if (!(et > 0.0 && et <= 1.0)) throw UsageError("--early-termination must be in (0, 1]");
    const int repeat = args.integer("--repeat", 1);
    if (repeat < 1 || repeat > 1000) throw UsageError("--repeat must be between 1 and 1000");
    const double jerkDeg = args.number("--jerk", 0.0);
    if (!(jerkDeg >= 0.0 && jerkDeg <= 170.0)) throw UsageError("--jerk must be between 0 and 170 degrees");
    const bool fovGiven = args.has("--fov");
    const double fovOverride = args.number("--fov", 90.0); // used only when given
    if (fovGiven && !(fovOverride >= 1.0 && fovOverride <= 170.0))
        throw UsageError("--fov must be between 1 and 170 degrees");
    RenderSettings base;
    base.stepMm = step;
    base.earlyTermination = et;
    base.threads = threads;
    if (auto v = args.value("--simd")) {
        if (*v != "0" && *v != "1") throw UsageError("--simd must be 0 or 1");
        base.simd = *v == "1";
    }
    if (auto l = args.value("--leap")) base.leap = parseLeapOptions(*l, base.leap);
    const bool sweep = args.flag("--sweep");
    SweepOptions sweepOptions;
    if (auto v = args.value("--sweep-steps")) sweepOptions.steps = parseList(*v, "--sweep-steps", 0.01, 100.0);
    if (auto v = args.value("--sweep-et")) sweepOptions.terminations = parseList(*v, "--sweep-et", 0.01, 1.0);
    if (args.has("--sweep-ref-step")) {
        sweepOptions.referenceStep = args.number("--sweep-ref-step", 0.0);
        if (!(sweepOptions.referenceStep >= 0.005 && sweepOptions.referenceStep <= 100.0))
            throw UsageError("--sweep-ref-step must be between 0.005 and 100 mm");
    }
    // Every output is checked here and staged; all are put in place together at the end, so a
    // run that fails leaves none of its files and the earlier ones as they were (DESIGN.md sec. 6).
    io::OutputTransaction outputs;
    // An output that is one of the files read would replace it.
    if (!isPhantomSpec(volumeSpec)) outputs.addInput(volumeSpec, "the volume");
    if (auto p = args.value("--path")) outputs.addInput(*p, "the --path file");
    if (auto t = args.value("--tf")) outputs.addInput(*t, "the --tf file");
    const std::optional<std::string> jsonOut = args.value("--json");
    std::optional<std::filesystem::path> jsonStaged;
    if (jsonOut) jsonStaged = outputs.stageFile(requireExtension("--json", *jsonOut, ".json"), "--json");
    const std::optional<std::string> saveFrames = args.value("--save-frames");
    std::map<std::string, std::filesystem::path> frameFiles; // file name in --save-frames -> staged path
    if (saveFrames) {
        outputs.stageOutputFolder(*saveFrames, "--save-frames");
        for (const std::string& m : modes)
            for (const std::string& name : m == "vtk" ? std::vector<std::string>{"vtk.png"}
                                                      : std::vector<std::string>{m + ".png", m + "-depth.mha"})
                frameFiles[name] = outputs.stageFile(std::filesystem::path(*saveFrames) / name, "--save-frames");
    }
    SweepOptions sweepTargets; // where the sweep's files go (sweepOptions: where they are written)
    if (sweep) {
        if (auto dir = args.value("--sweep-out")) {
            outputs.stageOutputFolder(*dir, "--sweep-out");
            sweepTargets.outJson = std::filesystem::path(*dir) / "sweep.json";
            sweepTargets.outSvg = std::filesystem::path(*dir) / "sweep.svg";
            sweepTargets.outText = std::filesystem::path(*dir) / "sweep.txt";
        } else if (jsonOut) {
            std::filesystem::path p(*jsonOut);
            const std::string stem = (p.parent_path() / p.stem()).string();
            sweepTargets.outJson = stem + ".sweep.json";
            sweepTargets.outSvg = stem + ".sweep.svg";
            sweepTargets.outText = stem + ".sweep.txt";
        } else {
            throw UsageError("--sweep needs --sweep-out DIR or --json OUT.json (its files go there)");
        }
        const char* option = args.has("--sweep-out") ? "--sweep-out" : "--json";
        sweepOptions.outJson = outputs.stageFile(sweepTargets.outJson, option);
        sweepOptions.outSvg = outputs.stageFile(sweepTargets.outSvg, option);
        sweepOptions.outText = outputs.stageFile(sweepTargets.outText, option);
    } else if (args.has("--sweep-out") || args.has("--sweep-steps") || args.has("--sweep-et") ||
               args.has("--sweep-ref-step")) {
        throw UsageError("--sweep-out, --sweep-steps, --sweep-et and --sweep-ref-step need --sweep");
    }
    const bool wantVtk = std::find(modes.begin(), modes.end(), "vtk") != modes.end();
#ifdef VCNAV_HAVE_VTKBENCH
    if (wantVtk)
        if (auto why = vtkbench::unavailableReason()) throw InputError(*why);
#else
    if (wantVtk) throw InputError("--modes vtk: this build has no VTK (vcnav_vtkbench was not built)");
#endif

    TransferFunction tf = TransferFunction::colonDefault();
    std::string tfSource = "colon preset";
    if (auto t = args.value("--tf")) {
        tf = io::readTransferFunction(*t);
        tfSource = *t;
    }
    tf.validate();

    const double loadStart = loadAverage1m();
    const auto tLoad0 = std::chrono::steady_clock::now();
    Path path;
    std::string pathSource;
    if (auto p = args.value("--path")) { // before the volume: a bad path file fails fast
        path = io::readPath(*p);
        pathSource = *p;
    }
    VolumeSource src = loadVolumeSource(volumeSpec);
    const auto tLoad1 = std::chrono::steady_clock::now();
    if (pathSource.empty() && src.path) {
        path = *src.path;
        pathSource = volumeSpec + " (its own flight)";
    } else if (pathSource.empty()) {
        throw UsageError("--path is required for a volume file (only phantoms bring their own path)");
    }
    if (path.frames.empty()) throw InputError("the path has no frames");
    const Range range = parseFrames(args.value("--frames"), path.frames.size());
    if (jerkDeg > 0.0) {
        jerkPath(path, jerkDeg);
        char note[64];
        std::snprintf(note, sizeof note, " with a %g deg jerk between frames", jerkDeg);
        pathSource += note;
    }

    // The render field, once, as the application computes it after loading a study.
    const auto tPre0 = std::chrono::steady_clock::now();
    const FloatField renderDistance = computeRenderDistance(src.volume, tf);
    const auto tPre1 = std::chrono::steady_clock::now();
    Scene scene;
    scene.volume = &src.volume;
    scene.renderDistance = &renderDistance;
    scene.tf = tf;

    Job job;
    job.scene = &scene;
    job.path = &path;
    job.firstFrame = range.begin;
    job.endFrame = range.end;
    job.width = size[0];
    job.height = size[1];
    job.fovDeg = fovGiven ? fovOverride : path.fovDeg;
    job.base = base;
    const std::size_t nFrames = range.end - range.begin;
    if (sweep) checkSweepFits(job, sweepOptions);

    std::vector<ModeRun> runs;
    for (const auto& m : modes) {
        ModeRun r;
        r.name = m;
        r.vtk = m == "vtk";
        if (!r.vtk) {
            r.mode = parseRenderMode(m);
            r.renderer = std::make_unique<Renderer>(scene); // one per mode: LEAP's history is its own
        }
        r.ms.assign(nFrames, {});
        r.callMs.assign(nFrames, 0.0);
        r.frameMissed.assign(nFrames, 0);
        r.frameWrong.assign(nFrames, 0.0);
        runs.push_back(std::move(r));
    }
#ifdef VCNAV_HAVE_VTKBENCH
    std::unique_ptr<vtkbench::VtkPeer> peer;
    if (wantVtk) {
        vtkbench::PeerSettings ps;
        ps.width = job.width;
        ps.height = job.height;
        ps.stepMm = step;
        ps.threads = threads;
        peer = std::make_unique<vtkbench::VtkPeer>(src.volume, tf, ps);
    }
#endif

    std::printf("vcnav bench: %s, path %s, frames [%zu,%zu) of %zu, %dx%d, fov %.1f deg, step %.3g mm, ET %.3g, "
                "threads %d (hardware %u), repeat %d\n",
                src.description.c_str(), pathSource.c_str(), range.begin, range.end, path.frames.size(), job.width,
                job.height, job.fovDeg, step, et, threads, std::thread::hardware_concurrency(), repeat);
    std::printf("volume %dx%dx%d (%s grid); loaded in %.0f ms; render field (empty mask + distance transform) "
                "%.0f ms\n",
                src.volume.dims()[0], src.volume.dims()[1], src.volume.dims()[2], toString(src.volume.grid().kind()),
                std::chrono::duration<double, std::milli>(tLoad1 - tLoad0).count(),
                std::chrono::duration<double, std::milli>(tPre1 - tPre0).count());
    std::fflush(stdout);

    // Warm-up: one untimed frame per mode (buffers sized, pages touched), then a clean history.
    for (auto& r : runs) {
        if (r.vtk) continue;
        RenderSettings s = base;
        s.mode = r.mode;
        r.renderer->render(viewOf(job, range.begin), s, r.frame);
        r.renderer->resetHistory();
    }

    ModeRun& prc = runs.front();
    for (int rep = 0; rep < repeat; ++rep) {
        for (auto& r : runs)
            if (r.renderer) r.renderer->resetHistory();
        for (std::size_t fi = 0; fi < nFrames; ++fi) {
            const std::size_t f = range.begin + fi;
            const ViewParams view = viewOf(job, f);
            // Modes take turns on each frame, so a change of machine load hits all of them alike.
            for (auto& r : runs) {
                const auto c0 = std::chrono::steady_clock::now();
                double ms = 0.0;
                if (r.vtk) {
#ifdef VCNAV_HAVE_VTKBENCH
                    ms = peer->render(view.pose, view.fovDeg).mapperMs;
#endif
                } else {
                    RenderSettings s = base;
                    s.mode = r.mode;
                    r.renderer->render(view, s, r.frame);
                    ms = r.frame.stats.renderMs;
                }
                const auto c1 = std::chrono::steady_clock::now();
                r.ms[fi].push_back(ms);
                if (rep != 0) continue;
                r.callMs[fi] = std::chrono::duration<double, std::milli>(c1 - c0).count();
                if (r.vtk) continue;
                const FrameStats& st = r.frame.stats;
                r.rays += st.rays;
                r.samples += st.samples;
                r.shaded += st.shadedSamples;
                r.approach += st.approachSamples;
                r.jumps += st.jumps;
                r.reprojected += st.reprojectedCells;
                r.holes += st.holePixels;
                r.newObjects += st.newObjectPixels;
                r.passages += st.passageRays;
                r.fellBack += st.leapFellBack ? 1 : 0;
                r.reprojectMs += st.leapReprojectMs;
                r.detectMs += st.leapDetectMs;
                r.leapMs += st.renderMs;
                // PRC is first in the list: its frame of this view is the reference.
                const FrameDiff d = compareFrame(prc.frame.rgba, prc.frame.depth, r.frame.rgba, r.frame.depth, step);
                r.diff.add(d);
                r.frameMissed[fi] = d.missedFirstHits;
                r.frameWrong[fi] = d.wrongPixelFraction();
            }
        }
    }
    const double loadEnd = loadAverage1m();

    for (auto& r : runs) {
        r.frameMedianMs.resize(nFrames);
        for (std::size_t fi = 0; fi < nFrames; ++fi) r.frameMedianMs[fi] = summarizeTimes(r.ms[fi]).median;
        r.t = summarizeTimes(r.frameMedianMs);
    }
    auto find = [&](const std::string& n) -> const ModeRun* {
        for (const auto& r : runs)
            if (r.name == n) return &r;
        return nullptr;
    };
    const ModeRun* dfb = find("dfb");
    const ModeRun* oracle = find("oracle");
    const ModeRun* vtk = find("vtk");

    // ---- table
    std::printf("load average (1 min): %.2f at start, %.2f at end\n", loadStart, loadEnd);
    std::printf("%-7s %10s %9s %9s %11s %10s %11s %8s %8s %8s %7s %7s %7s %8s\n", "mode", "median_ms", "p95_ms",
                "mean_ms", "samples/ray", "jumps/ray", "wrong_px", "max_diff", "psnr_db", "missed", "saving", "x_prc",
                "x_dfb", "/oracle");
    for (const auto& r : runs) {
        const double med = r.t.median;
        std::optional<double> saving, xdfb, vsOracle;
        if (oracle) saving = leapSaving(prc.t.median, med, oracle->t.median);
        if (dfb && med > 0) xdfb = dfb->t.median / med;
        if (oracle && oracle->t.median > 0) vsOracle = med / oracle->t.median;
        const double rays = r.rays ? static_cast<double>(r.rays) : 1.0;
        if (r.vtk) {
            std::printf("%-7s %10.2f %9.2f %9.2f %11s %10s %11s %8s %8s %8s %7s %7s %7s %8s\n", r.name.c_str(), med,
                        r.t.p95, r.t.mean, "-", "-", "-", "-", "-", "-", fmtOpt(saving).c_str(),
                        fmt(prc.t.median / med).c_str(), fmtOpt(xdfb).c_str(), fmtOpt(vsOracle).c_str());
            continue;
        }
        const auto psnr = r.diff.psnrDb();
        std::printf("%-7s %10.2f %9.2f %9.2f %11.1f %10.2f %11s %8d %8s %8llu %7s %7s %7s %8s\n", r.name.c_str(), med,
                    r.t.p95, r.t.mean, static_cast<double>(r.samples) / rays, static_cast<double>(r.jumps) / rays,
                    fmtSci(r.diff.wrongPixelFraction()).c_str(), r.diff.maxAbsDiff,
                    psnr ? fmt(*psnr, 1).c_str() : "inf", static_cast<unsigned long long>(r.diff.missedFirstHits),
                    fmtOpt(saving).c_str(), fmt(med > 0 ? prc.t.median / med : 0.0).c_str(), fmtOpt(xdfb).c_str(),
                    fmtOpt(vsOracle).c_str());
    }
    {
        std::printf("samples per ray before the first hit / after it (shaded):");
        for (const auto& r : runs) {
            if (r.vtk || !r.rays) continue;
            const double rays = static_cast<double>(r.rays);
            std::printf(" %s %.1f / %.1f (%.1f)", r.name.c_str(), static_cast<double>(r.approach) / rays,
                        static_cast<double>(r.samples - r.approach) / rays, static_cast<double>(r.shaded) / rays);
        }
        std::printf("\n");
    }
    for (const auto& r : runs)
        if (r.name == "leap") {
            const double n = static_cast<double>(nFrames);
            std::printf("leap per frame: hole_pixels %.1f, reprojected_cells %.1f, new_object_pixels %.1f, "
                        "passage_rays %.1f; frames rendered by DFB fallback: %llu of %zu\n",
                        static_cast<double>(r.holes) / n, static_cast<double>(r.reprojected) / n,
                        static_cast<double>(r.newObjects) / n, static_cast<double>(r.passages) / n,
                        static_cast<unsigned long long>(r.fellBack), nFrames);
            std::printf("leap time by stage (mean ms per frame, first repeat): reprojection %.2f, detection %.2f, "
                        "cast %.2f\n",
                        r.reprojectMs / n, r.detectMs / n, (r.leapMs - r.reprojectMs - r.detectMs) / n);
        }
    const ModeRun* leapRun = find("leap");
    {
        // Each frame's two times were measured seconds apart (the modes take turns per frame),
        // so their ratio cancels a drift of the machine's speed that the medians' ratio keeps.
        std::string line;
        auto add = [&](const ModeRun* a, const ModeRun* b) {
            if (!a || !b || a == b) return;
            if (const auto q = pairedRatio(a->frameMedianMs, b->frameMedianMs))
                line += " " + a->name + "/" + b->name + " " + fmt(*q, 3);
        };
        add(leapRun, oracle);
        add(dfb, oracle);
        add(&prc, leapRun);
        add(dfb, leapRun);
        add(vtk, leapRun);
        if (!line.empty())
            std::printf("per-frame time ratios (median over frames of the two modes' times of the same frame):%s\n",
                        line.c_str());
    }
    if (vtk) {
        if (leapRun && leapRun->t.median > 0)
            std::printf("vtk / leap median time: %.2fx\n", vtk->t.median / leapRun->t.median);
#ifdef VCNAV_HAVE_VTKBENCH
        for (const auto& n : peer->notes()) std::printf("vtk note: %s\n", n.c_str());
#endif
    }
    for (const auto& n : src.notes) std::printf("volume note: %s\n", n.c_str());
    std::fflush(stdout);

    // ---- JSON
    Json context = Json::object();
    context.set("volume", Json::object()
                              .set("source", src.description)
                              .set("dims", std::vector<int>{src.volume.dims()[0], src.volume.dims()[1],
                                                            src.volume.dims()[2]})
                              .set("spacing_mm", std::vector<double>{src.volume.grid().spacing(0),
                                                                     src.volume.grid().spacing(1),
                                                                     src.volume.grid().spacing(2)})
                              .set("grid", toString(src.volume.grid().kind())));
    context.set("path", Json::object()
                            .set("source", pathSource)
                            .set("frames_in_path", static_cast<std::uint64_t>(path.frames.size()))
                            .set("first_frame", static_cast<std::uint64_t>(range.begin))
                            .set("end_frame", static_cast<std::uint64_t>(range.end))
                            .set("fov_deg", job.fovDeg)
                            .set("jerk_deg", jerkDeg));
    context.set("transfer_function", tfSource);
    context.set("settings", Json::object()
                                .set("width", job.width)
                                .set("height", job.height)
                                .set("step_mm", step)
                                .set("early_termination", et)
                                .set("threads", threads)
                                .set("hardware_threads", static_cast<int>(std::thread::hardware_concurrency()))
                                .set("tile_size", base.tileSize)
                                .set("simd", base.simd)
                                .set("repeat", repeat)
                                .set("leap", leapOptionsJson(base.leap)));
    context.set("date_utc", isoTimeNow());

    Json out = Json::object();
    out.set("format", "vcnav-bench").set("version", 1);
    out.set("context", context);
    out.set("load_average_1m", Json::object().set("start", loadStart).set("end", loadEnd));
    out.set("preprocess_ms", Json::object()
                                 .set("load", std::chrono::duration<double, std::milli>(tLoad1 - tLoad0).count())
                                 .set("render_field",
                                      std::chrono::duration<double, std::milli>(tPre1 - tPre0).count()));
    out.set("units", Json::object()
                         .set("time", "ms per frame: median/p95/mean over frames of each frame's median over repeats")
                         .set("max_abs_diff", "8-bit levels (0..255) of R, G, B")
                         .set("psnr_db", "over all frames' RGB; null when identical (infinite)")
                         .set("missed_first_hits", "pixels, summed over all frames")
                         .set("leap_statistics", "means per frame")
                         .set("paired_vs_oracle", "median over frames of this mode's time over ORACLE's in the same frame")
                         .set("paired_vs_leap", "median over frames of this mode's time over LEAP's in the same frame"));
    Json modesJson = Json::object();
    for (const auto& r : runs) {
        Json m = Json::object();
        const double med = r.t.median;
        m.set("median_ms", med).set("p95_ms", r.t.p95).set("mean_ms", r.t.mean);
        m.set("min_ms", r.t.min).set("max_ms", r.t.max).set("frames", static_cast<std::uint64_t>(nFrames));
        m.set("saving", oracle ? Json(leapSaving(prc.t.median, med, oracle->t.median)) : Json());
        m.set("speedup_vs_prc", med > 0 ? Json(prc.t.median / med) : Json());
        m.set("speedup_vs_dfb", dfb && med > 0 ? Json(dfb->t.median / med) : Json());
        m.set("time_vs_oracle", oracle && oracle->t.median > 0 ? Json(med / oracle->t.median) : Json());
        m.set("speedup_vs_vtk", vtk && med > 0 ? Json(vtk->t.median / med) : Json());
        // The same comparisons frame by frame (pairedRatio): this mode's time over ORACLE's and
        // over LEAP's, the median over frames of the two times of one frame.
        auto paired = [&](const ModeRun* other) {
            if (!other) return Json();
            const auto q = pairedRatio(r.frameMedianMs, other->frameMedianMs);
            return q ? Json(*q) : Json();
        };
        m.set("paired_vs_oracle", paired(oracle));
        m.set("paired_vs_leap", paired(leapRun));
        if (r.vtk) {
            m.set("timing", "vtkFixedPointVolumeRayCastMapper::GetTimeToDraw (the mapper's own render time)");
            std::vector<double> wall(r.callMs.begin(), r.callMs.end());
            m.set("window_render_median_ms", summarizeTimes(wall).median);
#ifdef VCNAV_HAVE_VTKBENCH
            m.set("notes", peer->notes());
#endif
            m.set("frame_ms", r.frameMedianMs);
            modesJson.set(r.name, m);
            continue;
        }
        const double rays = r.rays ? static_cast<double>(r.rays) : 1.0;
        m.set("samples_per_ray", static_cast<double>(r.samples) / rays);
        m.set("shaded_samples_per_ray", static_cast<double>(r.shaded) / rays);
        // Samples before each ray's first hit (all of a ray's samples if it hits nothing).
        m.set("approach_samples_per_ray", static_cast<double>(r.approach) / rays);
        m.set("jumps_per_ray", static_cast<double>(r.jumps) / rays);
        m.set("reference", r.name == "prc");
        m.set("wrong_pixel_fraction", r.diff.wrongPixelFraction());
        m.set("max_abs_diff", r.diff.maxAbsDiff);
        m.set("psnr_db", r.diff.psnrDb());
        m.set("missed_first_hits", r.diff.missedFirstHits);
        m.set("frames_with_missed_first_hits", r.diff.framesWithMisses);
        if (r.name == "leap") {
            const double n = static_cast<double>(nFrames);
            m.set("hole_pixels", static_cast<double>(r.holes) / n);
            m.set("reprojected_cells", static_cast<double>(r.reprojected) / n);
            m.set("new_object_pixels", static_cast<double>(r.newObjects) / n);
            m.set("passage_rays", static_cast<double>(r.passages) / n);
            m.set("fallback_frames", r.fellBack);
            m.set("reprojection_ms", r.reprojectMs / n);
            m.set("detection_ms", r.detectMs / n);
        }
        std::vector<double> call(r.callMs.begin(), r.callMs.end());
        m.set("call_median_ms", summarizeTimes(call).median);
        m.set("frame_ms", r.frameMedianMs);
        m.set("frame_missed_first_hits", r.frameMissed);
        m.set("frame_wrong_pixel_fraction", r.frameWrong);
        modesJson.set(r.name, m);
    }
    out.set("modes", modesJson);
    outputs.write([&] {
        if (saveFrames) {
            for (const auto& r : runs) {
                if (r.vtk) {
#ifdef VCNAV_HAVE_VTKBENCH
                    io::writePng(frameFiles.at("vtk.png"), peer->lastImageRgba(), job.width, job.height);
#endif
                    continue;
                }
                io::writePng(frameFiles.at(r.name + ".png"), r.frame.rgba, job.width, job.height);
                io::writeMha2D(frameFiles.at(r.name + "-depth.mha"), r.frame.depth, job.width, job.height);
            }
        }
        if (jsonStaged) io::writeFileAtomic(*jsonStaged, out.dump());
        if (sweep) (void)runSweep(job, sweepOptions, context);
    });
    if (jsonOut) std::printf("wrote %s\n", jsonOut->c_str());
    if (saveFrames) std::printf("wrote %zu files in %s\n", frameFiles.size(), saveFrames->c_str());
    if (sweep)
        std::printf("wrote %s, %s, %s\n", sweepTargets.outText.c_str(), sweepTargets.outJson.c_str(),
                    sweepTargets.outSvg.c_str());
    return 0;
}

} // namespace vcnav::cli
