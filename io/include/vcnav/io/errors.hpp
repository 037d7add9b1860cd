#pragma once
// Typed exceptions of the io module. All derive from vcnav::InputError: the CLI prints the
// message as one line on stderr and exits with code 2.
#include "vcnav/engine/errors.hpp"

namespace vcnav::io {

class FileError : public InputError { // cannot open, read or write a file
public:
    using InputError::InputError;
};
class FormatError : public InputError { // a volume file or header that is malformed or lies
public:
    using InputError::InputError;
};
class DicomError : public InputError { // a DICOM folder or series that cannot be assembled
public:
    using InputError::InputError;
};
class JsonError : public InputError { // a path, transfer-function or sidecar JSON that is invalid
public:
    using InputError::InputError;
};

} // namespace vcnav::io
