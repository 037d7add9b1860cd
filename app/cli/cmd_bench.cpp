#include "cli/commands.hpp"

#include <cstdio>

namespace vcnav::cli {

// Not implemented yet: the issue that owns 'bench' replaces this file.
int cmdBench(const ArgList&) {
    std::fprintf(stderr, "vcnav-cli bench: not implemented in this build\n");
    return 1;
}

} // namespace vcnav::cli
