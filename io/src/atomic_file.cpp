#include "vcnav/io/atomic_file.hpp"

#include "vcnav/io/errors.hpp"

#include <cerrno>
#include <cstring>
#include <fcntl.h>
#include <random>
#include <string>
#include <unistd.h>

namespace vcnav::io {
namespace fs = std::filesystem;

namespace {
fs::path temporaryNameFor(const fs::path& path) {
    static thread_local std::mt19937_64 rng{std::random_device{}()};
    const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
    return dir / ("." + path.filename().string() + ".tmp" + std::to_string(::getpid()) + "-" +
                  std::to_string(rng() % 1000000007ULL));
}
void fsyncPath(const fs::path& p) {
    const int fd = ::open(p.c_str(), O_RDONLY);
    if (fd >= 0) {
        (void)::fsync(fd);
        ::close(fd);
    }
}
} // namespace

void writeViaTemporary(const fs::path& path, const std::function<void(const fs::path& tmp)>& write) {
    if (path.empty()) throw FileError("output path is empty");
    const fs::path dir = path.has_parent_path() ? path.parent_path() : fs::path(".");
    std::error_code ec;
    if (!fs::is_directory(dir, ec)) throw FileError("cannot write " + path.string() + ": folder does not exist");
    if (fs::is_directory(path, ec)) throw FileError("cannot write " + path.string() + ": it is a folder");
    const fs::path tmp = temporaryNameFor(path);
    try {
        write(tmp);
    } catch (...) {
        fs::remove(tmp, ec);
        throw;
    }
    fsyncPath(tmp);
    fs::rename(tmp, path, ec);
    if (ec) {
        fs::remove(tmp, ec);
        throw FileError("cannot write " + path.string() + ": " + ec.message());
    }
    fsyncPath(dir);
}

void writeFileAtomic(const fs::path& path, std::string_view bytes) {
    writeViaTemporary(path, [&](const fs::path& tmp) {
        const int fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
        if (fd < 0) throw FileError("cannot write " + path.string() + ": " + std::strerror(errno));
        std::size_t done = 0;
        while (done < bytes.size()) {
            const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
            if (n < 0) {
                if (errno == EINTR) continue;
                const std::string msg = std::strerror(errno);
                ::close(fd);
                throw FileError("cannot write " + path.string() + ": " + msg);
            }
            done += static_cast<std::size_t>(n);
        }
        if (::fsync(fd) != 0 || ::close(fd) != 0)
            throw FileError("cannot write " + path.string() + ": " + std::strerror(errno));
    });
}

} // namespace vcnav::io
