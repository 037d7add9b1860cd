#pragma once
// The VOLUME argument of the rendering subcommands: a volume file or DICOM folder
// (io::loadVolume), or one of the built-in phantoms, which bring their own flight path:
//   phantom:pipe[:seed=N,scale=S,noise=0|1]
//   phantom:colon[:seed=N,scale=S,anisotropic=0|1,tagged=0|1,prone=0|1,noise=0|1]
//   phantom:floating[:seed=N]
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/patient_position.hpp"
#include "vcnav/engine/volume.hpp"
#include "vcnav/io/volume_io.hpp"

#include <glm/glm.hpp>

#include <optional>
#include <string>
#include <vector>

namespace vcnav::cli {

struct VolumeSource {
    Volume volume;
    std::optional<Path> path; // the phantom's own flight, if it is a phantom
    std::string description;  // what was loaded, for reports
    std::vector<std::string> notes;
    std::string patientPosition; // as io::LoadedVolume's (a phantom's own: HFS, or HFP when prone)
};

[[nodiscard]] bool isPhantomSpec(const std::string& spec);
// Throws InputError (or an io:: error) for a bad spec or an unreadable file.
[[nodiscard]] VolumeSource loadVolumeSource(const std::string& spec);
// The VOLUME argument of info, convert and preprocess: io::loadVolume, or a phantom as a
// LoadedVolume (source the spec, format "phantom", its description as a note). A series UID
// with a phantom is a UsageError.
[[nodiscard]] io::LoadedVolume loadVolumeOrPhantom(const std::string& spec, const io::LoadOptions& options = {});
// The patient position that preprocessing assumes (SegmentationOptions::upWorld):
// choosePatientPosition (engine/patient_position.hpp), a UsageError naming the known ones for a
// --position that is none; and where it came from, for reports ("--position", "the volume",
// "default: ...").
[[nodiscard]] PositionChoice positionForPreprocess(const std::optional<std::string>& option, const std::string& own);
[[nodiscard]] std::string positionSourceText(const PositionChoice& choice, const std::string& own);
// UsageError when a series UID is given with a phantom spec (it has no series).
void refuseSeriesOfPhantom(const std::string& spec, bool seriesGiven);

} // namespace vcnav::cli
