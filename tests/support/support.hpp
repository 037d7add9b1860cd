#pragma once
// Helpers shared by vcnav's unit tests.
#include <filesystem>
#include <optional>
#include <string>

namespace vcnav::test {

// A fresh temporary folder, removed with everything in it when the object goes away.
class TempDir {
public:
    TempDir();
    ~TempDir();
    TempDir(const TempDir&) = delete;
    TempDir& operator=(const TempDir&) = delete;
    [[nodiscard]] const std::filesystem::path& path() const { return path_; }
    [[nodiscard]] std::filesystem::path operator/(const std::string& name) const { return path_ / name; }

private:
    std::filesystem::path path_;
};

// ../shared/data/<relative> if present, else nullopt (the caller GTEST_SKIPs with a message).
[[nodiscard]] std::optional<std::filesystem::path> sharedData(const std::string& relative);

// Path of the built vcnav-cli executable.
[[nodiscard]] std::filesystem::path cliPath();

// Runs a shell command, returns its exit code (stdout and stderr captured into *output).
int runCommand(const std::string& command, std::string* output = nullptr);

} // namespace vcnav::test
