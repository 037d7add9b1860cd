// vcnav-cli info VOLUME [--series UID] [--json]: what loadVolume made of a file or folder.
#include "cli/args.hpp"
#include "cli/commands.hpp"
#include "cli/volume_source.hpp"
#include "vcnav/engine/patient_position.hpp"
#include "vcnav/io/volume_io.hpp"

#include <nlohmann/json.hpp>

#include <algorithm>
#include <charconv>
#include <cstdio>
#include <iostream>

namespace vcnav::cli {
namespace {

const char* kUsage =
    "usage: vcnav-cli info VOLUME [--series UID] [--json]\n"
    "  VOLUME: a DICOM folder, .mha/.mhd, .nrrd/.nhdr, .nii/.nii.gz, or raw data with a JSON sidecar.\n"
    "  Prints dims, grid kind, spacing (or the coordinates of rectilinear axes), origin and direction\n"
    "  (LPS mm; direction columns are the i, j, k axes), HU range, the DICOM series chosen and the\n"
    "  other series found.\n"
    "  --series UID  pick this series from a DICOM folder (default: the CT series with most slices)\n"
    "  --json        print one JSON object instead of text\n";

std::string num(double v) {
    char buf[64];
    const auto r = std::to_chars(buf, buf + sizeof buf, v + 0.0);
    return std::string(buf, r.ptr);
}

nlohmann::ordered_json seriesJson(const io::SeriesInfo& s) {
    return {{"uid", s.uid}, {"description", s.description}, {"modality", s.modality}, {"slices", s.slices}};
}
std::string seriesText(const io::SeriesInfo& s) {
    return (s.uid.empty() ? std::string("(no series UID)") : s.uid) + "  " + (s.modality.empty() ? "?" : s.modality) +
           ", " + std::to_string(s.slices) + " slices" + (s.description.empty() ? "" : ", \"" + s.description + "\"");
}

} // namespace

int cmdInfo(const ArgList& argv) {
    const Args args(argv, {{"--series"}, {"--json"}});
    if (args.help()) {
        std::fputs(kUsage, stdout);
        return 0;
    }
    args.expectPositional(1, "VOLUME");
    io::LoadOptions opt;
    opt.seriesUid = args.value("--series");
    const io::LoadedVolume l = loadVolumeOrPhantom(args.positional()[0], opt);
    const Grid& g = l.volume.grid();
    const auto [lo, hi] = std::minmax_element(l.volume.values().begin(), l.volume.values().end());
    static const char* axisName[3] = {"x", "y", "z"};

    if (args.flag("--json")) {
        nlohmann::ordered_json j;
        j["source"] = l.source;
        j["format"] = l.format;
        j["dims"] = {g.dim(0), g.dim(1), g.dim(2)};
        j["grid"] = toString(g.kind());
        j["spacing"] = {g.spacing(0), g.spacing(1), g.spacing(2)};
        nlohmann::ordered_json coords = nlohmann::ordered_json::object();
        for (int a = 0; a < 3; ++a)
            if (!g.axisUniform(a)) coords[axisName[a]] = g.coords(a);
        j["coordinates"] = coords;
        j["origin"] = {g.origin().x, g.origin().y, g.origin().z};
        nlohmann::ordered_json dir = nlohmann::ordered_json::array();
        for (int r = 0; r < 3; ++r) dir.push_back({g.direction()[0][r], g.direction()[1][r], g.direction()[2][r]});
        j["direction"] = dir;
        j["hu_range"] = {*lo, *hi};
        j["patient_position"] = l.patientPosition.empty() ? nlohmann::ordered_json(nullptr) : nlohmann::ordered_json(l.patientPosition);
        j["series"] = l.series ? seriesJson(*l.series) : nlohmann::ordered_json(nullptr);
        j["other_series"] = nlohmann::ordered_json::array();
        for (const auto& s : l.otherSeries) j["other_series"].push_back(seriesJson(s));
        j["notes"] = l.notes;
        // A file name that is not UTF-8 (Latin-1, say): its bytes as U+FFFD, the output valid JSON.
        std::cout << j.dump(2, ' ', false, nlohmann::ordered_json::error_handler_t::replace) << "\n";
        return 0;
    }
    std::cout << "source:    " << l.source << "\nformat:    " << l.format << "\n";
    if (l.series) std::cout << "series:    " << seriesText(*l.series) << "\n";
    if (l.format == "dicom") {
        std::cout << "other series: " << (l.otherSeries.empty() ? "none" : std::to_string(l.otherSeries.size())) << "\n";
        for (const auto& s : l.otherSeries) std::cout << "  " << seriesText(s) << "\n";
    }
    std::cout << "dims:      " << g.dim(0) << " x " << g.dim(1) << " x " << g.dim(2) << "\n";
    std::cout << "grid:      " << toString(g.kind()) << "\n";
    std::cout << "spacing:   " << num(g.spacing(0)) << " " << num(g.spacing(1)) << " " << num(g.spacing(2)) << " mm"
              << (g.kind() == GridKind::Rectilinear ? "  (mean gap on rectilinear axes)" : "") << "\n";
    for (int a = 0; a < 3; ++a) {
        if (g.axisUniform(a)) continue;
        std::cout << axisName[a] << " coordinates (mm, from the origin):";
        for (double c : g.coords(a)) std::cout << " " << num(c);
        std::cout << "\n";
    }
    std::cout << "origin:    " << num(g.origin().x) << " " << num(g.origin().y) << " " << num(g.origin().z)
              << " mm (LPS)\n";
    std::cout << "direction: (columns are the i, j, k axes)\n";
    for (int r = 0; r < 3; ++r)
        std::cout << "           " << num(g.direction()[0][r]) << " " << num(g.direction()[1][r]) << " "
                  << num(g.direction()[2][r]) << "\n";
    std::cout << "HU range:  " << *lo << " .. " << *hi << "\n";
    if (!l.patientPosition.empty()) {
        const std::string words = describePatientPosition(l.patientPosition);
        std::cout << "position:  " << l.patientPosition << (words.empty() ? " (not one vcnav knows: cleansing takes it as supine)" : " (" + words + ")") << "\n";
    }
    for (const auto& n : l.notes) std::cout << "note:      " << n << "\n";
    return 0;
}

} // namespace vcnav::cli
