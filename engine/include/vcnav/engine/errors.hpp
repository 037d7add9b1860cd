#pragma once
// Error types shared by every module. A user error (bad file, bad argument, a volume too large
// for this machine) is an InputError: the CLI turns it into one stderr line and exit code 2.
// Anything else that escapes is an internal failure (exit code 1). The render loop never throws.
#include <stdexcept>
#include <string>

namespace vcnav {

class InputError : public std::runtime_error {
public:
    using std::runtime_error::runtime_error;
};

// Thrown by long operations when their Progress says cancelled().
class Cancelled : public std::runtime_error {
public:
    Cancelled() : std::runtime_error("cancelled") {}
};

} // namespace vcnav
