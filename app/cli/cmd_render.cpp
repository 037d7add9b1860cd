// vcnav-cli render: one frame to PNG (DESIGN.md sec. 6). With --path and --mode leap the path
// is flown from frame 0 to K and frame K written, because LEAP needs its history.
#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/volume_source.hpp"

#include "vcnav/engine/renderer.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/json_files.hpp"
#include "vcnav/io/volume_io.hpp"

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <optional>

namespace vcnav::cli {

namespace {

const char* kUsage =
    "usage: vcnav-cli render VOLUME (--path P.json --frame K | --eye x,y,z --forward x,y,z --up x,y,z)\n"
    "          [--size WxH] [--fov DEG] [--mode prc|dfb|leap|oracle] [--step MM] [--tf TF.json]\n"
    "          [--threads N] [--series UID] -o OUT.png [--depth-out DEPTH.mha]\n"
    "\n"
    "Renders one frame of VOLUME (world coordinates, mm) with the CPU ray caster. VOLUME is a\n"
    "volume file, a DICOM folder or a phantom (phantom:pipe, phantom:colon[:scale=S],\n"
    "phantom:floating); --path phantom uses a phantom's own flight path.\n"
    "  --path, --frame   camera of frame K of a path file (its fov_deg unless --fov is given);\n"
    "                    with --mode leap the path is flown from frame 0 to K\n"
    "  --eye, --forward, --up   an explicit camera (world mm)\n"
    "  --size WxH        image size (default 256x256)\n"
    "  --fov DEG         vertical field of view, 1..179 (default: the path's, else 90)\n"
    "  --mode M          prc (every sample), dfb (distance jumping), leap (the paper's\n"
    "                    space leaping), oracle (timing bound); all give PRC's image (leap up\n"
    "                    to its approximations). Default prc\n"
    "  --step MM         sample spacing along rays (default 0.5)\n"
    "  --tf TF.json      transfer function (default: the colon preset)\n"
    "  --threads N       worker threads (default: all)\n"
    "  --depth-out F     first-hit depth map (float32 .mha, mm; -1 where nothing is hit)\n"
    "Prints the frame's time and statistics on stdout.\n";

CameraPose poseFromVectors(const Args& a) {
    const auto e = a.vec3("--eye"), f = a.vec3("--forward"), u = a.vec3("--up");
    CameraPose p;
    p.eye = {e[0], e[1], e[2]};
    p.forward = {f[0], f[1], f[2]};
    p.up = {u[0], u[1], u[2]};
    // (Exactly zero: the length of a tiny vector underflows, and its direction is still one.)
    if (p.forward == glm::dvec3(0.0)) throw UsageError("--forward must not be the zero vector");
    if (p.up == glm::dvec3(0.0)) throw UsageError("--up must not be the zero vector");
    return p;
}

} // namespace

int cmdRender(const ArgList& argv) {
    OptionSpec spec;
    spec.valued = {"--path", "--frame", "--eye", "--forward", "--up", "--size", "--fov", "--mode",
                   "--step", "--tf",   "--threads", "-o", "--depth-out", "--series"};
    const Args a(argv, spec);
    if (a.help()) {
        std::fputs(kUsage, stdout);
        return 0;
    }
    a.expectPositional(1, "VOLUME");
    const bool byPath = a.has("--path");
    const bool byVectors = a.has("--eye") || a.has("--forward") || a.has("--up");
    if (byPath == byVectors) throw UsageError("give either --path P.json --frame K or --eye, --forward and --up");
    if (byPath && !a.has("--frame")) throw UsageError("--path needs --frame K");
    if (!byPath && a.has("--frame")) throw UsageError("--frame needs --path");
    if (byVectors && !(a.has("--eye") && a.has("--forward") && a.has("--up")))
        throw UsageError("an explicit camera needs all of --eye, --forward and --up");
    // Outputs are checked before the work and put in place together at the end (DESIGN.md sec. 6).
    io::OutputTransaction outputs;
    const auto pngOut = outputs.stageFile(requireExtension("-o", a.required("-o"), ".png"), "-o");
    std::optional<std::filesystem::path> depthOut;
    if (auto d = a.value("--depth-out"))
        depthOut = outputs.stageFile(requireExtension("--depth-out", *d, ".mha"), "--depth-out");
    // An output that is one of the files read would replace it.
    if (!isPhantomSpec(a.positional()[0])) outputs.addInput(a.positional()[0], "the volume");
    if (auto p = a.value("--path"); p && *p != "phantom") outputs.addInput(*p, "the --path file");
    if (auto t = a.value("--tf")) outputs.addInput(*t, "the --tf file");

    const auto size = a.size("--size", {256, 256});
    if (size[0] <= 0 || size[1] <= 0 || size[0] > 16384 || size[1] > 16384)
        throw UsageError("--size must be between 1x1 and 16384x16384");
    RenderSettings s;
    s.mode = a.has("--mode") ? parseRenderMode(*a.value("--mode")) : RenderMode::PRC;
    s.stepMm = a.number("--step", 0.5);
    if (!(std::isfinite(s.stepMm) && s.stepMm >= 1e-3 && s.stepMm <= 100.0))
        throw UsageError("--step must be between 0.001 and 100 mm");
    s.threads = a.integer("--threads", 0);
    if (s.threads < 0 || s.threads > 1024) throw UsageError("--threads must be between 0 and 1024");

    // Everything the user gave is checked before the (slow) volume load.
    Path path;
    int frame = 0;
    CameraPose pose;
    std::optional<VolumeSource> src;
    refuseSeriesOfPhantom(a.positional()[0], a.has("--series")); // before a --path phantom is built
    if (byPath) {
        if (*a.value("--path") == "phantom") {
            if (!isPhantomSpec(a.positional()[0])) throw UsageError("--path phantom needs a phantom: VOLUME");
            src = loadVolumeSource(a.positional()[0]);
            if (!src->path) throw UsageError("this phantom has no flight path");
            path = *src->path;
        } else {
            path = io::readPath(*a.value("--path"));
        }
        frame = a.integer("--frame", 0);
        if (path.frames.empty()) throw UsageError("the path has no frames");
        if (frame < 0 || frame >= static_cast<int>(path.frames.size()))
            throw UsageError("--frame " + std::to_string(frame) + " is outside the path's frames 0.." +
                             std::to_string(path.frames.size() - 1));
        pose = path.frames[static_cast<std::size_t>(frame)].pose;
    } else {
        pose = poseFromVectors(a);
    }
    // --fov 1..179; a path's own fov_deg as its reader allows it, (0, 180), as bench takes it.
    const double fov = a.number("--fov", byPath ? path.fovDeg : 90.0);
    if (a.has("--fov") && !(fov >= 1.0 && fov <= 179.0)) throw UsageError("--fov must be between 1 and 179 degrees");
    TransferFunction tf = a.has("--tf") ? io::readTransferFunction(*a.value("--tf")) : TransferFunction::colonDefault();
    tf.validate();

    Volume loaded;
    if (src) {
        loaded = std::move(src->volume);
    } else {
        io::LoadOptions lo;
        if (auto uid = a.value("--series")) lo.seriesUid = *uid;
        loaded = std::move(loadVolumeOrPhantom(a.positional()[0], lo).volume);
    }
    struct {
        const Volume& volume;
    } lv{loaded};
    const auto t0 = std::chrono::steady_clock::now();
    const FloatField dist = computeRenderDistance(lv.volume, tf);
    const double prepMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t0).count();
    const auto t1 = std::chrono::steady_clock::now();
    Renderer renderer(Scene{&lv.volume, &dist, tf});
    const double setupMs = std::chrono::duration<double, std::milli>(std::chrono::steady_clock::now() - t1).count();

    ViewParams view;
    view.width = size[0];
    view.height = size[1];
    view.fovDeg = fov;
    Frame f;
    if (byPath && s.mode == RenderMode::LEAP) {
        for (int k = 0; k < frame; ++k) {
            view.pose = path.frames[static_cast<std::size_t>(k)].pose;
            renderer.render(view, s, f);
        }
    }
    view.pose = pose;
    renderer.render(view, s, f);

    outputs.write([&] {
        io::writePng(pngOut, f.rgba, f.width, f.height);
        if (depthOut) io::writeMha2D(*depthOut, f.depth, f.width, f.height);
    });
    std::size_t hits = 0;
    for (float d : f.depth) hits += d >= 0.0f;
    const double rays = static_cast<double>(std::max<std::uint64_t>(1, f.stats.rays));
    std::printf("mode %s  %dx%d  fov %.1f  step %.3f mm  threads %d\n", toString(s.mode), f.width, f.height, fov,
                s.stepMm, s.threads);
    std::printf("frame %.2f ms  (render field %.0f ms and renderer setup %.0f ms, once per volume and transfer "
                "function)\n",
                f.stats.renderMs, prepMs, setupMs);
    std::printf("samples/ray %.2f  shaded/ray %.2f  jumps/ray %.2f  hit pixels %zu of %zu\n",
                static_cast<double>(f.stats.samples) / rays, static_cast<double>(f.stats.shadedSamples) / rays,
                static_cast<double>(f.stats.jumps) / rays, hits, f.depth.size());
    if (s.mode == RenderMode::LEAP)
        std::printf("leap: fell back %s  reprojected cells %llu  hole pixels %llu  new-object pixels %llu\n",
                    f.stats.leapFellBack ? "yes" : "no", static_cast<unsigned long long>(f.stats.reprojectedCells),
                    static_cast<unsigned long long>(f.stats.holePixels),
                    static_cast<unsigned long long>(f.stats.newObjectPixels));
    return 0;
}

} // namespace vcnav::cli
