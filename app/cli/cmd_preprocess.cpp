#include "cli/commands.hpp"

#include <cstdio>

namespace vcnav::cli {

// Not implemented yet: the issue that owns 'preprocess' replaces this file.
int cmdPreprocess(const ArgList&) {
    std::fprintf(stderr, "vcnav-cli preprocess: not implemented in this build\n");
    return 1;
}

} // namespace vcnav::cli
