// vcnav-cli: the headless front end. Thin: parse the subcommand, call the libraries, and turn
// errors into one stderr line with the exit codes of DESIGN.md sec. 6 (2 bad input, 1 internal).
#include "cli/commands.hpp"
#include "vcnav/engine/errors.hpp"
#include "vcnav/io/atomic_file.hpp"

#include <unistd.h>

#include <cstdio>
#include <cstdlib>
#include <cstring>
#include <exception>
#include <new>
#include <string>

namespace {

struct Command {
    const char* name;
    int (*run)(const vcnav::cli::ArgList&);
    const char* summary;
};

const Command kCommands[] = {
    {"info", vcnav::cli::cmdInfo, "describe a volume or DICOM folder (geometry, HU range, series)"},
    {"convert", vcnav::cli::cmdConvert, "write a volume exactly as loaded to .mha"},
    {"phantom", vcnav::cli::cmdPhantom, "generate the pipe, colon or floating-objects phantom (.mha or DICOM)"},
    {"preprocess", vcnav::cli::cmdPreprocess, "segment the lumen, distance fields, centerline"},
    {"fly", vcnav::cli::cmdFly, "fly the physically based camera on autopilot, record a path"},
    {"render", vcnav::cli::cmdRender, "render one frame to PNG (prc, dfb, leap, oracle)"},
    {"bench", vcnav::cli::cmdBench, "time every render mode on a path and measure its error"},
};

void usage(std::FILE* out) {
    std::fprintf(out, "usage: vcnav-cli COMMAND [ARGS...]   (vcnav-cli COMMAND --help for details)\n\ncommands:\n");
    for (const auto& c : kCommands) std::fprintf(out, "  %-11s %s\n", c.name, c.summary);
}

// One line: newlines in a message become spaces.
void printError(const char* cmd, const char* what) {
    std::string msg = what;
    for (char& ch : msg)
        if (ch == '\n' || ch == '\r') ch = ' ';
    std::fprintf(stderr, "vcnav-cli %s: %s\n", cmd, msg.c_str());
}

// Transparent huge pages for the large buffers (volumes, masks, distance fields). Each first
// touch of a 4 KiB page is a page fault, and on virtual machines a fault is expensive: filling a
// 430 MB float field measured 1.1-2.4 s with 4 KiB pages and 0.08 s with huge pages on the
// development machine, more than the distance transform itself. glibc uses huge pages for its
// large allocations only when the tunable is set at start-up, so vcnav-cli sets it and
// re-executes itself once (VCNAV_NO_HUGEPAGES=1 turns this off). If exec fails, it just runs on.
void enableHugePages(char** argv) {
    if (std::getenv("VCNAV_NO_HUGEPAGES") || std::getenv("VCNAV_HUGEPAGES_SET")) return;
    const char* old = std::getenv("GLIBC_TUNABLES");
    if (old && std::strstr(old, "glibc.malloc.hugetlb")) return;
    std::string tun = old && *old ? std::string(old) + ":glibc.malloc.hugetlb=1" : "glibc.malloc.hugetlb=1";
    if (setenv("GLIBC_TUNABLES", tun.c_str(), 1) != 0 || setenv("VCNAV_HUGEPAGES_SET", "1", 1) != 0) return;
    execv("/proc/self/exe", argv);
    // exec failed: carry on with normal pages.
}

} // namespace

int main(int argc, char** argv) {
    enableHugePages(argv);
    // Before any thread: a Ctrl+C or a SIGTERM (timeout, kill) removes the command's temporary
    // files and folders before it ends (io/atomic_file.hpp).
    vcnav::io::removeTemporariesOnSignals();
    if (argc < 2) {
        usage(stderr);
        return 2;
    }
    const std::string name = argv[1];
    if (name == "--help" || name == "-h" || name == "help") {
        usage(stdout);
        return 0;
    }
    for (const auto& c : kCommands) {
        if (name != c.name) continue;
        vcnav::cli::ArgList args(argv + 2, argv + argc);
        try {
            return c.run(args);
        } catch (const vcnav::InputError& e) {
            printError(c.name, e.what());
            return 2;
        } catch (const std::bad_alloc&) {
            printError(c.name, "out of memory");
            return 1;
        } catch (const std::exception& e) {
            printError(c.name, (std::string("internal error: ") + e.what()).c_str());
            return 1;
        }
    }
    std::fprintf(stderr, "vcnav-cli: unknown command '%s'; run 'vcnav-cli --help' for the list of commands\n",
                 name.c_str());
    return 2;
}
