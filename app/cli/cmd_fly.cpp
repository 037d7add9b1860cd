#include "cli/commands.hpp"

#include <cstdio>

namespace vcnav::cli {

// Not implemented yet: the issue that owns 'fly' replaces this file.
int cmdFly(const ArgList&) {
    std::fprintf(stderr, "vcnav-cli fly: not implemented in this build\n");
    return 1;
}

} // namespace vcnav::cli
