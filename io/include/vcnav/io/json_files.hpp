#pragma once
// Path files and transfer-function files (DESIGN.md sec. 5). Parsing validates everything and
// throws JsonError naming the offending frame and field ("frame 12: 'eye' must be an array of
// 3 finite numbers"). Unknown keys are ignored. Writers are atomic.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/transfer_function.hpp"

#include <filesystem>
#include <string>
#include <string_view>

namespace vcnav::io {

[[nodiscard]] Path parsePath(std::string_view json);
[[nodiscard]] Path readPath(const std::filesystem::path& file);
[[nodiscard]] std::string serializePath(const Path& path);
void writePath(const std::filesystem::path& file, const Path& path);

// parsePath's two routes (not a contract; for tests). parsePathChecked builds nlohmann's JSON
// tree and checks every field in the order the contract lists them: every error message comes
// from it. parsePathFast reads plain files in one pass with no tree (path_json_fast.cpp):
// true and `out` set when it accepts the text, which it does only where parsePathChecked
// would give the same Path; false to leave the text to parsePathChecked. parsePath tries the
// fast route first.
namespace detail {
[[nodiscard]] Path parsePathChecked(std::string_view json);
[[nodiscard]] bool parsePathFast(std::string_view json, Path& out);
} // namespace detail

// The text of a path file that grows frame by frame (a recording, whose recovery copy is
// rewritten every second): each update() formats only the frames added since the last one, so
// a copy of an hour's recording (108000 frames, 12 MB) costs a copy of its text (1.8 ms), not
// its formatting (191 ms; tests/benchmarks/bench_recovery_copy, 2026-12-21). text(path, path.fovDeg) == serializePath(path) for the path last
// given to update(), as long as the frames before its last one are the ones formatted before
// (the last may still change: it is formatted in text()). reset() for another path.
class PathText {
public:
    void update(const Path& path);
    [[nodiscard]] std::string text(const Path& path, double fovDeg) const; // with fov_deg = fovDeg
    void reset();

private:
    std::string frames_;     // frames [0, formatted_) as serializePath writes them
    std::size_t formatted_ = 0;
};

[[nodiscard]] TransferFunction parseTransferFunction(std::string_view json);
[[nodiscard]] TransferFunction readTransferFunction(const std::filesystem::path& file);
[[nodiscard]] std::string serializeTransferFunction(const TransferFunction& tf);
void writeTransferFunction(const std::filesystem::path& file, const TransferFunction& tf);

// Reads a whole small text file (at most maxBytes, else FileError). Used by the JSON readers.
[[nodiscard]] std::string readTextFile(const std::filesystem::path& file, std::size_t maxBytes = 256u << 20);

} // namespace vcnav::io
