// Small file helpers shared by the readers (no ITK: part of vcnav_io_formats).
#include "internal.hpp"
#include "vcnav/io/errors.hpp"

#include <algorithm>
#include <cctype>
#include <fstream>

namespace vcnav::io::detail {
namespace fs = std::filesystem;

std::string lowerExtension(const fs::path& path) {
    std::string name = path.filename().string();
    std::transform(name.begin(), name.end(), name.begin(), [](unsigned char c) { return std::tolower(c); });
    if (name.size() > 7 && name.compare(name.size() - 7, 7, ".nii.gz") == 0) return ".nii.gz";
    const auto dot = name.rfind('.');
    return dot == std::string::npos ? std::string() : name.substr(dot);
}

std::uintmax_t fileSizeOrThrow(const fs::path& path) {
    std::error_code ec;
    const auto st = fs::status(path, ec);
    if (ec || !fs::exists(st)) throw FileError("cannot read " + path.string() + ": no such file");
    if (!fs::is_regular_file(st)) throw FileError("cannot read " + path.string() + ": not a regular file");
    const auto size = fs::file_size(path, ec);
    if (ec) throw FileError("cannot read " + path.string() + ": " + ec.message());
    std::ifstream probe(path, std::ios::binary);
    if (!probe) throw FileError("cannot read " + path.string() + ": permission denied");
    return size;
}

} // namespace vcnav::io::detail
