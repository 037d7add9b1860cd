// vcnav-cli phantom pipe|colon|floating -o OUT: the procedural phantoms of engine/phantom.hpp,
// written as .mha or as a DICOM series, with their flight path (and optionally the true lumen).
#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "vcnav/engine/phantom.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/json_files.hpp"
#include "vcnav/io/volume_io.hpp"

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cstdio>
#include <cstdlib>
#include <filesystem>
#include <optional>
#include <string>

namespace vcnav::cli {
namespace {

namespace fs = std::filesystem;

const char* kUsage =
    "usage: vcnav-cli phantom pipe|colon|floating -o OUT [options]\n"
    "  pipe      the paper's phantom (sec. 6): 512x512x107 cubic 0.5 mm voxels, a plastic pipe of "
    "20 mm\n"
    "            inner radius bent along a quarter circle of 160 mm radius, eight rubber objects\n"
    "            (simulated polyps and blocks) on its inner wall\n"
    "  colon     a 758 mm colon (rectum to caecum) with haustral folds, 8 polyps (3-10 mm), "
    "radius\n"
    "            14-25 mm, in a body of fat and soft tissue, air outside; 301x251x351 voxels of 1 "
    "mm\n"
    "  floating  a straight tube with six objects floating inside and a flight that steps "
    "backward\n"
    "            past them while looking forward (objects enter the view from behind); "
    "101x101x201, 1 mm\n"
    "options:\n"
    "  -o OUT             OUT.mha (MetaImage) or a folder for a DICOM series (created; must be "
    "empty)\n"
    "  --format mha|dicom default: mha when OUT ends in .mha, otherwise dicom\n"
    "  --seed N           random seed, 0 .. 18446744073709551615 (default 1): noise; colon: also "
    "the\n"
    "                     folds and polyps\n"
    "  --path-out P.json  the flight path (default: OUT without .mha + .path.json, or "
    "OUT/path.json)\n"
    "  --no-path          do not write the flight path\n"
    "  --lumen-out L.mha  also write the true lumen mask (uint8, 1 = lumen)\n"
    "  --no-noise         no CT noise (pipe, colon)\n"
    "  --scale S          spacing divided by S, same anatomy (pipe 0.2..2, colon 0.3..2)\n"
    "  --anisotropic      colon: 0.7 x 0.7 x 1.0 mm voxels instead of 1 mm\n"
    "  --fluid            colon: pools of tagged fluid (+550 HU) at the posterior side (supine)\n"
    "  --prone            colon: the patient lies prone, the pools at the anterior side; a DICOM\n"
    "                     series says so (Patient Position HFP), a .mha cannot: preprocess it with\n"
    "                     --position prone\n";

std::uint64_t parseSeed(const std::string& text) {
    if (text.empty() || text.size() > 20 ||
        !std::all_of(text.begin(), text.end(), [](unsigned char c) { return std::isdigit(c); }))
        throw UsageError("--seed: '" + text + "' is not a non-negative integer");
    errno = 0;
    char* end = nullptr;
    const unsigned long long v = std::strtoull(text.c_str(), &end, 10);
    if (errno == ERANGE || end != text.c_str() + text.size())
        throw UsageError("--seed: '" + text + "' is larger than 18446744073709551615");
    return static_cast<std::uint64_t>(v);
}

std::string lower(std::string s) {
    for (char& c : s)
        c = static_cast<char>(std::tolower(static_cast<unsigned char>(c)));
    return s;
}

} // namespace

int cmdPhantom(const ArgList& argv) {
    OptionSpec spec;
    spec.valued = {"-o", "--format", "--seed", "--path-out", "--lumen-out", "--scale"};
    spec.flags = {"--no-path", "--no-noise", "--anisotropic", "--fluid", "--prone"};
    const Args args(argv, spec);
    if (args.help()) {
        std::fputs(kUsage, stdout);
        return 0;
    }
    args.expectPositional(1, "one phantom kind: pipe, colon or floating");
    const std::string kind = args.positional()[0];
    if (kind != "pipe" && kind != "colon" && kind != "floating")
        throw UsageError("unknown phantom '" + kind + "' (expected pipe, colon or floating)");
    const fs::path out = args.required("-o");
    if (out.empty()) throw UsageError("-o: the output path is empty");

    // Output format.
    const std::string ext = lower(out.extension().string());
    std::string format;
    if (auto f = args.value("--format")) {
        format = *f;
        if (format != "mha" && format != "dicom")
            throw UsageError("--format: expected mha or dicom, got '" + format + "'");
    } else {
        static const char* kOtherVolumeExts[] = {".mhd", ".nrrd", ".nhdr", ".nii", ".gz",
                                                 ".raw", ".dcm",  ".png",  ".json"};
        for (const char* e : kOtherVolumeExts)
            if (ext == e)
                throw UsageError("-o " + out.string() +
                                 ": phantoms are written as .mha or as a DICOM folder");
        format = ext == ".mha" ? "mha" : "dicom";
    }
    std::error_code ec;
    if (format == "mha" && ext != ".mha")
        throw UsageError("-o " + out.string() + ": --format mha needs a file name ending in .mha");
    if (format == "dicom") {
        if (ext == ".mha")
            throw UsageError("-o " + out.string() +
                             ": a DICOM series is written to a folder, not a .mha file");
        if (fs::exists(out, ec) && !fs::is_directory(out, ec))
            throw UsageError("-o " + out.string() + ": exists and is not a folder");
        if (fs::is_directory(out, ec) && !fs::is_empty(out, ec))
            throw UsageError(
                "-o " + out.string() +
                ": the folder is not empty (a DICOM series needs a folder of its own)");
    }

    // Options that belong to some phantoms only.
    auto only = [&](const char* opt, bool allowed, const char* which) {
        if (!allowed && (args.has(opt) || args.flag(opt)))
            throw UsageError(std::string(opt) + " applies to the " + which + " only");
    };
    only("--anisotropic", kind == "colon", "colon phantom");
    only("--fluid", kind == "colon", "colon phantom");
    only("--prone", kind == "colon", "colon phantom");
    only("--scale", kind != "floating", "pipe and colon phantoms");
    only("--no-noise", kind != "floating", "pipe and colon phantoms");
    if (args.has("--path-out") && args.flag("--no-path"))
        throw UsageError("--path-out and --no-path contradict each other");

    // Fail before the (seconds long) generation when a file cannot go where it is asked to; all
    // outputs are put in place together once all are written (DESIGN.md sec. 6).
    io::OutputTransaction outputs;
    const fs::path volumeOut = format == "mha" ? outputs.stageFile(out, "-o") : outputs.stageFolder(out, "-o");
    std::optional<fs::path> lumenOut, pathTarget, pathOut;
    if (auto l = args.value("--lumen-out"))
        lumenOut = outputs.stageFile(requireExtension("--lumen-out", *l, ".mha"), "--lumen-out");
    if (!args.flag("--no-path")) {
        if (auto p = args.value("--path-out"))
            pathTarget = requireExtension("--path-out", *p, ".json");
        else if (format == "mha")
            pathTarget = fs::path(out).replace_extension("").string() + ".path.json";
        else
            pathTarget = out / "path.json";
        pathOut = outputs.stageFile(*pathTarget, "--path-out");
    }

    const std::uint64_t seed = args.has("--seed") ? parseSeed(*args.value("--seed")) : 1;
    const double scale = args.number("--scale", 1.0);

    Phantom ph;
    if (kind == "pipe") {
        PipePhantomOptions o;
        o.seed = seed;
        o.scale = scale;
        o.noise = !args.flag("--no-noise");
        ph = makePipePhantom(o);
    } else if (kind == "colon") {
        ColonPhantomOptions o;
        o.seed = seed;
        o.scale = scale;
        o.noise = !args.flag("--no-noise");
        o.anisotropic = args.flag("--anisotropic");
        o.taggedFluid = args.flag("--fluid");
        o.prone = args.flag("--prone");
        ph = makeColonPhantom(o);
    } else {
        ph = makeFloatingObjectsPhantom(seed);
    }
    std::printf("%s\n", ph.description.c_str());

    outputs.write([&] {
        if (format == "mha")
            io::writeMha(volumeOut, ph.volume);
        else
            io::writeDicomSeries(volumeOut, ph.volume, "vcnav " + kind + " phantom, seed " + std::to_string(seed),
                                 ph.patientPosition);
        if (lumenOut) io::writeMha(*lumenOut, ph.lumen);
        if (pathOut) io::writePath(*pathOut, ph.path);
    });
    std::printf("volume: %s (%s)\n", out.string().c_str(), format == "mha" ? "MetaImage" : "DICOM series");
    if (format == "mha" && ph.patientPosition != "HFS")
        std::printf("note: a .mha keeps no patient position: preprocess it with --position %s\n", ph.patientPosition.c_str());
    if (lumenOut) std::printf("lumen: %s\n", args.value("--lumen-out")->c_str());
    if (pathOut) std::printf("path: %s (%zu frames)\n", pathTarget->string().c_str(), ph.path.frames.size());
    return 0;
}

} // namespace vcnav::cli
