// vcnav-cli fly (DESIGN.md sec. 6): the physically based camera on autopilot along the
// centerline, from one end to the other, recorded as a path file.
#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/volume_source.hpp"
#include "vcnav/camera/camera.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/json_files.hpp"
#include "vcnav/io/volume_io.hpp"

#include "vcnav/engine/preprocess.hpp"

#include <cstdio>
#include <filesystem>
#include <optional>

namespace vcnav::cli {

namespace {

const char* kUsage =
    "usage: vcnav-cli fly VOLUME -o PATH.json [--direction antegrade|retrograde] [--speed MM_PER_S]\n"
    "                     [--fps N] [--continue-segments]\n"
    "\n"
    "Flies the physically based camera on autopilot along the colon's centerline from one end to\n"
    "the other and records every frame's pose as a path file, written atomically at the end. While\n"
    "flying, at least once per second of flight, the recording so far is written atomically to\n"
    "PATH.json.partial (removed on success), so an interrupted or failed run keeps what it flew\n"
    "there and leaves an earlier PATH.json as it was. The eye never comes closer than two voxel\n"
    "widths to the wall; where the lumen is too narrow (a collapsed segment) the flight stops and\n"
    "says where, or with --continue-segments jumps to the next segment and flies on.\n"
    "\n"
    "  VOLUME               a CT volume (DICOM folder, .mha, .nrrd, .nii, raw+json), a built-in\n"
    "                       phantom (phantom:colon[:scale=S,...], phantom:pipe, ...), or a folder\n"
    "                       written by 'vcnav-cli preprocess' (lumen.mha and centerline.json)\n"
    "  -o PATH.json         the recorded flight (DESIGN.md sec. 5 path file)\n"
    "  --direction D        antegrade (along the centerline's order, rectum to cecum; default)\n"
    "                       or retrograde\n"
    "  --speed MM_PER_S     autopilot speed, 1..150 (default 20)\n"
    "  --fps N              recorded frames per second (default 30, at most 1000)\n"
    "  --continue-segments  jump over collapsed segments instead of stopping\n";

struct Inputs {
    Mask lumen;
    Path centerline;
    std::optional<FloatField> navDistance;
};

// The files of a preprocess folder that fly reads.
constexpr const char* kPreprocessed[] = {"lumen.mha", "centerline.json"};

// A folder that holds either of the files fly reads is taken for a preprocess folder (and then
// must hold both), not for a DICOM folder.
bool isPreprocessFolder(const std::filesystem::path& in) {
    namespace fs = std::filesystem;
    std::error_code ec;
    if (!fs::is_directory(in, ec)) return false;
    for (const char* name : kPreprocessed)
        if (fs::exists(in / name, ec)) return true;
    return false;
}

Inputs loadInputs(const std::filesystem::path& in) {
    namespace fs = std::filesystem;
    Inputs r;
    if (isPreprocessFolder(in)) {
        for (const char* name : kPreprocessed)
            if (!fs::exists(in / name))
                throw InputError(in.string() + ": a preprocess folder without " + name +
                                 " (run vcnav-cli preprocess again, or fly the volume itself)");
        const io::LoadedVolume lv = io::loadVolume(in / "lumen.mha");
        r.lumen = Mask(lv.volume.grid(), 0);
        for (std::size_t i = 0; i < r.lumen.size(); ++i) r.lumen.values()[i] = lv.volume.values()[i] != 0 ? 1 : 0;
        r.centerline = io::readPath(in / "centerline.json");
        return r;
    }
    const VolumeSource src = loadVolumeSource(in.string());
    // The cleansing's up from the volume's own patient position (a DICOM series, a phantom),
    // else supine; preprocess --position, and flying its folder, covers files without one.
    PreprocessOptions options;
    options.segmentation.upWorld = positionForPreprocess(std::nullopt, src.patientPosition).up;
    PreprocessResult pre = preprocess(src.volume, options);
    if (pre.centerline.frames.empty()) {
        // fly has no --seed: the seed goes to preprocess, whose folder fly then reads.
        std::string why = whyNoCenterline(pre);
        const std::string seed = "give a --seed in the lumen";
        if (const auto at = why.find(seed); at != std::string::npos)
            why.replace(at, seed.size(), "run vcnav-cli preprocess with a --seed in the lumen and fly its folder");
        throw InputError(in.string() + ": " + why);
    }
    r.lumen = std::move(pre.lumen);
    r.centerline = std::move(pre.centerline);
    r.navDistance = std::move(pre.navDistance);
    return r;
}

} // namespace

int cmdFly(const ArgList& argv) {
    OptionSpec spec;
    spec.valued = {"-o", "--direction", "--speed", "--fps"};
    spec.flags = {"--continue-segments"};
    const Args args(argv, spec);
    if (args.help()) {
        std::fputs(kUsage, stdout);
        return 0;
    }
    args.expectPositional(1, "VOLUME");
    const std::filesystem::path out = requireExtension("-o", args.required("-o"), ".json");
    // Checked before the flight; an output that is one of the files read would replace it.
    io::OutputTransaction outputs;
    const std::filesystem::path in0 = args.positional()[0];
    if (isPreprocessFolder(in0))
        for (const char* name : kPreprocessed) outputs.addInput(in0 / name, "the preprocess folder's");
    else if (!isPhantomSpec(in0.string()))
        outputs.addInput(in0, "the volume");
    const std::filesystem::path outStaged = outputs.stageFile(out, "-o");
    // The copies written while flying go to a recovery file beside out, so that a run that fails
    // (a full disk) or is killed leaves an earlier out as it was; out is written at the end.
    const std::filesystem::path recovery = out.string() + ".partial";
    camera::FlightOptions o;
    const std::string dir = args.value("--direction").value_or("antegrade");
    if (dir == "antegrade")
        o.direction = camera::Direction::Antegrade;
    else if (dir == "retrograde")
        o.direction = camera::Direction::Retrograde;
    else
        throw UsageError("--direction must be antegrade or retrograde, got '" + dir + "'");
    o.speed = args.number("--speed", 20.0);
    // At least 1 mm/s, as in the GUI: far below it the autopilot's stall rule (less than 0.05
    // voxel of progress in a second) stops the flight with a false "no progress possible", and
    // a flight of a metre would take days of simulated time.
    if (!(o.speed >= 1.0) || o.speed > o.params.maxSpeed)
        throw UsageError("--speed must be between 1 and " + std::to_string(static_cast<int>(o.params.maxSpeed)) + " mm/s");
    o.fps = args.number("--fps", 30.0);
    if (!(o.fps > 0.0) || o.fps > 1000.0) throw UsageError("--fps must be in (0, 1000]");
    o.continueSegments = args.flag("--continue-segments");

    Inputs in = loadInputs(args.positional()[0]);
    if (in.centerline.frames.empty()) throw InputError("the centerline is empty: no lumen to fly through");
    // The preprocessed navigation field when it is a proper distance field, else one computed
    // from the lumen (ClearanceField checks the field and refuses one that is not).
    std::optional<camera::ClearanceField> field;
    if (in.navDistance) {
        try {
            field.emplace(std::move(*in.navDistance));
        } catch (const InputError&) {
            field.reset();
        }
    }
    if (!field) field.emplace(camera::ClearanceField::fromLumen(in.lumen));

    bool recovered = false; // this run has written a recovery copy
    camera::FlightReport rep;
    try {
        rep = camera::flyAutopilot(*field, in.centerline, o, [&](const Path& p) {
            io::writePath(recovery, p);
            recovered = true;
        });
        outputs.write([&] { io::writePath(outStaged, rep.path); });
    } catch (const InputError& e) {
        if (!recovered) throw;
        throw InputError(std::string(e.what()) + "; the last recovery copy of the flight is in " + recovery.string());
    }
    std::error_code ec;
    std::filesystem::remove(recovery, ec);

    std::printf("flew %.1f mm in %.1f s (%zu frames at %g fps, %s)\n", rep.lengthMm, rep.seconds,
                rep.path.frames.size(), o.fps, camera::toString(o.direction));
    if (field->requiredMin() < field->required()) // rectilinear: the voxel width is the local one
        std::printf("minimum clearance %.3f mm = %.3f voxel widths at its place (required 2 voxel widths: %.3f mm "
                    "where the voxels are narrowest, %.3f mm, to %.3f mm where they are widest, %.3f mm)\n",
                    rep.minClearanceMm, rep.minClearanceVoxels, field->requiredMin(), field->narrowestWidth(),
                    field->required(), field->voxelWidth());
    else
        std::printf("minimum clearance %.3f mm = %.3f voxel widths (required %.3f mm = 2 voxel widths of %.3f mm)\n",
                    rep.minClearanceMm, rep.minClearanceVoxels, field->required(), field->voxelWidth());
    for (const auto& s : rep.stops)
        if (o.continueSegments) std::printf("collapsed segment: %s\n", s.message.c_str());
    std::printf("%s\n", rep.finalMessage.c_str());
    std::printf("wrote %s\n", out.string().c_str());
    return 0; // stopping early at a collapsed segment is a result, not an error
}

} // namespace vcnav::cli
