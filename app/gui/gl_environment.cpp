#include "gl_environment.hpp"

#include <sys/statvfs.h>

#include <cstdlib>
#include <filesystem>

namespace vcnav::gui {

std::string turnOffMesaShaderCacheIfDiskLow(std::uint64_t minFreeBytes) {
    // (Mesa reads an empty value as unset: so does this.)
    for (const char* v : {"MESA_SHADER_CACHE_DISABLE", "MESA_GLSL_CACHE_DISABLE"})
        if (const char* e = std::getenv(v); e && *e) return {};
    namespace fs = std::filesystem;
    fs::path dir;
    if (const char* d = std::getenv("MESA_SHADER_CACHE_DIR"); d && *d) dir = d;
    else if (const char* x = std::getenv("XDG_CACHE_HOME"); x && *x) dir = x;
    else if (const char* h = std::getenv("HOME"); h && *h) dir = fs::path(h) / ".cache";
    else return {};
    // The folder may not exist yet (Mesa creates it): the nearest existing one above it is on
    // the same file system as far as anything can tell before it is made.
    std::error_code ec;
    while (!dir.empty() && !fs::exists(dir, ec) && dir.has_parent_path() && dir.parent_path() != dir) dir = dir.parent_path();
    struct statvfs st {};
    if (dir.empty() || ::statvfs(dir.c_str(), &st) != 0) return {};
    const auto avail = static_cast<std::uint64_t>(st.f_bavail) * static_cast<std::uint64_t>(st.f_frsize);
    if (avail >= minFreeBytes) return {};
    ::setenv("MESA_SHADER_CACHE_DISABLE", "true", 1);
    ::setenv("MESA_GLSL_CACHE_DISABLE", "true", 1);
    return "the disk holding " + dir.string() + " has " + std::to_string(avail >> 20) +
           " MiB free; the OpenGL shader cache is off for this run";
}

} // namespace vcnav::gui
