#include "internal.hpp"
#include "vcnav/io/errors.hpp"
namespace vcnav::io::detail {
LoadedVolume loadDicomFolder(const std::filesystem::path& dir, const LoadOptions&) {
    throw DicomError(dir.string() + ": DICOM reading is not implemented yet");
}
} // namespace vcnav::io::detail
namespace vcnav::io {
void writeDicomSeries(const std::filesystem::path& dir, const Volume&, const std::string&) {
    throw FileError(dir.string() + ": DICOM writing is not implemented yet");
}
} // namespace vcnav::io
