#include "cli/commands.hpp"

#include <cstdio>

namespace vcnav::cli {

// Not implemented yet: the issue that owns 'render' replaces this file.
int cmdRender(const ArgList&) {
    std::fprintf(stderr, "vcnav-cli render: not implemented in this build\n");
    return 1;
}

} // namespace vcnav::cli
