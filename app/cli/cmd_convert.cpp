#include "cli/commands.hpp"

#include <cstdio>

namespace vcnav::cli {

// Not implemented yet: the issue that owns 'convert' replaces this file.
int cmdConvert(const ArgList&) {
    std::fprintf(stderr, "vcnav-cli convert: not implemented in this build\n");
    return 1;
}

} // namespace vcnav::cli
