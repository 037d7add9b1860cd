// loadVolume: dispatch on what the path is, and the ITK readers (.mha/.mhd, .nrrd/.nhdr,
// .nii/.nii.gz). Pixels are read in the file's own type and converted to int16 HU here, with a
// clear error when they do not fit.
#include "internal.hpp"
#include "vcnav/io/errors.hpp"

#include <itkImage.h>
#include <itkImageFileReader.h>
#include <itkImageIOBase.h>
#include <itkMetaImageIO.h>
#include <itkNiftiImageIO.h>
#include <itkNrrdImageIO.h>

#include <algorithm>
#include <cctype>
#include <cerrno>
#include <cmath>
#include <cstdio>
#include <cstdlib>
#include <fcntl.h>
#include <fstream>
#include <iostream>
#include <unistd.h>
#include <limits>
#include <sstream>

namespace vcnav::io {
namespace fs = std::filesystem;

namespace detail {

StderrSilencer::StderrSilencer() {
    std::fflush(stderr);
    std::cerr.flush();
    saved_ = ::dup(2);
    const int null = ::open("/dev/null", O_WRONLY | O_CLOEXEC);
    if (saved_ >= 0 && null >= 0) ::dup2(null, 2);
    if (null >= 0) ::close(null);
    static std::ostringstream sink;
    sink.str({});
    savedCerr_ = std::cerr.rdbuf(sink.rdbuf());
}
StderrSilencer::~StderrSilencer() {
    std::cerr.rdbuf(savedCerr_);
    std::fflush(stderr);
    if (saved_ >= 0) {
        ::dup2(saved_, 2);
        ::close(saved_);
    }
}

} // namespace detail

namespace {

// ITK's exception text spans lines and starts with "ITK ERROR: Class(0x...): "; one line for the CLI.
std::string oneLine(const char* text) {
    std::string s = text ? text : "";
    for (const char* prefix : {"ITK ERROR: ", "itk::ERROR: "}) {
        if (s.rfind(prefix, 0) == 0) {
            const auto p = s.find("): ");
            if (p != std::string::npos) s = s.substr(p + 3);
        }
    }
    // teem's NRRD reader chains every caller's complaint ("[nrrd] nrrdLoad: trouble reading ...
    // [nrrd] _nrrdEncodingRaw_read: fread got only 2 ..."): the innermost one says what is wrong.
    if (const auto last = s.rfind("[nrrd] "); last != std::string::npos) {
        std::string inner = s.substr(last + 7);
        if (const auto colon = inner.find(": "); colon != std::string::npos && inner.find(' ') > colon)
            inner = inner.substr(colon + 2); // drop the function's name
        if (!inner.empty()) s = "NRRD: " + inner;
    }
    std::string out;
    bool space = false;
    for (char c : s) {
        if (c == '\n' || c == '\r' || c == '\t' || c == ' ') {
            space = !out.empty();
            continue;
        }
        if (space) out += ' ';
        space = false;
        out += c;
    }
    return out;
}

// What we check in a MetaImage header ourselves before ITK reads it: MetaIO accepts short data
// files silently and reports malformed headers as "file cannot be read", so the fields that
// decide the memory and the file size are validated here with messages that name them.
struct MetaHeader {
    std::size_t headerBytes = 0; // offset of the voxel data in a LOCAL file
    bool local = false;
    bool compressed = false;
    std::string dataFile;
    std::int64_t headerSize = 0; // MetaIO's HeaderSize (bytes to skip in an external file, -1: data at the end)
    std::array<std::vector<double>, 3> rect; // our exact rectilinear coordinates (empty: uniform axis)
    // The voxels are in one external file (not a printf pattern or a LIST of slice files).
    bool oneDataFile() const { return dataFile.find('%') == std::string::npos && dataFile.rfind("LIST", 0) != 0; }
    // For a LIST or a pattern: the slice files MetaIO will open, in order, each holding
    // voxelsPerFile voxels.
    std::vector<fs::path> sliceFiles;
    std::int64_t voxelsPerFile = 0;
};

std::vector<std::string> words(const std::string& v) {
    std::vector<std::string> w;
    std::istringstream in(v);
    for (std::string x; in >> x;) w.push_back(x);
    return w;
}
bool parseDoubles(const std::string& v, std::vector<double>& out) {
    out.clear();
    for (const auto& w : words(v)) {
        char* end = nullptr;
        errno = 0;
        const double d = std::strtod(w.c_str(), &end);
        if (end != w.c_str() + w.size() || errno == ERANGE || !std::isfinite(d)) return false;
        out.push_back(d);
    }
    return true;
}

// The slice files of `ElementDataFile = LIST [nD]` (names on the lines after it) or of a printf
// pattern (`slice%03d.raw [min [max [step]]]`), as MetaIO (ITK 5.2) reads them. MetaIO skips a
// slice file it cannot open, and a name line it cannot read, and leaves those voxels zero,
// without an error; its pattern goes to sprintf unchecked, and a step of 0 loops for ever.
// So the forms are checked here, and anything MetaIO would not read in full is refused: every
// name present (on a line of its own that ends in a newline: MetaIO drops a last line without
// one), no leading blank, no name longer than MetaIO's 1024-byte line; a pattern with one
// integer conversion (%d, %i, %0Nd) and nothing else after a '%', integer bounds, a positive
// step, as many files as slices. The files' sizes are checked by the caller.
void sliceFiles(const fs::path& path, std::istream& rest, const std::vector<std::int64_t>& dimSize, MetaHeader& h) {
    const auto ndims = static_cast<int>(dimSize.size());
    const std::string where = path.string() + ": ElementDataFile '" + h.dataFile + "': ";
    const auto w = words(h.dataFile);
    auto integer = [&](const std::string& word) {
        char* end = nullptr;
        errno = 0;
        const long v = std::strtol(word.c_str(), &end, 10);
        if (end != word.c_str() + word.size() || errno == ERANGE || v < -1000000000L || v > 1000000000L)
            throw FormatError(where + "'" + word + "' is not an integer");
        return static_cast<int>(v);
    };
    auto product = [&](int from, int to) {
        std::int64_t p = 1;
        for (int a = from; a < to; ++a) p *= dimSize[static_cast<std::size_t>(a)];
        return p;
    };
    const fs::path folder = path.parent_path();
    auto resolve = [&](const std::string& name) { return fs::path(name).is_absolute() ? fs::path(name) : folder / name; };
    if (h.dataFile.rfind("LIST", 0) == 0) {
        if (w[0] != "LIST" || w.size() > 2) throw FormatError(where + "expected 'LIST' or 'LIST nD'");
        int fileDims = w.size() > 1 ? integer(w[1].substr(0, w[1].find_first_of("Dd"))) : ndims - 1;
        if (fileDims < 0) throw FormatError(where + "a slice file cannot have " + w[1] + " dimensions");
        if (fileDims == 0 || fileDims > ndims) fileDims = ndims - 1;
        // n = NDims: MetaIO reads a count it never set (its sub-quantity past the last axis).
        if (fileDims == ndims) throw FormatError(where + "slice files of as many dimensions as the image are not supported");
        const std::int64_t files = product(fileDims, ndims);
        h.voxelsPerFile = product(0, fileDims);
        std::string line;
        for (std::int64_t i = 0; i < files; ++i) {
            const bool got = static_cast<bool>(std::getline(rest, line));
            if (!got || rest.eof())
                throw FormatError(where + "the header lists " + std::to_string(i) + " slice files, the volume needs " +
                                  std::to_string(files) + " (each name on a line of its own)");
            if (line.size() >= 1023) // MetaIO's getline into 1024 bytes fails on it, blanks included
                throw FormatError(where + "slice file name line " + std::to_string(i + 1) + " is longer than 1022 bytes");
            while (!line.empty() && (std::isspace(static_cast<unsigned char>(line.back())) ||
                                     !std::isprint(static_cast<unsigned char>(line.back()))))
                line.pop_back();
            if (line.empty() || std::isspace(static_cast<unsigned char>(line.front())))
                throw FormatError(where + "slice file name " + std::to_string(i + 1) + " is empty or starts with a blank");
            h.sliceFiles.push_back(resolve(line));
        }
        return;
    }
    // A pattern.
    if (w.size() > 4) throw FormatError(where + "a pattern with blanks in the file name is not supported");
    const std::string& fmt = w[0];
    int conversions = 0;
    for (std::size_t i = 0; i < fmt.size(); ++i) {
        if (fmt[i] != '%') continue;
        std::size_t j = i + 1;
        while (j < fmt.size() && std::isdigit(static_cast<unsigned char>(fmt[j]))) ++j;
        if (j == fmt.size() || (fmt[j] != 'd' && fmt[j] != 'i') || ++conversions > 1 || j - i > 4)
            throw FormatError(where + "the pattern must hold one integer conversion (%d, %i or %0Nd) and no other '%'");
        i = j;
    }
    const int slices = static_cast<int>(dimSize.back());
    int minV = 1, maxV = slices, step = 1;
    if (w.size() >= 2) {
        minV = integer(w[1]);
        maxV = minV + slices - 1;
    }
    if (w.size() >= 3) {
        maxV = integer(w[2]);
        step = (maxV - minV) / slices;
    }
    if (w.size() >= 4) step = integer(w[3]);
    if (step <= 0) throw FormatError(where + "the step between slice numbers must be positive");
    const std::int64_t named = maxV < minV ? 0 : 1 + (static_cast<std::int64_t>(maxV) - minV) / step;
    if (named < slices)
        throw FormatError(where + "names " + std::to_string(named) + " slice files, the volume has " +
                          std::to_string(slices) + " slices");
    h.voxelsPerFile = product(0, ndims - 1);
    for (int k = 0; k < slices; ++k) {
        char name[1100];
        const int n = std::snprintf(name, sizeof name, fmt.c_str(), minV + k * step);
        if (n < 0 || n >= 1023) throw FormatError(where + "a slice file name longer than 1022 bytes");
        h.sliceFiles.push_back(resolve(name));
    }
}

MetaHeader readMetaHeader(const fs::path& path) {
    MetaHeader h;
    std::ifstream in(path, std::ios::binary);
    std::string line;
    std::size_t total = 0;
    constexpr std::size_t kMaxHeader = 64u << 20;
    std::vector<std::pair<std::string, std::string>> fields;
    bool sawData = false;
    while (std::getline(in, line)) {
        total += line.size() + 1;
        if (total > kMaxHeader) throw FormatError(path.string() + ": MetaImage header is absurdly long");
        const auto eq = line.find('=');
        if (eq == std::string::npos) continue;
        std::string key = line.substr(0, eq);
        while (!key.empty() && std::isspace(static_cast<unsigned char>(key.back()))) key.pop_back();
        while (!key.empty() && std::isspace(static_cast<unsigned char>(key.front()))) key.erase(key.begin());
        std::string value = line.substr(eq + 1);
        while (!value.empty() && std::isspace(static_cast<unsigned char>(value.back()))) value.pop_back();
        while (!value.empty() && std::isspace(static_cast<unsigned char>(value.front()))) value.erase(value.begin());
        fields.emplace_back(key, value);
        if (key == "ElementDataFile") {
            sawData = true;
            break;
        }
    }
    if (!sawData) throw FormatError(path.string() + ": MetaImage header has no ElementDataFile field (truncated?)");
    h.headerBytes = total;
    auto find = [&](const char* k) -> const std::string* {
        for (const auto& [key, v] : fields)
            if (key == k) return &v;
        return nullptr;
    };
    const std::string* nd = find("NDims");
    if (!nd) throw FormatError(path.string() + ": MetaImage header has no NDims field");
    const int ndims = std::atoi(nd->c_str());
    if (ndims < 2 || ndims > 4 || words(*nd).size() != 1)
        throw FormatError(path.string() + ": NDims = " + *nd + " is not 2, 3 or 4");
    const std::string* ds = find("DimSize");
    if (!ds) throw FormatError(path.string() + ": MetaImage header has no DimSize field");
    const auto dw = words(*ds);
    if (dw.size() != static_cast<std::size_t>(ndims))
        throw FormatError(path.string() + ": DimSize must list " + std::to_string(ndims) + " sizes");
    std::array<std::int64_t, 3> dims{1, 1, 1};
    std::vector<std::int64_t> dimSize;
    for (std::size_t a = 0; a < dw.size(); ++a) {
        char* end = nullptr;
        errno = 0;
        const long long d = std::strtoll(dw[a].c_str(), &end, 10);
        if (end != dw[a].c_str() + dw[a].size() || errno == ERANGE || d <= 0)
            throw FormatError(path.string() + ": DimSize '" + *ds + "' must be positive integers");
        if (a < 3) dims[a] = d;
        else if (d != 1) throw FormatError(path.string() + ": a 4-D image with more than one volume");
        dimSize.push_back(d);
    }
    try {
        checkVolumeSize(dims, sizeof(std::int16_t));
    } catch (const InputError& e) {
        throw FormatError(path.string() + ": " + e.what());
    }
    std::vector<double> nums;
    for (const char* k : {"ElementSpacing", "ElementSize"}) {
        if (const std::string* v = find(k)) {
            if (!parseDoubles(*v, nums) || nums.size() != static_cast<std::size_t>(ndims))
                throw FormatError(path.string() + ": " + k + " '" + *v + "' must be " + std::to_string(ndims) +
                                  " finite numbers");
            for (double x : nums)
                if (!(x > 0.0)) throw FormatError(path.string() + ": " + k + " '" + *v + "' must be positive");
        }
    }
    for (const char* k : {"Offset", "Origin", "Position", "TransformMatrix", "Rotation", "Orientation"}) {
        if (const std::string* v = find(k))
            if (!parseDoubles(*v, nums))
                throw FormatError(path.string() + ": " + k + " '" + *v + "' holds a value that is not a finite number");
    }
    if (const std::string* c = find("CompressedData")) h.compressed = (*c == "True" || *c == "true" || *c == "1");
    if (const std::string* c = find("HeaderSize")) {
        // An integer: MetaIO reads it as a double, so "1e3" would be 1000 there and 1 to atoll.
        char* end = nullptr;
        errno = 0;
        h.headerSize = std::strtoll(c->c_str(), &end, 10);
        if (c->empty() || end != c->c_str() + c->size() || errno == ERANGE || h.headerSize < -1)
            throw FormatError(path.string() + ": HeaderSize '" + *c + "' must be an integer of -1 or more");
    }
    h.dataFile = *find("ElementDataFile");
    h.local = h.dataFile == "LOCAL" || h.dataFile == "Local" || h.dataFile == "local";
    if (!h.local && !h.oneDataFile()) {
        if (h.compressed)
            throw FormatError(path.string() + ": compressed slice files (ElementDataFile LIST or a pattern) are not supported");
        sliceFiles(path, in, dimSize, h);
    }
    for (int a = 0; a < 3; ++a) {
        const std::string* v = find(detail::rectilinearFieldName(a));
        if (!v) continue;
        if (!parseDoubles(*v, nums))
            throw FormatError(path.string() + ": " + detail::rectilinearFieldName(a) +
                              " holds a value that is not a finite number");
        if (nums.size() != static_cast<std::size_t>(dims[static_cast<std::size_t>(a)]))
            throw FormatError(path.string() + ": " + detail::rectilinearFieldName(a) + " must list exactly " +
                              std::to_string(dims[static_cast<std::size_t>(a)]) + " coordinates");
        h.rect[static_cast<std::size_t>(a)] = nums;
    }
    return h;
}

template <class T>
void convertToHu(const fs::path& path, const itk::ImageIOBase::Pointer& io, std::size_t count, std::int16_t* dst) {
    using Image = itk::Image<T, 3>;
    auto reader = itk::ImageFileReader<Image>::New();
    reader->SetImageIO(io);
    reader->SetFileName(path.string());
    reader->Update();
    const T* src = reader->GetOutput()->GetBufferPointer();
    if (reader->GetOutput()->GetBufferedRegion().GetNumberOfPixels() != count)
        throw FormatError(path.string() + ": the pixel data does not match the header's dimensions");
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (std::size_t i = 0; i < count; ++i) {
        const double v = static_cast<double>(src[i]);
        if constexpr (std::is_floating_point_v<T>) {
            if (!std::isfinite(v)) throw FormatError(path.string() + ": voxel " + std::to_string(i) + " is not finite");
        }
        lo = std::min(lo, v);
        hi = std::max(hi, v);
        const double r = std::is_floating_point_v<T> ? std::nearbyint(v) : v;
        dst[i] = static_cast<std::int16_t>(std::clamp(r, -32768.0, 32767.0));
    }
    if (lo < -32768.0 || hi > 32767.0) {
        std::ostringstream s;
        s << path.string() << ": values range from " << lo << " to " << hi
          << ", which does not fit int16 HU (is this a CT volume in HU?)";
        throw FormatError(s.str());
    }
}

} // namespace

namespace detail {

LoadedVolume loadItkVolume(const fs::path& path, const std::string& format) {
    const auto bytes = fileSizeOrThrow(path);
    if (bytes == 0) throw FormatError(path.string() + ": the file is empty");
    itk::ImageIOBase::Pointer io;
    if (format == "mha") io = itk::MetaImageIO::New();
    else if (format == "nrrd") io = itk::NrrdImageIO::New();
    else io = itk::NiftiImageIO::New();
    MetaHeader meta;
    if (format == "mha") meta = readMetaHeader(path);
    if (format == "nifti") checkNifti(path);
    if (format == "nrrd") checkNrrdGeometry(path);
    StderrSilencer quiet;
    itk::Object::GlobalWarningDisplayOff();
    try {
        if (!io->CanReadFile(path.string().c_str()))
            throw FormatError(path.string() + ": not a readable " + format + " file (bad or truncated header)");
        io->SetFileName(path.string());
        io->ReadImageInformation();
    } catch (const itk::ExceptionObject& e) {
        throw FormatError(path.string() + ": cannot read the header: " + oneLine(e.GetDescription()));
    }
    if (io->GetComponentType() == itk::IOComponentEnum::UNKNOWNCOMPONENTTYPE)
        throw FormatError(path.string() + ": unsupported pixel type" +
                          (format == "mha" ? std::string(" (ElementType)") : std::string()));
    const unsigned nd = io->GetNumberOfDimensions();
    if (nd < 2) throw FormatError(path.string() + ": a volume needs 3 dimensions, the file has " + std::to_string(nd));
    if (io->GetNumberOfComponents() != 1)
        throw FormatError(path.string() + ": pixels have " + std::to_string(io->GetNumberOfComponents()) +
                          " components; a CT volume has one");
    std::array<std::int64_t, 3> dims64{1, 1, 1};
    for (unsigned a = 0; a < nd; ++a) {
        const auto d = static_cast<std::int64_t>(io->GetDimensions(a));
        if (a < 3) dims64[a] = d;
        else if (d != 1)
            throw FormatError(path.string() + ": a " + std::to_string(nd) + "-D image with more than one volume");
    }
    try {
        checkVolumeSize(dims64, sizeof(std::int16_t));
    } catch (const InputError& e) {
        throw FormatError(path.string() + ": " + e.what());
    }
    const std::array<int, 3> dims{static_cast<int>(dims64[0]), static_cast<int>(dims64[1]), static_cast<int>(dims64[2])};
    glm::dvec3 spacing(1.0), origin(0.0);
    glm::dmat3 dir(1.0);
    for (unsigned a = 0; a < std::min(nd, 3u); ++a) {
        spacing[static_cast<int>(a)] = io->GetSpacing(a);
        origin[static_cast<int>(a)] = io->GetOrigin(a);
        const auto d = io->GetDirection(a); // direction of axis a
        for (unsigned r = 0; r < std::min(nd, 3u); ++r) dir[static_cast<int>(a)][static_cast<int>(r)] = d[r];
    }
    for (int a = 0; a < 3; ++a) {
        if (!(std::isfinite(spacing[a]) && spacing[a] > 0.0))
            throw FormatError(path.string() + ": spacing of axis " + std::to_string(a) + " is not a positive finite number");
        if (!std::isfinite(origin[a])) throw FormatError(path.string() + ": origin is not finite");
    }
    // Uncompressed MetaImage data must be as large as the header says (MetaIO itself accepts
    // a short file); checked before the voxel buffer is allocated.
    const std::size_t count = static_cast<std::size_t>(dims64[0] * dims64[1] * dims64[2]);
    if (format == "mha" && meta.compressed && (meta.local || meta.oneDataFile())) {
        // MetaIO inflates without checking the result: damaged or uncompressed data came back
        // as uninitialised memory. The stream must inflate to exactly the voxels.
        const auto need = static_cast<std::uint64_t>(count) * io->GetComponentSize();
        if (meta.local) checkCompressedMeta(path, meta.headerBytes, need);
        else
            checkCompressedMeta(path.parent_path() / meta.dataFile,
                                meta.headerSize > 0 ? static_cast<std::uint64_t>(meta.headerSize) : 0, need);
    }
    if (format == "mha" && !meta.compressed) {
        const auto need = static_cast<std::uintmax_t>(count) * io->GetComponentSize();
        std::uintmax_t have = 0;
        std::string dataName = path.string();
        // MetaIO seeks to HeaderSize from the start of the data file, the .mha itself for LOCAL
        // (measured: a LOCAL HeaderSize inside the header reads header text as voxels).
        const auto skip = static_cast<std::uintmax_t>(std::max<std::int64_t>(meta.headerSize, 0));
        if (meta.local) {
            if (skip > 0 && skip < meta.headerBytes)
                throw FormatError(path.string() + ": HeaderSize = " + std::to_string(skip) + " lies inside the header (" +
                                  std::to_string(meta.headerBytes) + " bytes)");
            have = bytes - std::min<std::uintmax_t>(bytes, std::max<std::uintmax_t>(meta.headerBytes, skip));
        } else if (meta.oneDataFile()) {
            const fs::path data = path.parent_path() / meta.dataFile;
            dataName = data.string();
            have = fileSizeOrThrow(data);
            have -= std::min(have, skip);
        } else {
            // Each slice file must hold its voxels (MetaIO leaves a missing one zero).
            const auto needFile = static_cast<std::uintmax_t>(meta.voxelsPerFile) * io->GetComponentSize();
            for (const fs::path& file : meta.sliceFiles) {
                std::uintmax_t size = 0;
                try {
                    size = fileSizeOrThrow(file);
                } catch (const FileError& e) {
                    throw FormatError(path.string() + ": a slice file it lists: " + e.what());
                }
                size -= std::min(size, skip);
                if (size < needFile)
                    throw FormatError(file.string() + ": a slice file of " + path.string() + " holds " +
                                      std::to_string(size) + " bytes, the header promises " + std::to_string(needFile) +
                                      " (truncated or lying header)");
            }
            have = need;
        }
        if (have < need)
            throw FormatError(dataName + ": the header promises " + std::to_string(dims[0]) + "x" +
                              std::to_string(dims[1]) + "x" + std::to_string(dims[2]) + " voxels of " +
                              std::to_string(io->GetComponentSize()) + " bytes (" + std::to_string(need) +
                              " bytes) but the file holds " + std::to_string(have) + " (truncated or lying header)");
    }

    Grid grid;
    try {
        std::array<std::vector<double>, 3> rect = meta.rect;
        if (!rect[0].empty() || !rect[1].empty() || !rect[2].empty()) {
            for (int a = 0; a < 3; ++a) {
                auto& c = rect[static_cast<std::size_t>(a)];
                if (c.empty()) {
                    c.resize(static_cast<std::size_t>(dims[static_cast<std::size_t>(a)]));
                    for (std::size_t i = 0; i < c.size(); ++i) c[i] = static_cast<double>(i) * spacing[a];
                }
            }
            grid = Grid::rectilinear(std::move(rect), origin, dir);
        } else {
            grid = Grid::uniform(dims, spacing, origin, dir);
        }
    } catch (const FormatError&) {
        throw;
    } catch (const InputError& e) {
        throw FormatError(path.string() + ": " + e.what());
    }

    LoadedVolume out{Volume(grid), path.string(), format, std::nullopt, {}, {}, {}};
    std::int16_t* dst = out.volume.data();
    using C = itk::IOComponentEnum;
    try {
        switch (io->GetComponentType()) {
        case C::UCHAR: convertToHu<unsigned char>(path, io, count, dst); break;
        case C::CHAR: convertToHu<signed char>(path, io, count, dst); break;
        case C::USHORT: convertToHu<unsigned short>(path, io, count, dst); break;
        case C::SHORT: convertToHu<short>(path, io, count, dst); break;
        case C::UINT: convertToHu<unsigned int>(path, io, count, dst); break;
        case C::INT: convertToHu<int>(path, io, count, dst); break;
        case C::ULONG: convertToHu<unsigned long>(path, io, count, dst); break;
        case C::LONG: convertToHu<long>(path, io, count, dst); break;
        case C::ULONGLONG: convertToHu<unsigned long long>(path, io, count, dst); break;
        case C::LONGLONG: convertToHu<long long>(path, io, count, dst); break;
        case C::FLOAT: convertToHu<float>(path, io, count, dst); break;
        case C::DOUBLE: convertToHu<double>(path, io, count, dst); break;
        default: throw FormatError(path.string() + ": unsupported pixel type");
        }
    } catch (const itk::ExceptionObject& e) {
        throw FormatError(path.string() + ": cannot read the voxels: " + oneLine(e.GetDescription()));
    }
    return out;
}

} // namespace detail

namespace {

LoadedVolume readVolume(const fs::path& path, const LoadOptions& options) {
    if (path.empty()) throw FileError("no volume path given");
    std::error_code ec;
    const auto st = fs::status(path, ec);
    if (ec || !fs::exists(st)) throw FileError("cannot read " + path.string() + ": no such file or folder");
    if (fs::is_directory(st)) return detail::loadDicomFolder(path, options);
    // Before anything opens it: a FIFO (or a device) would block the DICOM magic's read for good.
    if (!fs::is_regular_file(st)) throw FileError("cannot read " + path.string() + ": not a regular file");
    const std::string ext = detail::lowerExtension(path);
    const char* itkFormat = ext == ".mha" || ext == ".mhd"    ? "mha"
                            : ext == ".nrrd" || ext == ".nhdr" ? "nrrd"
                            : ext == ".nii" || ext == ".nii.gz" ? "nifti"
                                                                 : nullptr;
    // (A file that names its format by its extension is not read for the DICOM magic.)
    const bool dicom = !itkFormat && (ext == ".dcm" || ext == ".dicom" || detail::isDicomFile(path));
    // A series UID names one of a DICOM folder's series; on any other format it would be
    // ignored, and the reader would not know that the volume shown is not the one asked for.
    if (options.seriesUid && !dicom)
        throw FormatError(path.string() + ": --series " + *options.seriesUid +
                          " picks a series of a DICOM folder, and this is not DICOM");
    if (itkFormat) return detail::loadItkVolume(path, itkFormat);
    if (dicom) return detail::loadDicomFile(path, options);
    // Raw data with a JSON sidecar: X.raw + X.raw.json, or X.json.
    fs::path sidecar = path;
    sidecar += ".json";
    if (!fs::exists(sidecar, ec)) sidecar = fs::path(path).replace_extension(".json");
    if (ext != ".json" && fs::exists(sidecar, ec)) return detail::loadRawVolume(path, sidecar);
    throw FormatError(path.string() + ": unknown volume format (expected a DICOM folder, .mha, .mhd, .nrrd, .nhdr, "
                                      ".nii, .nii.gz, or raw data with a JSON sidecar " +
                      path.filename().string() + ".json)");
}

// Voxel widths a CT volume can have, with room on both sides (micro-CT's micrometres to the
// thickest slices and the gaps of a series with slices missing). Outside them the header lies
// or the file is not CT, and the millimetre-based stages would misbehave: the centerline is
// sampled every 2.5 mm, so a colon of 100 voxels of 1e6 mm took 24 GB (found by an audit).
constexpr double kMinVoxelMm = 1e-3, kMaxVoxelMm = 100.0;

void checkVoxelWidths(const LoadedVolume& l) {
    const Grid& g = l.volume.grid();
    for (int a = 0; a < 3; ++a) {
        if (g.dim(a) < 2) continue; // one slice: its width is not used
        const double lo = g.minGap(a), hi = g.maxGap(a);
        const double bad = lo < kMinVoxelMm ? lo : hi;
        if (lo < kMinVoxelMm || hi > kMaxVoxelMm)
            throw FormatError(l.source + ": " +
                              (l.format == "dicom" && a == 2 ? "a gap between slices" : "a voxel width") + " of " +
                              detail::formatDouble(bad) + " mm along axis " + std::to_string(a) +
                              ", outside the 0.001 to 100 mm vcnav reads (a lying header?)");
    }
}

} // namespace

LoadedVolume loadVolume(const fs::path& path, const LoadOptions& options) {
    LoadedVolume l = readVolume(path, options);
    checkVoxelWidths(l);
    return l;
}

} // namespace vcnav::io
