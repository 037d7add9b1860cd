// vcnav-cli preprocess VOLUME -o DIR [--seed x,y,z]... [--tf TF.json] [--no-cleansing]
// (DESIGN.md sec. 6): lumen, empty mask, render distance field, centerline and a report.
#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/volume_source.hpp"
#include "cli/json_out.hpp"
#include "vcnav/engine/preprocess.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/json_files.hpp"
#include "vcnav/io/volume_io.hpp"

#include <sys/resource.h>

#include <chrono>
#include <cmath>
#include <cstdio>
#include <filesystem>
#include <sstream>

namespace vcnav::cli {
namespace {

const char* kUsage =
    "usage: vcnav-cli preprocess VOLUME -o DIR [--seed x,y,z]... [--tf TF.json] [--no-cleansing]\n"
    "                            [--position P]\n"
    "  Segments the air-filled lumen (with electronic cleansing of tagged fluid unless\n"
    "  --no-cleansing), computes the exact distance fields and the centerline, and writes\n"
    "  DIR/lumen.mha (uint8, 1 = lumen), DIR/empty.mha (uint8, 1 = voxel the renderer may skip),\n"
    "  DIR/distance.mha (float32 mm to the nearest non-empty voxel), DIR/centerline.json (path\n"
    "  file) and DIR/report.json (timings per stage, peak memory, lumen volume, centerline).\n"
    "  VOLUME         a CT volume (DICOM folder, .mha, .nrrd, .nii, raw+json) or a built-in\n"
    "                 phantom (phantom:colon[:scale=S,...], phantom:pipe, phantom:floating)\n"
    "  --seed x,y,z   world point (LPS mm) in the lumen; repeat to keep several components in\n"
    "                 that order (default: automatic, the colon's air components)\n"
    "  --tf TF.json   transfer function that defines the empty voxels (default: colon preset)\n"
    "  --no-cleansing no electronic cleansing: tagged fluid stays as it is (tissue to the\n"
    "                 segmentation), for studies without oral contrast\n"
    "  --position P   how the patient lay, for the cleansing (tagged fluid lies below the air):\n"
    "                 supine, prone, decubitus-right, decubitus-left or a DICOM code (HFS, FFS,\n"
    "                 HFP, FFP, HFDR, FFDR, HFDL, FFDL); default: the DICOM series' Patient\n"
    "                 Position, else supine (NIfTI, MetaImage, NRRD and raw files have none)\n";

std::string num(double v) {
    if (!std::isfinite(v)) return "null";
    std::ostringstream s;
    s.precision(10);
    s << v;
    return s.str();
}

std::string vec(glm::dvec3 v) { return "[" + num(v.x) + ", " + num(v.y) + ", " + num(v.z) + "]"; }

std::size_t peakRss() {
    rusage u{};
    return getrusage(RUSAGE_SELF, &u) == 0 ? static_cast<std::size_t>(u.ru_maxrss) * 1024u : 0;
}

} // namespace

int cmdPreprocess(const ArgList& argv) {
    const Args args(argv, OptionSpec{{"-o", "--seed", "--tf", "--position"}, {"--no-cleansing"}});
    if (args.help()) {
        std::fputs(kUsage, stdout);
        return 0;
    }
    args.expectPositional(1, "one VOLUME (a file or a DICOM folder)");
    const std::filesystem::path outDir = args.required("-o");
    PreprocessOptions opts;
    for (const std::string& s : args.values("--seed")) {
        const auto v = parseVec3(s, "--seed");
        opts.seedsWorld.emplace_back(v[0], v[1], v[2]);
    }
    opts.cleansing = !args.flag("--no-cleansing");
    // Checked before anything is read or staged (a misspelt position is a usage error).
    if (const auto p = args.value("--position")) (void)positionForPreprocess(p, "");
    // Keep only what is written: empty.mha is read back from the render field below (exact), and
    // the navigation field is not written (the report gives its box). Together with the render
    // field built without a mask buffer, this keeps the peak under 4x the int16 volume.
    opts.keepEmptyMask = false;
    opts.keepNavigationField = false;
    if (const auto tf = args.value("--tf")) opts.tf = io::readTransferFunction(*tf);
    // The five files are written under temporary names and put in place together at the end:
    // a failure (a full disk) leaves DIR as it was. A new DIR is written whole beside it and
    // renamed; in an existing one the files are replaced and other files kept.
    io::OutputTransaction outputs;
    if (!isPhantomSpec(args.positional()[0])) // `preprocess pp/lumen.mha -o pp` would replace it
        outputs.addInput(args.positional()[0], "the volume");
    if (const auto tf = args.value("--tf")) outputs.addInput(*tf, "the --tf file");
    outputs.stageOutputFolder(outDir, "-o");
    const auto output = [&](const char* name) { return outputs.stageFile(outDir / name, "-o"); };
    const std::filesystem::path lumenOut = output("lumen.mha"), emptyOut = output("empty.mha"),
                                distanceOut = output("distance.mha"), centerlineOut = output("centerline.json"),
                                reportOut = output("report.json");

    using Clock = std::chrono::steady_clock;
    const auto t0 = Clock::now();
    io::LoadedVolume loaded = loadVolumeOrPhantom(args.positional()[0]);
    const double loadS = std::chrono::duration<double>(Clock::now() - t0).count();
    const Grid grid = loaded.volume.grid();
    const std::size_t int16Bytes = loaded.volume.size() * sizeof(std::int16_t);
    const PositionChoice position = positionForPreprocess(args.value("--position"), loaded.patientPosition);
    opts.segmentation.upWorld = position.up;

    PreprocessResult r = preprocess(std::move(loaded.volume), opts);
    // Without a lumen there is no centerline, and a path file without frames is one that fly,
    // render and bench refuse: an error here, with nothing written, says so where it arises.
    if (r.centerline.frames.empty())
        throw InputError(loaded.source + ": " + whyNoCenterline(r));

    double stagesS = 0.0;
    std::size_t peak = 0;
    outputs.write([&] {
        const auto tw = Clock::now();
        io::writeMha(lumenOut, r.lumen);
        // Written and not needed again (the report uses the lumen's volume, not the mask): freeing it
        // makes room for the empty mask, so writing does not raise the peak above preprocess's.
        r.lumen = Mask();
        io::writeMha(emptyOut, emptyMaskFromRenderDistance(r.renderDistance));
        io::writeMha(distanceOut, r.renderDistance);
        io::writePath(centerlineOut, r.centerline);
        const double writeS = std::chrono::duration<double>(Clock::now() - tw).count();
        const double totalS = std::chrono::duration<double>(Clock::now() - t0).count();
        peak = peakRss();

        std::ostringstream j;
        j << "{\n  \"format\": \"vcnav-preprocess-report\",\n  \"version\": 1,\n";
        j << "  \"input\": " << jsonQuoted(loaded.source) << ",\n  \"input_format\": " << jsonQuoted(loaded.format) << ",\n";
        j << "  \"dims\": [" << grid.dim(0) << ", " << grid.dim(1) << ", " << grid.dim(2) << "],\n";
        j << "  \"spacing_mm\": " << vec(grid.spacingVec()) << ",\n  \"grid_kind\": " << jsonQuoted(toString(grid.kind())) << ",\n";
        j << "  \"cleansing\": " << (opts.cleansing ? "true" : "false") << ",\n";
        j << "  \"patient_position\": " << jsonQuoted(position.code) << ",\n  \"patient_position_from\": "
          << jsonQuoted(positionSourceText(position, loaded.patientPosition)) << ",\n  \"up_world\": " << vec(position.up) << ",\n";
        j << "  \"seeds\": [";
        for (std::size_t i = 0; i < opts.seedsWorld.size(); ++i) j << (i ? ", " : "") << vec(opts.seedsWorld[i]);
        j << "],\n  \"timings_s\": {\n    \"load\": " << num(loadS);
        for (const auto& t : r.timings) {
            j << ",\n    " << jsonQuoted(t.stage) << ": " << num(t.seconds);
            stagesS += t.seconds;
        }
        j << ",\n    \"write\": " << num(writeS) << "\n  },\n  \"cpu_s\": {";
        for (std::size_t i = 0; i < r.timings.size(); ++i)
            j << (i ? "," : "") << "\n    " << jsonQuoted(r.timings[i].stage) << ": " << num(r.timings[i].cpuSeconds);
        j << "\n  },\n";
        j << "  \"preprocess_s\": " << num(stagesS) << ",\n  \"total_s\": " << num(totalS) << ",\n";
        j << "  \"peak_memory_bytes\": " << peak << ",\n  \"peak_memory_bytes_preprocess\": " << r.peakMemoryBytes << ",\n";
        // The process's peak resident set at the end of each stage (the stage that raises it set the peak).
        j << "  \"peak_memory_bytes_after\": {";
        for (std::size_t i = 0; i < r.timings.size(); ++i)
            j << (i ? "," : "") << "\n    " << jsonQuoted(r.timings[i].stage) << ": " << r.timings[i].peakMemoryBytesAfter;
        j << "\n  },\n";
        j << "  \"int16_volume_bytes\": " << int16Bytes << ",\n";
        j << "  \"peak_memory_vs_int16_volume\": " << num(static_cast<double>(peak) / static_cast<double>(std::max<std::size_t>(1, int16Bytes))) << ",\n";
        j << "  \"lumen_volume_ml\": " << num(r.lumenVolumeMl) << ",\n  \"fluid_voxels\": " << r.fluidVoxels << ",\n";
        j << "  \"lumen_components\": " << r.lumenComponents << ",\n  \"components\": [";
        for (std::size_t i = 0; i < r.components.size(); ++i) {
            const auto& c = r.components[i];
            j << (i ? "," : "") << "\n    {\"order\": " << i + 1 << ", \"reason\": " << jsonQuoted(c.reason)
              << ", \"volume_ml\": " << num(c.volumeMl) << ", \"mean_air_hu\": " << num(c.meanAirHu)
              << ", \"centroid_world\": " << vec(c.centroidWorld) << "}";
        }
        j << (r.components.empty() ? "" : "\n  ") << "],\n";
        j << "  \"centerline_length_mm\": " << num(r.centerlineLengthMm) << ",\n";
        j << "  \"centerline_frames\": " << r.centerline.frames.size() << ",\n";
        j << "  \"centerline_min_clearance_voxels\": " << num(r.centerlineMinClearanceVoxels) << ",\n";
        j << "  \"navigation_box\": {\"offset\": [" << r.navOffset[0] << ", " << r.navOffset[1] << ", " << r.navOffset[2]
          << "], \"dims\": [" << r.navDims[0] << ", " << r.navDims[1] << ", " << r.navDims[2] << "]},\n";
        j << "  \"notes\": [";
        for (std::size_t i = 0; i < r.notes.size(); ++i) j << (i ? ", " : "") << jsonQuoted(r.notes[i]);
        j << "]\n}\n";
        io::writeFileAtomic(reportOut, j.str());
    });

    std::printf("lumen %.1f ml in %d component(s), centerline %.1f mm, preprocess %.2f s, peak memory %.0f MiB\n",
                r.lumenVolumeMl, r.lumenComponents, r.centerlineLengthMm, stagesS, static_cast<double>(peak) / (1 << 20));
    return 0;
}

} // namespace vcnav::cli
