#include "cli/volume_source.hpp"

#include "cli/args.hpp"
#include "vcnav/engine/patient_position.hpp"
#include "vcnav/engine/phantom.hpp"
#include "vcnav/io/volume_io.hpp"

#include <cmath>
#include <sstream>

namespace vcnav::cli {

bool isPhantomSpec(const std::string& spec) { return spec.rfind("phantom:", 0) == 0; }

namespace {

struct PhantomSpec {
    std::string name;
    std::vector<std::pair<std::string, std::string>> options;
};

PhantomSpec parseSpec(const std::string& spec) {
    PhantomSpec out;
    std::string rest = spec.substr(8);
    const auto colon = rest.find(':');
    out.name = rest.substr(0, colon);
    if (colon != std::string::npos) {
        std::stringstream ss(rest.substr(colon + 1));
        std::string item;
        while (std::getline(ss, item, ',')) {
            const auto eq = item.find('=');
            if (eq == std::string::npos || eq == 0)
                throw UsageError("phantom option '" + item + "' must be key=value (in '" + spec + "')");
            out.options.emplace_back(item.substr(0, eq), item.substr(eq + 1));
        }
    }
    return out;
}

bool parseBool(const std::string& v, const std::string& what) {
    if (v == "1" || v == "true" || v == "on" || v == "yes") return true;
    if (v == "0" || v == "false" || v == "off" || v == "no") return false;
    throw UsageError(what + ": expected 0 or 1, got '" + v + "'");
}

std::uint64_t parseSeed(const std::string& v) {
    const int s = parseInt(v, "phantom seed");
    if (s < 0) throw UsageError("phantom seed must be >= 0, got '" + v + "'");
    return static_cast<std::uint64_t>(s);
}

double parseScale(const std::string& v, const std::string& what) {
    const double s = parseNumber(v, what);
    if (!(s >= 0.1 && s <= 4.0)) throw UsageError(what + " must be in [0.1, 4], got '" + v + "'");
    return s;
}

} // namespace

VolumeSource loadVolumeSource(const std::string& spec) {
    VolumeSource out;
    if (!isPhantomSpec(spec)) {
        io::LoadedVolume loaded = io::loadVolume(spec);
        out.volume = std::move(loaded.volume);
        out.description = loaded.source + " (" + loaded.format + ")";
        out.notes = loaded.notes;
        out.patientPosition = loaded.patientPosition;
        return out;
    }
    const PhantomSpec ps = parseSpec(spec);
    Phantom ph;
    if (ps.name == "pipe") {
        PipePhantomOptions o;
        for (const auto& [k, v] : ps.options) {
            if (k == "seed") o.seed = parseSeed(v);
            else if (k == "scale") o.scale = parseScale(v, "phantom:pipe scale");
            else if (k == "noise") o.noise = parseBool(v, "phantom:pipe noise");
            else throw UsageError("phantom:pipe has no option '" + k + "' (seed, scale, noise)");
        }
        ph = makePipePhantom(o);
    } else if (ps.name == "floating") {
        std::uint64_t seed = 1;
        for (const auto& [k, v] : ps.options) {
            if (k == "seed") seed = parseSeed(v);
            else throw UsageError("phantom:floating has no option '" + k + "' (only seed)");
        }
        ph = makeFloatingObjectsPhantom(seed);
    } else if (ps.name == "colon") {
        ColonPhantomOptions o;
        for (const auto& [k, v] : ps.options) {
            if (k == "seed") o.seed = parseSeed(v);
            else if (k == "scale") o.scale = parseScale(v, "phantom:colon scale");
            else if (k == "anisotropic") o.anisotropic = parseBool(v, "phantom:colon anisotropic");
            else if (k == "tagged") o.taggedFluid = parseBool(v, "phantom:colon tagged");
            else if (k == "prone") o.prone = parseBool(v, "phantom:colon prone");
            else if (k == "noise") o.noise = parseBool(v, "phantom:colon noise");
            else
                throw UsageError("phantom:colon has no option '" + k +
                                 "' (seed, scale, anisotropic, tagged, prone, noise)");
        }
        ph = makeColonPhantom(o);
    } else {
        throw UsageError("unknown phantom '" + ps.name + "' (phantom:pipe, phantom:colon or phantom:floating)");
    }
    out.volume = std::move(ph.volume);
    out.path = std::move(ph.path);
    out.description = spec;
    out.patientPosition = ph.patientPosition;
    if (!ph.description.empty()) out.notes.push_back(ph.description);
    return out;
}

PositionChoice positionForPreprocess(const std::optional<std::string>& option, const std::string& own) {
    const auto choice =
        choosePatientPosition(option ? std::optional<std::string_view>(*option) : std::nullopt, own);
    if (!choice) throw UsageError("--position: '" + *option + "' is not a patient position (" + patientPositionNames() + ")");
    return *choice;
}

std::string positionSourceText(const PositionChoice& choice, const std::string& own) {
    switch (choice.source) {
    case PositionSource::Given: return "--position";
    case PositionSource::FromVolume: return "the volume";
    case PositionSource::Default: break;
    }
    return own.empty() ? "default: none in the volume" : "default: the volume's " + own + " is not known here";
}

void refuseSeriesOfPhantom(const std::string& spec, bool seriesGiven) {
    if (seriesGiven && isPhantomSpec(spec))
        throw UsageError("--series picks a series of a DICOM folder; a phantom has none");
}

io::LoadedVolume loadVolumeOrPhantom(const std::string& spec, const io::LoadOptions& options) {
    if (!isPhantomSpec(spec)) return io::loadVolume(spec, options);
    refuseSeriesOfPhantom(spec, options.seriesUid.has_value());
    VolumeSource src = loadVolumeSource(spec);
    io::LoadedVolume l;
    l.volume = std::move(src.volume);
    l.source = spec;
    l.format = "phantom";
    l.notes = std::move(src.notes);
    l.patientPosition = std::move(src.patientPosition);
    return l;
}

} // namespace vcnav::cli
