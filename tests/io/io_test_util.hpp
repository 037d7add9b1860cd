#pragma once
// Small helpers shared by the io tests: volumes generated in code, file surgery.
#include "vcnav/engine/volume.hpp"
#include "vcnav/io/errors.hpp"
#include "vcnav/io/volume_io.hpp"

#include <gtest/gtest.h>

#include <algorithm>
#include <csignal>
#include <cstdint>
#include <filesystem>
#include <fstream>
#include <iterator>
#include <string>
#include <vector>

#include <sys/resource.h>

namespace vcnav::test {

inline std::string slurp(const std::filesystem::path& p) {
    std::ifstream in(p, std::ios::binary);
    return std::string(std::istreambuf_iterator<char>(in), {});
}
inline void spit(const std::filesystem::path& p, const std::string& bytes) {
    std::ofstream out(p, std::ios::binary | std::ios::trunc);
    out.write(bytes.data(), static_cast<std::streamsize>(bytes.size()));
}

// Files this process writes beyond `bytes` fail while the object lives (RLIMIT_FSIZE, with
// SIGXFSZ ignored so that write() returns EFBIG): a disk that fills in the middle of a file,
// without root or a small file system. Restores the limit and the signal on destruction.
class FileSizeLimit {
public:
    explicit FileSizeLimit(rlim_t bytes) {
        getrlimit(RLIMIT_FSIZE, &saved_);
        savedSignal_ = std::signal(SIGXFSZ, SIG_IGN);
        rlimit r = saved_;
        r.rlim_cur = bytes;
        setrlimit(RLIMIT_FSIZE, &r);
    }
    ~FileSizeLimit() {
        setrlimit(RLIMIT_FSIZE, &saved_);
        std::signal(SIGXFSZ, savedSignal_);
    }
    FileSizeLimit(const FileSizeLimit&) = delete;
    FileSizeLimit& operator=(const FileSizeLimit&) = delete;

private:
    rlimit saved_{};
    void (*savedSignal_)(int) = SIG_DFL;
};

// Names of the entries of a folder (hidden temporaries included), sorted.
inline std::vector<std::string> folderEntries(const std::filesystem::path& dir) {
    std::vector<std::string> names;
    for (const auto& e : std::filesystem::directory_iterator(dir)) names.push_back(e.path().filename().string());
    std::sort(names.begin(), names.end());
    return names;
}

// A small volume whose voxel values encode their index, so that any reordering shows.
inline Volume patternVolume(const Grid& g) {
    Volume v(g);
    for (int k = 0; k < g.dim(2); ++k)
        for (int j = 0; j < g.dim(1); ++j)
            for (int i = 0; i < g.dim(0); ++i) v.at(i, j, k) = static_cast<std::int16_t>(-1000 + i + 7 * j + 31 * k);
    return v;
}

// A rotated orthonormal direction (columns are axis directions).
inline glm::dmat3 obliqueDirection() {
    const double c = std::cos(0.3), s = std::sin(0.3);
    glm::dmat3 rz(1.0);
    rz[0] = {c, s, 0};
    rz[1] = {-s, c, 0};
    glm::dmat3 rx(1.0);
    const double c2 = std::cos(-0.2), s2 = std::sin(-0.2);
    rx[1] = {0, c2, s2};
    rx[2] = {0, -s2, c2};
    return rz * rx;
}

// loadVolume(p) must throw an InputError whose message is one line and holds `fragment`.
inline void expectInputError(const std::filesystem::path& p, const std::string& fragment = "") {
    try {
        (void)io::loadVolume(p);
        ADD_FAILURE() << "no error for " << p;
    } catch (const vcnav::InputError& e) {
        const std::string msg = e.what();
        EXPECT_EQ(msg.find('\n'), std::string::npos) << msg;
        if (!fragment.empty()) {
            EXPECT_NE(msg.find(fragment), std::string::npos) << "'" << fragment << "' not in: " << msg;
        }
    }
}

} // namespace vcnav::test
