#pragma once
// Atomic output (DESIGN.md sec. 6): every file vcnav writes goes to a temporary file in the
// same folder, is flushed and fsync'ed, then renamed over the target. A crash or an error
// leaves either the old file or the new one, never a half-written file.
#include <filesystem>
#include <functional>
#include <initializer_list>
#include <string>
#include <string_view>
#include <utility>
#include <vector>

namespace vcnav::io {

// Writes bytes to path atomically. Throws FileError naming the path on failure.
void writeFileAtomic(const std::filesystem::path& path, std::string_view bytes);
// The same for a file made of several pieces, written one after another (no copy into one buffer).
void writeFileAtomic(const std::filesystem::path& path, std::initializer_list<std::string_view> parts);

// Writes all of bytes to the open file descriptor fd (retrying short writes and EINTR). Throws
// FileError "cannot write <target>: <reason>" when a write fails (ENOSPC, EFBIG, EIO, ...).
void writeAllOrThrow(int fd, std::string_view bytes, const std::filesystem::path& target);

// FileError unless a file can be created at path: its folder exists and path is not a folder.
void checkFileTarget(const std::filesystem::path& path);

// From now on, SIGINT, SIGTERM and SIGHUP (a Ctrl+C, `timeout`, `kill`, a closed terminal)
// first remove every temporary file and folder that the functions here have made and not yet
// renamed or removed, then end the process by the same signal (its exit status as before). A
// signal ignored when this is called stays ignored. The signals are taken by a thread of their
// own (sigwait), so that the removal runs as ordinary code, not in a signal handler: call it
// at the start of main, before any other thread exists, so that every thread has them blocked.
void removeTemporariesOnSignals();

// The outputs of one command, committed together: each is produced under a temporary name
// beside its target and commit() renames them all into place, so that a failure before commit
// leaves every target as it was (the destructor removes what was staged and not committed).
// The renames of commit() do not write data; one can still fail (a target folder that became
// non-empty meanwhile), and then the outputs renamed before it stay in place (FileError).
class OutputTransaction {
public:
    OutputTransaction() = default;
    ~OutputTransaction();
    OutputTransaction(const OutputTransaction&) = delete;
    OutputTransaction& operator=(const OutputTransaction&) = delete;

    // Where to write the file target. Inside a folder staged by this transaction: the same name
    // in the staged folder (renamed with it); else a hidden temporary name beside target.
    // Creates nothing. FileError when target's folder does not exist, target is a folder, or
    // another output of the transaction names the same file (as "./x" and "x" do); `option`,
    // the command-line option that gave the path ("-o"), then names both in the message.
    [[nodiscard]] std::filesystem::path stageFile(const std::filesystem::path& target, std::string_view option = {});
    // A fresh empty folder beside target (created now) that commit() renames to target. Target
    // must not exist or be an empty folder (FileError naming it otherwise).
    [[nodiscard]] std::filesystem::path stageFolder(const std::filesystem::path& target, std::string_view option = {});
    // A folder that receives outputs and may hold other files: an existing one is kept (the
    // outputs in it are staged one by one beside their targets), a new one is staged whole.
    void stageOutputFolder(const std::filesystem::path& target, std::string_view option = {});
    // A file the command reads (`what`: how to name it, "the volume" or "--path"). An output
    // that is the same file (the same path, a symbolic or a hard link to it) is refused with a
    // FileError naming both, whether it was staged before or after: the command would replace
    // what it read (`render v.mha --depth-out v.mha`, `bench --path p.json --json p.json`).
    void addInput(const std::filesystem::path& input, std::string_view what);
    // Renames everything staged into place, in the order staged.
    void commit();
    // Runs writeOutputs, which writes the outputs at the paths that the stage functions returned,
    // then commit()s. A FileError from writeOutputs is rethrown with the temporary names in its
    // message replaced by their targets', so that the user reads the path they gave.
    void write(const std::function<void()>& writeOutputs);

private:
    struct Staged {
        std::filesystem::path target, temporary, key; // key: target made absolute and canonical
        bool folder = false;
        std::string option;
    };
    void refuseSecondOutput(const std::filesystem::path& target, const std::filesystem::path& key,
                            std::string_view option) const;
    struct Input {
        std::filesystem::path path, key;
        std::string what;
    };
    void refuseInputAsOutput(const Input& in, const std::filesystem::path& target, const std::filesystem::path& key,
                             std::string_view option) const;
    std::vector<Staged> staged_;
    std::vector<Input> inputs_;
};

} // namespace vcnav::io
