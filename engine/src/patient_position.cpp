#include "vcnav/engine/patient_position.hpp"

#include <array>
#include <cctype>

namespace vcnav {
namespace {

struct Position {
    const char* code;
    const char* words;
    glm::dvec3 up;
};
// World LPS: +x the patient's left, +y posterior. Up is against gravity: supine, the back lies
// on the table (up = anterior, -y); prone, the front (up = +y); decubitus right, the right side
// (up = the left, +x); decubitus left (up = -x).
constexpr std::array<Position, 12> kPositions{{
    {"HFS", "head first, supine", {0.0, -1.0, 0.0}},
    {"FFS", "feet first, supine", {0.0, -1.0, 0.0}},
    {"HFP", "head first, prone", {0.0, 1.0, 0.0}},
    {"FFP", "feet first, prone", {0.0, 1.0, 0.0}},
    {"HFDR", "head first, lying on the right side", {1.0, 0.0, 0.0}},
    {"FFDR", "feet first, lying on the right side", {1.0, 0.0, 0.0}},
    {"HFDL", "head first, lying on the left side", {-1.0, 0.0, 0.0}},
    {"FFDL", "feet first, lying on the left side", {-1.0, 0.0, 0.0}},
    {"supine", "supine", {0.0, -1.0, 0.0}},
    {"prone", "prone", {0.0, 1.0, 0.0}},
    {"decubitus-right", "lying on the right side", {1.0, 0.0, 0.0}},
    {"decubitus-left", "lying on the left side", {-1.0, 0.0, 0.0}},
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

std::string describePatientPosition(std::string_view position) {
    const Position* p = find(position);
    return p ? p->words : "";
}

} // namespace vcnav
