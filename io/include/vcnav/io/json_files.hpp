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

[[nodiscard]] TransferFunction parseTransferFunction(std::string_view json);
[[nodiscard]] TransferFunction readTransferFunction(const std::filesystem::path& file);
[[nodiscard]] std::string serializeTransferFunction(const TransferFunction& tf);
void writeTransferFunction(const std::filesystem::path& file, const TransferFunction& tf);

// Reads a whole small text file (at most maxBytes, else FileError). Used by the JSON readers.
[[nodiscard]] std::string readTextFile(const std::filesystem::path& file, std::size_t maxBytes = 256u << 20);

} // namespace vcnav::io
