#include "vcnav/engine/patient_position.hpp"

#include <array>
#include <cctype>

namespace vcnav {
namespace {

struct Position {
    const char* code;
    const char* words;
    glm::dvec3 up;
    const char* dicom; // the DICOM code written for it
};
// World LPS: +x the patient's left, +y posterior. Up is against gravity: supine, the back lies
// on the table (up = anterior, -y); prone, the front (up = +y); decubitus right, the right side
// (up = the left, +x); decubitus left (up = -x).
// The codes of DICOM PS3.3 C.7.3.1.1.2 (head, feet, left, right, anterior or posterior first;
// the lateral- and anterior/posterior-first ones are rare, but say as clearly where gravity
// pulls) and the words the command line takes.
constexpr std::array<Position, 20> kPositions{{
    {"HFS", "head first, supine", {0.0, -1.0, 0.0}, "HFS"},
    {"FFS", "feet first, supine", {0.0, -1.0, 0.0}, "FFS"},
    {"LFS", "left side first, supine", {0.0, -1.0, 0.0}, "LFS"},
    {"RFS", "right side first, supine", {0.0, -1.0, 0.0}, "RFS"},
    {"HFP", "head first, prone", {0.0, 1.0, 0.0}, "HFP"},
    {"FFP", "feet first, prone", {0.0, 1.0, 0.0}, "FFP"},
    {"LFP", "left side first, prone", {0.0, 1.0, 0.0}, "LFP"},
    {"RFP", "right side first, prone", {0.0, 1.0, 0.0}, "RFP"},
    {"HFDR", "head first, lying on the right side", {1.0, 0.0, 0.0}, "HFDR"},
    {"FFDR", "feet first, lying on the right side", {1.0, 0.0, 0.0}, "FFDR"},
    {"AFDR", "anterior first, lying on the right side", {1.0, 0.0, 0.0}, "AFDR"},
    {"PFDR", "posterior first, lying on the right side", {1.0, 0.0, 0.0}, "PFDR"},
    {"HFDL", "head first, lying on the left side", {-1.0, 0.0, 0.0}, "HFDL"},
    {"FFDL", "feet first, lying on the left side", {-1.0, 0.0, 0.0}, "FFDL"},
    {"AFDL", "anterior first, lying on the left side", {-1.0, 0.0, 0.0}, "AFDL"},
    {"PFDL", "posterior first, lying on the left side", {-1.0, 0.0, 0.0}, "PFDL"},
    {"supine", "supine", {0.0, -1.0, 0.0}, "HFS"},
    {"prone", "prone", {0.0, 1.0, 0.0}, "HFP"},
    {"decubitus-right", "lying on the right side", {1.0, 0.0, 0.0}, "HFDR"},
    {"decubitus-left", "lying on the left side", {-1.0, 0.0, 0.0}, "HFDL"},
}};

const Position* find(std::string_view text) {
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.front()))) text.remove_prefix(1);
    while (!text.empty() && std::isspace(static_cast<unsigned char>(text.back()))) text.remove_suffix(1);
    for (const Position& p : kPositions) {
        const std::string_view code(p.code);
        if (code.size() != text.size()) continue;
        bool same = true;
        for (std::size_t i = 0; i < code.size() && same; ++i)
            same = std::tolower(static_cast<unsigned char>(code[i])) == std::tolower(static_cast<unsigned char>(text[i]));
        if (same) return &p;
    }
    return nullptr;
}

} // namespace

std::optional<glm::dvec3> upFromPatientPosition(std::string_view position) {
    const Position* p = find(position);
    if (!p) return std::nullopt;
    return p->up;
}

std::string patientPositionCode(std::string_view position) {
    const Position* p = find(position);
    return p ? p->code : "";
}

std::string patientPositionNames() {
    std::string names;
    for (const Position& p : kPositions) names += (names.empty() ? "" : ", ") + std::string(p.code);
    return names;
}

std::string dicomPatientPosition(std::string_view position) {
    const Position* p = find(position);
    return p ? p->dicom : "";
}

std::optional<PositionChoice> choosePatientPosition(std::optional<std::string_view> given, std::string_view own) {
    if (given) {
        const Position* p = find(*given);
        if (!p) return std::nullopt;
        return PositionChoice{p->code, PositionSource::Given, p->up};
    }
    if (const Position* p = find(own)) return PositionChoice{p->code, PositionSource::FromVolume, p->up};
    return PositionChoice{"supine", PositionSource::Default, find("supine")->up};
}

std::string describePatientPosition(std::string_view position) {
    const Position* p = find(position);
    return p ? p->words : "";
}

} // namespace vcnav
