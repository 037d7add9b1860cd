#pragma once
// The patient's position on the table (DICOM Patient Position, 0018,5100) and the direction
// against gravity it implies, in world (LPS) coordinates: where air rises and tagged fluid
// sinks from (SegmentationOptions::upWorld). A CT colonography scans the patient supine and
// prone, sometimes lying on a side (decubitus); a volume without the attribute (NIfTI,
// MetaImage, NRRD, raw) is taken as supine unless told otherwise.
#include <glm/glm.hpp>

#include <optional>
#include <string>
#include <string_view>

namespace vcnav {

// HFS/FFS/LFS/RFS (head, feet, left or right side first, supine): (0,-1,0), anterior up.
// HFP/FFP/LFP/RFP (prone): (0,1,0), posterior up. HFDR/FFDR/AFDR/PFDR (decubitus right: lying on
// the right side): (1,0,0), the patient's left up. HFDL/FFDL/AFDL/PFDL: (-1,0,0). Also
// "supine", "prone", "decubitus-right", "decubitus-left". Case and surrounding blanks are
// ignored; anything else (empty, a misspelling) gives nullopt.
[[nodiscard]] std::optional<glm::dvec3> upFromPatientPosition(std::string_view position);

// The canonical code for a position upFromPatientPosition accepts ("prone" -> "prone", "hfp" ->
// "HFP"), and words for it ("head first, prone"); "" when it does not accept it.
[[nodiscard]] std::string patientPositionCode(std::string_view position);
[[nodiscard]] std::string describePatientPosition(std::string_view position);
// Every code and word upFromPatientPosition takes, comma-separated, for messages.
[[nodiscard]] std::string patientPositionNames();
// The DICOM code to write for it (the words give their head-first codes: "prone" -> "HFP"); "".
[[nodiscard]] std::string dicomPatientPosition(std::string_view position);

// The position the cleansing assumes: `given` (the user's --position) when set, else the
// volume's own (a DICOM series', a phantom's), else supine; nullopt when `given` is set and is
// not a position. One rule for the CLI and the GUI, which word the source each their own way.
enum class PositionSource { Given, FromVolume, Default };
struct PositionChoice {
    std::string code; // patientPositionCode of the one taken; "supine" by default
    PositionSource source = PositionSource::Default;
    glm::dvec3 up{0.0, -1.0, 0.0};
};
[[nodiscard]] std::optional<PositionChoice> choosePatientPosition(std::optional<std::string_view> given,
                                                                  std::string_view own);

} // namespace vcnav
