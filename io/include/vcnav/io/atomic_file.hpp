#pragma once
// Atomic output (DESIGN.md sec. 6): every file vcnav writes goes to a temporary file in the
// same folder, is flushed and fsync'ed, then renamed over the target. A crash or an error
// leaves either the old file or the new one, never a half-written file.
#include <filesystem>
#include <functional>
#include <string_view>

namespace vcnav::io {

// Writes bytes to path atomically. Throws FileError naming the path on failure.
void writeFileAtomic(const std::filesystem::path& path, std::string_view bytes);

// Calls write(tmpPath) to produce the file under a temporary name in the target's folder,
// then renames it over path. If write throws, the temporary file is removed and the exception
// propagates; the target is untouched. Used for writers (ITK's) that insist on a file name.
void writeViaTemporary(const std::filesystem::path& path,
                       const std::function<void(const std::filesystem::path& tmp)>& write);

} // namespace vcnav::io
