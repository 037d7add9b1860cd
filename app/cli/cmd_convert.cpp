// vcnav-cli convert VOLUME -o OUT.mha [--series UID]: the volume exactly as loaded (HU, int16),
// with the exact coordinates of rectilinear axes in the MetaImage header (io/volume_io.hpp).
#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/volume_source.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/volume_io.hpp"

#include <cstdio>
#include <filesystem>
#include <string>

namespace vcnav::cli {

int cmdConvert(const ArgList& argv) {
    const Args args(argv, {{"-o", "--output", "--series"}, {}});
    if (args.help()) {
        std::fputs("usage: vcnav-cli convert VOLUME -o OUT.mha [--series UID]\n"
                   "  Writes VOLUME (a DICOM folder, .mha/.mhd, .nrrd/.nhdr, .nii/.nii.gz, raw + JSON sidecar)\n"
                   "  exactly as loaded: int16 HU on its grid, LPS geometry, atomically.\n"
                   "  --series UID  pick this series from a DICOM folder\n",
                   stdout);
        return 0;
    }
    args.expectPositional(1, "VOLUME");
    std::string out = args.value("-o").value_or(args.value("--output").value_or(""));
    if (out.empty()) throw UsageError("option -o OUT.mha is required (see --help)");
    if (out.size() < 4 || out.compare(out.size() - 4, 4, ".mha") != 0)
        throw UsageError("the output must be a .mha file: " + out);
    io::LoadOptions opt;
    opt.seriesUid = args.value("--series");
    io::OutputTransaction outputs;
    if (!isPhantomSpec(args.positional()[0])) outputs.addInput(args.positional()[0], "the volume");
    const std::filesystem::path staged = outputs.stageFile(out, "-o");
    const io::LoadedVolume l = loadVolumeOrPhantom(args.positional()[0], opt);
    outputs.write([&] { io::writeMha(staged, l.volume); });
    std::printf("wrote %s (%d x %d x %d, %s grid)\n", out.c_str(), l.volume.dims()[0], l.volume.dims()[1],
                l.volume.dims()[2], toString(l.volume.grid().kind()));
    // MetaImage has no field for it, and preprocess takes a file without one as supine.
    if (!l.patientPosition.empty() && !(l.format == "phantom" && l.patientPosition == "HFS"))
        std::printf("note: the .mha keeps no patient position (the series' is %s): give --position %s to preprocess or vcnav\n",
                    l.patientPosition.c_str(), l.patientPosition.c_str());
    return 0;
}

} // namespace vcnav::cli
