// Atomic output from several threads at once (io/atomic_file.cpp's registry of temporaries and
// its lock): the GUI writes screenshots on its own thread while a worker writes the recovery
// copy, and the CLI's signal thread removes temporaries while writers are at work. Run in the
// Release suite and, built with clang, under ThreadSanitizer (tests/tsan), where a data race on
// the registry fails the test.
#include "support/support.hpp"
#include "vcnav/io/atomic_file.hpp"
#include "vcnav/io/errors.hpp"

#include <gtest/gtest.h>

#include <atomic>
#include <csignal>
#include <fstream>
#include <iterator>
#include <string>
#include <thread>
#include <vector>

#include <sys/wait.h>
#include <unistd.h>

using namespace vcnav::io;
using vcnav::test::TempDir;
namespace fs = std::filesystem;

namespace {

// Writer w's version v of a file: its length and every byte say who wrote it, so a file that
// mixed two writes or stopped short is told from a whole one.
std::string version(int w, int v, std::size_t size) {
    std::string s(size, static_cast<char>('a' + w));
    s.replace(0, 16, std::to_string(w * 1000000 + v) + std::string(16, ' '), 0, 16);
    return s;
}

bool isWholeVersion(const std::string& bytes, std::size_t size) {
    if (bytes.size() != size) return false;
    const char c = bytes.back();
    for (std::size_t i = 16; i < bytes.size(); ++i)
        if (bytes[i] != c) return false;
    return c >= 'a' && c < 'a' + 8;
}

std::string slurp(const fs::path& p) {
    std::ifstream in(p, std::ios::binary);
    return {std::istreambuf_iterator<char>(in), std::istreambuf_iterator<char>()};
}

std::vector<std::string> entries(const fs::path& dir) {
    std::vector<std::string> names;
    for (const auto& e : fs::directory_iterator(dir)) names.push_back(e.path().filename().string());
    return names;
}

} // namespace

TEST(AtomicFileThreads, ConcurrentWritersLeaveOneWholeVersionAndNoTemporary) {
    TempDir dir;
    constexpr int kWriters = 4, kRounds = 40;
    constexpr std::size_t kSize = 70000;
    std::atomic<int> failures{0};
    std::vector<std::thread> threads;
    for (int w = 0; w < kWriters; ++w)
        threads.emplace_back([&, w] {
            try {
                for (int v = 0; v < kRounds; ++v) {
                    // One file that every writer replaces, one of its own, and a transaction of
                    // two outputs staged and committed (or abandoned every third round).
                    writeFileAtomic(dir / "shared.bin", version(w, v, kSize));
                    writeFileAtomic(dir / ("own" + std::to_string(w) + ".bin"), {version(w, v, kSize / 2), version(w, v, kSize / 2)});
                    OutputTransaction t;
                    const fs::path a = t.stageFile(dir / ("t" + std::to_string(w) + "a.bin"));
                    const fs::path b = t.stageFile(dir / ("t" + std::to_string(w) + "b.bin"));
                    writeFileAtomic(a, version(w, v, kSize));
                    writeFileAtomic(b, version(w, v, kSize));
                    if (v % 3 != 2) t.commit(); // the last round (39) commits
                }
            } catch (const FileError& e) {
                ++failures;
                ADD_FAILURE() << "writer " << w << ": " << e.what();
            }
        });
    for (std::thread& t : threads) t.join();
    ASSERT_EQ(failures.load(), 0);
    EXPECT_TRUE(isWholeVersion(slurp(dir / "shared.bin"), kSize));
    for (int w = 0; w < kWriters; ++w) {
        const std::string own = slurp(dir / ("own" + std::to_string(w) + ".bin"));
        ASSERT_EQ(own.size(), kSize) << "writer " << w;
        EXPECT_EQ(own.substr(0, kSize / 2), version(w, kRounds - 1, kSize / 2)) << "writer " << w << ": not its last version";
        EXPECT_EQ(slurp(dir / ("t" + std::to_string(w) + "a.bin")), version(w, kRounds - 1, kSize)) << "writer " << w;
        EXPECT_EQ(slurp(dir / ("t" + std::to_string(w) + "b.bin")), version(w, kRounds - 1, kSize)) << "writer " << w;
    }
    // shared.bin, own0..3 and t0a..t3b: nothing else (no temporary left by any thread).
    EXPECT_EQ(entries(dir.path()).size(), 1u + kWriters + 2u * kWriters);
}

// The signal thread (removeTemporariesOnSignals) against writers at work: SIGTERM while three
// threads write leaves every target whole (an old version or a new one) and no temporary, and
// the process ends by the signal. In a child process, which the signal ends.
TEST(AtomicFileThreads, SignalDuringConcurrentWritesRemovesEveryTemporary) {
    TempDir dir;
    constexpr int kWriters = 3;
    constexpr std::size_t kSize = 1 << 20;
    for (int w = 0; w < kWriters; ++w) {
        std::ofstream(dir / ("f" + std::to_string(w) + ".bin"), std::ios::binary) << version(w, 0, kSize);
    }
    const pid_t child = ::fork();
    ASSERT_GE(child, 0);
    if (child == 0) {
        // The child: the signal thread first (before any other thread, as main() does), then
        // the writers; the main thread sends SIGTERM once nine files are written in all. It never
        // returns into the test runner: a failure exits with a status the parent reports, and a
        // SIGTERM that does not end it (inherited as ignored, which removeTemporariesOnSignals
        // respects: hence SIG_DFL first) is cut short by the alarm.
        try {
            std::signal(SIGTERM, SIG_DFL);
            ::alarm(60);
            removeTemporariesOnSignals();
            std::atomic<int> written{0};
            std::vector<std::thread> threads;
            for (int w = 0; w < kWriters; ++w)
                threads.emplace_back([&, w] {
                    try {
                        for (int v = 1;; ++v) {
                            writeFileAtomic(dir / ("f" + std::to_string(w) + ".bin"), version(w, v, kSize));
                            ++written;
                        }
                    } catch (...) {
                        ::_exit(3);
                    }
                });
            while (written.load() < 3 * kWriters) ::usleep(1000);
            ::kill(::getpid(), SIGTERM);
            for (;;) ::pause(); // the signal thread ends the process
        } catch (...) {
            ::_exit(4);
        }
    }
    int status = 0;
    ASSERT_EQ(::waitpid(child, &status, 0), child);
    ASSERT_TRUE(WIFSIGNALED(status)) << "the child exited with " << (WIFEXITED(status) ? WEXITSTATUS(status) : -1);
    EXPECT_EQ(WTERMSIG(status), SIGTERM) << "SIGALRM (14): the SIGTERM did not end it within 60 s";
    const std::vector<std::string> names = entries(dir.path());
    EXPECT_EQ(names.size(), static_cast<std::size_t>(kWriters)) << "a temporary was left";
    for (int w = 0; w < kWriters; ++w)
        EXPECT_TRUE(isWholeVersion(slurp(dir / ("f" + std::to_string(w) + ".bin")), kSize)) << "f" << w << ".bin";
}
