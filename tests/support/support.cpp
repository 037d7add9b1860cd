#include "support/support.hpp"

#include <array>
#include <cstdio>
#include <random>
#include <sys/wait.h>

namespace vcnav::test {
namespace fs = std::filesystem;

TempDir::TempDir() {
    std::random_device rd;
    for (int attempt = 0; attempt < 100; ++attempt) {
        fs::path p = fs::temp_directory_path() / ("vcnav-test-" + std::to_string(rd()));
        std::error_code ec;
        if (fs::create_directory(p, ec)) {
            path_ = p;
            return;
        }
    }
    throw std::runtime_error("cannot create a temporary folder");
}

TempDir::~TempDir() {
    std::error_code ec;
    fs::remove_all(path_, ec);
}

std::optional<fs::path> sharedData(const std::string& relative) {
    fs::path p = fs::path(VCNAV_SHARED_DATA_DIR) / relative;
    std::error_code ec;
    if (fs::exists(p, ec)) return p;
    return std::nullopt;
}

fs::path cliPath() { return fs::path(VCNAV_CLI_PATH); }

int runCommand(const std::string& command, std::string* output) {
    const std::string full = command + " 2>&1";
    FILE* pipe = ::popen(full.c_str(), "r");
    if (!pipe) return -1;
    std::array<char, 4096> buf{};
    std::string out;
    while (std::size_t n = std::fread(buf.data(), 1, buf.size(), pipe)) out.append(buf.data(), n);
    const int status = ::pclose(pipe);
    if (output) *output = out;
    return WIFEXITED(status) ? WEXITSTATUS(status) : -1;
}

} // namespace vcnav::test
