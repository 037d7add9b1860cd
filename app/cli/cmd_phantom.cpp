#include "cli/commands.hpp"

#include <cstdio>

namespace vcnav::cli {

// Not implemented yet: the issue that owns 'phantom' replaces this file.
int cmdPhantom(const ArgList&) {
    std::fprintf(stderr, "vcnav-cli phantom: not implemented in this build\n");
    return 1;
}

} // namespace vcnav::cli
