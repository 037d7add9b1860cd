#include "cli/commands.hpp"

#include <cstdio>

namespace vcnav::cli {

// Not implemented yet: the issue that owns 'info' replaces this file.
int cmdInfo(const ArgList&) {
    std::fprintf(stderr, "vcnav-cli info: not implemented in this build\n");
    return 1;
}

} // namespace vcnav::cli
