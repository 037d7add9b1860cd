#include "vcnav/io/atomic_file.hpp"

#include "vcnav/io/errors.hpp"

#include <algorithm>
#include <cerrno>
#include <csignal>
#include <cstring>
#include <fcntl.h>
#include <mutex>
#include <pthread.h>
#include <random>
#include <string>
#include <system_error>
#include <thread>
#include <unistd.h>

namespace vcnav::io {
namespace fs = std::filesystem;

namespace {
fs::path folderOf(const fs::path& path) { return path.has_parent_path() ? path.parent_path() : fs::path("."); }
fs::path temporaryNameFor(const fs::path& path) {
    static thread_local std::mt19937_64 rng{std::random_device{}()};
    return folderOf(path) / ("." + path.filename().string() + ".tmp" + std::to_string(::getpid()) + "-" +
                             std::to_string(rng() % 1000000007ULL));
}
void fsyncPath(const fs::path& p) {
    const int fd = ::open(p.c_str(), O_RDONLY);
    if (fd >= 0) {
        (void)::fsync(fd);
        ::close(fd);
    }
}
// The same file or folder whether named relative, absolute or through "..".
fs::path identity(const fs::path& p) {
    std::error_code ec;
    fs::path abs = fs::absolute(p, ec);
    if (ec) return p.lexically_normal();
    fs::path canon = fs::weakly_canonical(abs, ec);
    return ec ? abs.lexically_normal() : canon;
}

// The temporaries that exist now (removeTemporariesOnSignals): registered from just before
// they are created until they are renamed into place or removed. `mutex` is also held while a
// temporary is created or renamed (writeFileAtomic, stageFolder, commit), so that the signal
// thread, which takes it and keeps it, removes them between those steps and nothing is made or
// moved after its pass (a staged folder is not written into while it is removed).
// Recursive: a writer's temporary is made inside a staged folder's life. Never destroyed (a
// signal during exit, or a thread still writing, must not find it gone).
struct Temporaries {
    std::recursive_mutex mutex;
    std::vector<std::pair<fs::path, bool>> entries; // path, is a folder
};
Temporaries& temporaries() {
    static Temporaries& t = *new Temporaries;
    return t;
}
std::unique_lock<std::recursive_mutex> lockTemporaries() { return std::unique_lock(temporaries().mutex); }
void registerTemporary(const fs::path& p, bool folder) {
    Temporaries& t = temporaries();
    const std::lock_guard lock(t.mutex);
    t.entries.emplace_back(p, folder);
}
void unregisterTemporary(const fs::path& p) {
    Temporaries& t = temporaries();
    const std::lock_guard lock(t.mutex);
    const auto it = std::find_if(t.entries.begin(), t.entries.end(), [&](const auto& e) { return e.first == p; });
    if (it != t.entries.end()) t.entries.erase(it);
}
struct TemporaryFile {
    explicit TemporaryFile(fs::path p) : path(std::move(p)) { registerTemporary(path, false); }
    ~TemporaryFile() { unregisterTemporary(path); }
    TemporaryFile(const TemporaryFile&) = delete;
    TemporaryFile& operator=(const TemporaryFile&) = delete;
    fs::path path;
};

} // namespace

void removeTemporariesOnSignals() {
    static std::once_flag once;
    std::call_once(once, [] {
        sigset_t set;
        sigemptyset(&set);
        for (const int sig : {SIGINT, SIGTERM, SIGHUP}) {
            struct sigaction old {};
            if (::sigaction(sig, nullptr, &old) == 0 && old.sa_handler == SIG_IGN) continue; // e.g. nohup
            sigaddset(&set, sig);
        }
        if (::pthread_sigmask(SIG_BLOCK, &set, nullptr) != 0) return;
        const auto taker = [set] {
            int sig = 0;
            while (::sigwait(&set, &sig) != 0) {
            }
            // Held from here on: a temporary being written or renamed is finished first, and
            // nothing is made or moved after the pass.
            temporaries().mutex.lock();
            std::error_code ec;
            for (const auto& [path, folder] : temporaries().entries) {
                if (folder) fs::remove_all(path, ec);
                else fs::remove(path, ec);
            }
            std::signal(sig, SIG_DFL);
            ::pthread_sigmask(SIG_UNBLOCK, &set, nullptr);
            ::raise(sig);
            ::_exit(128 + sig); // not reached
        };
        try {
            std::thread(taker).detach();
        } catch (const std::system_error&) {
            ::pthread_sigmask(SIG_UNBLOCK, &set, nullptr); // no thread: the signals act as before
        }
    });
}

void checkFileTarget(const fs::path& path) {
    if (path.empty()) throw FileError("output path is empty");
    std::error_code ec;
    if (!fs::is_directory(folderOf(path), ec))
        throw FileError("cannot write " + path.string() + ": folder does not exist");
    if (fs::is_directory(path, ec)) throw FileError("cannot write " + path.string() + ": it is a folder");
}

void writeAllOrThrow(int fd, std::string_view bytes, const fs::path& target) {
    std::size_t done = 0;
    while (done < bytes.size()) {
        const ssize_t n = ::write(fd, bytes.data() + done, bytes.size() - done);
        if (n < 0 && errno == EINTR) continue;
        if (n <= 0) // 0 for a non-empty request: no progress possible (treated as a full device)
            throw FileError("cannot write " + target.string() + ": " + std::strerror(n < 0 ? errno : ENOSPC));
        done += static_cast<std::size_t>(n);
    }
}

void writeFileAtomic(const fs::path& path, std::string_view bytes) { writeFileAtomic(path, {bytes}); }

void writeFileAtomic(const fs::path& path, std::initializer_list<std::string_view> parts) {
    checkFileTarget(path);
    // Only the temporary's creation and its rename hold the registry's lock: the signal
    // thread's pass (removeTemporariesOnSignals) runs before the one or after the other, and
    // nothing is made or moved after it. The bytes and the fsync do not, so one thread's long
    // write (a volume, a slow or network disk) does not hold up another's (the GUI thread's
    // screenshot behind a worker's recovery copy; found by a review). A pass during the write
    // removes the temporary under the open descriptor: the write goes on into an unlinked file,
    // and the rename then waits for the lock, which the signal thread never gives back.
    const TemporaryFile guard(temporaryNameFor(path));
    const fs::path& tmp = guard.path;
    int fd = -1, openErrno = 0;
    {
        const auto lock = lockTemporaries();
        fd = ::open(tmp.c_str(), O_WRONLY | O_CREAT | O_EXCL | O_CLOEXEC, 0644);
        openErrno = errno;
    }
    if (fd < 0) throw FileError("cannot write " + path.string() + ": " + std::strerror(openErrno));
    std::error_code ec;
    try {
        for (const std::string_view bytes : parts) writeAllOrThrow(fd, bytes, path);
        // Delayed allocation can report a full disk only here.
        const bool synced = ::fsync(fd) == 0;
        const int syncErrno = errno;
        const bool closed = ::close(fd) == 0;
        const int closeErrno = errno;
        fd = -1;
        if (!synced || !closed)
            throw FileError("cannot write " + path.string() + ": " + std::strerror(!synced ? syncErrno : closeErrno));
    } catch (...) {
        if (fd >= 0) ::close(fd);
        fs::remove(tmp, ec);
        throw;
    }
    {
        const auto lock = lockTemporaries();
        fs::rename(tmp, path, ec);
    }
    if (ec) {
        const std::string why = ec.message();
        fs::remove(tmp, ec);
        throw FileError("cannot write " + path.string() + ": " + why);
    }
    fsyncPath(folderOf(path));
}

// ---------------------------------------------------------------------------------------------
// OutputTransaction

OutputTransaction::~OutputTransaction() {
    std::error_code ec;
    for (const Staged& s : staged_) {
        if (s.temporary.empty()) continue; // committed, or inside a staged folder
        if (s.folder)
            fs::remove_all(s.temporary, ec);
        else
            fs::remove(s.temporary, ec);
        unregisterTemporary(s.temporary);
    }
}

void OutputTransaction::refuseSecondOutput(const fs::path& target, const fs::path& key,
                                           std::string_view option) const {
    for (const Staged& s : staged_) {
        if (s.key != key) continue;
        if (!option.empty() && !s.option.empty())
            throw FileError(std::string(option) + " " + target.string() + ": the same file as " + s.option +
                            (s.target == target ? "" : " " + s.target.string()));
        throw FileError("cannot write " + target.string() + ": it is already an output of this command");
    }
}

void OutputTransaction::refuseInputAsOutput(const Input& in, const fs::path& target, const fs::path& key,
                                            std::string_view option) const {
    std::error_code ec;
    if (key != in.key && !fs::equivalent(target, in.path, ec)) return; // equivalent: false when either is missing
    throw FileError((option.empty() ? std::string("cannot write") : std::string(option)) + " " + target.string() +
                    ": it is " + in.what + " " + in.path.string() + ", which this command reads");
}

void OutputTransaction::addInput(const fs::path& input, std::string_view what) {
    Input in{input, identity(input), std::string(what)};
    for (const Staged& s : staged_)
        if (!s.folder) refuseInputAsOutput(in, s.target, s.key, s.option);
    inputs_.push_back(std::move(in));
}

fs::path OutputTransaction::stageFile(const fs::path& target, std::string_view option) {
    const fs::path key = identity(target);
    refuseSecondOutput(target, key, option);
    for (const Input& in : inputs_) refuseInputAsOutput(in, target, key, option);
    const fs::path folderKey = identity(folderOf(target));
    for (const Staged& s : staged_) {
        if (s.folder && s.key == folderKey) {
            fs::path inside = s.temporary / target.filename();
            // Renamed with its folder: listed only so that a second output of that name is refused.
            staged_.push_back({target, fs::path(), key, false, std::string(option)});
            return inside;
        }
    }
    checkFileTarget(target);
    staged_.push_back({target, temporaryNameFor(target), key, false, std::string(option)});
    registerTemporary(staged_.back().temporary, false);
    return staged_.back().temporary;
}

fs::path OutputTransaction::stageFolder(const fs::path& target, std::string_view option) {
    if (target.empty()) throw FileError("output folder path is empty");
    const fs::path key = identity(target);
    refuseSecondOutput(target, key, option);
    std::error_code ec;
    if (!fs::is_directory(folderOf(target), ec))
        throw FileError("cannot create the folder " + target.string() + ": its parent folder does not exist");
    if (fs::exists(target, ec) && !fs::is_directory(target, ec))
        throw FileError("cannot create the folder " + target.string() + ": a file of that name exists");
    if (fs::is_directory(target, ec) && !fs::is_empty(target, ec))
        throw FileError("cannot write the folder " + target.string() + ": it exists and is not empty");
    const fs::path tmp = temporaryNameFor(target);
    const auto lock = lockTemporaries();
    registerTemporary(tmp, true);
    if (!fs::create_directory(tmp, ec) || ec) {
        unregisterTemporary(tmp);
        throw FileError("cannot create a folder beside " + target.string() + ": " +
                        (ec ? ec.message() : std::string("it exists")));
    }
    staged_.push_back({target, tmp, key, true, std::string(option)});
    return tmp;
}

void OutputTransaction::stageOutputFolder(const fs::path& target, std::string_view option) {
    std::error_code ec;
    if (fs::is_directory(target, ec)) {
        refuseSecondOutput(target, identity(target), option);
        return;
    }
    (void)stageFolder(target, option);
}

void OutputTransaction::commit() {
    const auto lock = lockTemporaries();
    for (Staged& s : staged_) {
        if (s.temporary.empty()) continue; // inside a staged folder
        std::error_code ec;
        fs::rename(s.temporary, s.target, ec);
        if (ec) {
            const bool notEmpty = s.folder && (ec == std::errc::directory_not_empty || ec == std::errc::file_exists);
            throw FileError("cannot write " + s.target.string() + ": " +
                            (notEmpty ? std::string("the folder is no longer empty") : ec.message()));
        }
        unregisterTemporary(s.temporary);
        s.temporary.clear();
        fsyncPath(folderOf(s.target));
    }
    staged_.clear();
}

void OutputTransaction::write(const std::function<void()>& writeOutputs) {
    try {
        writeOutputs();
    } catch (const FileError& e) {
        std::string msg = e.what();
        for (const Staged& s : staged_) {
            if (s.temporary.empty()) continue;
            const std::string from = s.temporary.string(), to = s.target.string();
            for (auto at = msg.find(from); at != std::string::npos; at = msg.find(from, at + to.size()))
                msg.replace(at, from.size(), to);
        }
        throw FileError(msg);
    }
    commit();
}

} // namespace vcnav::io
