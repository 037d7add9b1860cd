#include "study_cache.hpp"

#include <QCoreApplication>
#include <QCryptographicHash>
#include <QDateTime>
#include <QDir>
#include <QDirIterator>
#include <QFile>
#include <QFileInfo>

#include <filesystem>

#include <zlib.h>
#include <QSaveFile>
#include <QStandardPaths>

#include <cstring>
#include <type_traits>

namespace vcnav::gui {
namespace {

constexpr char kMagic[8] = {'V', 'C', 'N', 'C', 'A', 'C', 'H', 'E'};
constexpr std::uint32_t kVersion = 3; // 3: a CRC-32 of every byte before it ends the entry
constexpr std::uint32_t kByteOrderMark = 0x01020304u;
// Any count read from a file is checked against this before allocating (a damaged file must
// not make us allocate terabytes).
constexpr std::uint64_t kMaxCount = std::uint64_t{1} << 36;

class Writer {
public:
    explicit Writer(QIODevice& d) : d_(d) {}
    template <class T> void pod(const T& v) {
        static_assert(std::is_trivially_copyable_v<T>);
        raw(&v, sizeof v);
    }
    void raw(const void* p, std::size_t n) {
        // QIODevice::write takes qint64; write in chunks below 1 GiB.
        const char* c = static_cast<const char*>(p);
        while (ok_ && n > 0) {
            const std::size_t chunk = std::min<std::size_t>(n, std::size_t{1} << 30);
            ok_ = d_.write(c, static_cast<qint64>(chunk)) == static_cast<qint64>(chunk);
            crc_ = ::crc32(crc_, reinterpret_cast<const Bytef*>(c), static_cast<uInt>(chunk));
            c += chunk;
            n -= chunk;
        }
    }
    void str(const std::string& s) {
        pod(static_cast<std::uint64_t>(s.size()));
        raw(s.data(), s.size());
    }
    void grid(const Grid& g) {
        for (int a = 0; a < 3; ++a) pod(static_cast<std::int32_t>(g.dim(a)));
        for (int a = 0; a < 3; ++a) {
            pod(static_cast<std::uint8_t>(g.axisUniform(a) ? 1 : 0));
            pod(g.spacing(a));
            raw(g.coords(a).data(), g.coords(a).size() * sizeof(double));
        }
        pod(g.origin());
        pod(g.direction());
    }
    template <class T> void image(const Image3<T>& img) {
        grid(img.grid());
        pod(static_cast<std::uint64_t>(img.size()));
        raw(img.data(), img.size() * sizeof(T));
    }
    void path(const Path& p) {
        pod(p.fovDeg);
        pod(static_cast<std::uint64_t>(p.frames.size()));
        for (const auto& f : p.frames) {
            pod(f.t);
            pod(f.pose.eye);
            pod(f.pose.forward);
            pod(f.pose.up);
        }
    }
    void series(const io::SeriesInfo& s) {
        str(s.uid);
        str(s.description);
        str(s.modality);
        pod(static_cast<std::int32_t>(s.slices));
    }
    [[nodiscard]] bool ok() const { return ok_; }
    [[nodiscard]] std::uint32_t crc() const { return static_cast<std::uint32_t>(crc_); }

private:
    QIODevice& d_;
    bool ok_ = true;
    uLong crc_ = ::crc32(0L, Z_NULL, 0); // of every byte written so far
};

struct ReadError {};

class Reader {
public:
    explicit Reader(QIODevice& d) : d_(d) {}
    template <class T> T pod() {
        static_assert(std::is_trivially_copyable_v<T>);
        T v;
        raw(&v, sizeof v);
        return v;
    }
    void raw(void* p, std::size_t n) {
        char* c = static_cast<char*>(p);
        while (n > 0) {
            const std::size_t chunk = std::min<std::size_t>(n, std::size_t{1} << 30);
            if (d_.read(c, static_cast<qint64>(chunk)) != static_cast<qint64>(chunk)) throw ReadError{};
            crc_ = ::crc32(crc_, reinterpret_cast<const Bytef*>(c), static_cast<uInt>(chunk));
            c += chunk;
            n -= chunk;
        }
    }
    // A count of elements of at least one byte each: never more than the bytes left in the file,
    // so a damaged length cannot make the reader allocate (and zero) gigabytes before it fails.
    std::uint64_t count() {
        const auto n = pod<std::uint64_t>();
        const qint64 left = d_.size() - d_.pos();
        if (n > kMaxCount || left < 0 || n > static_cast<std::uint64_t>(left)) throw ReadError{};
        return n;
    }
    std::string str() {
        std::string s(count(), '\0');
        raw(s.data(), s.size());
        return s;
    }
    Grid grid() {
        std::array<int, 3> dims{};
        for (auto& d : dims) {
            d = pod<std::int32_t>();
            if (d <= 0 || d > 65536) throw ReadError{};
        }
        std::array<std::vector<double>, 3> coords;
        bool allUniform = true;
        glm::dvec3 spacing{1.0};
        for (int a = 0; a < 3; ++a) {
            allUniform = (pod<std::uint8_t>() != 0) && allUniform;
            spacing[a] = pod<double>();
            coords[static_cast<std::size_t>(a)].resize(static_cast<std::size_t>(dims[static_cast<std::size_t>(a)]));
            raw(coords[static_cast<std::size_t>(a)].data(), coords[static_cast<std::size_t>(a)].size() * sizeof(double));
        }
        const auto origin = pod<glm::dvec3>();
        const auto direction = pod<glm::dmat3>();
        return allUniform ? Grid::uniform(dims, spacing, origin, direction)
                          : Grid::rectilinear(std::move(coords), origin, direction);
    }
    template <class T> Image3<T> image() {
        Image3<T> img(grid());
        if (count() != img.size()) throw ReadError{};
        raw(img.data(), img.size() * sizeof(T));
        return img;
    }
    Path path() {
        Path p;
        p.fovDeg = pod<double>();
        p.frames.resize(count());
        for (auto& f : p.frames) {
            f.t = pod<double>();
            f.pose.eye = pod<glm::dvec3>();
            f.pose.forward = pod<glm::dvec3>();
            f.pose.up = pod<glm::dvec3>();
        }
        return p;
    }
    io::SeriesInfo series() {
        io::SeriesInfo s;
        s.uid = str();
        s.description = str();
        s.modality = str();
        s.slices = pod<std::int32_t>();
        return s;
    }
    [[nodiscard]] std::uint32_t crc() const { return static_cast<std::uint32_t>(crc_); }

private:
    QIODevice& d_;
    uLong crc_ = ::crc32(0L, Z_NULL, 0); // of every byte read so far
};

void addFileStamp(QCryptographicHash& h, const QFileInfo& fi) {
    h.addData(fi.absoluteFilePath().toUtf8());
    h.addData(QByteArray::number(fi.size()));
    h.addData(QByteArray::number(fi.lastModified().toMSecsSinceEpoch()));
}

void addTf(QCryptographicHash& h, const TransferFunction& tf) {
    auto num = [&](double v) { h.addData(reinterpret_cast<const char*>(&v), sizeof v); };
    num(tf.opacityUnitMm);
    for (const auto& [hu, a] : tf.opacity) {
        num(hu);
        num(a);
    }
    h.addData("|", 1);
    for (const auto& [hu, c] : tf.color) {
        num(hu);
        num(c.r);
        num(c.g);
        num(c.b);
    }
}

} // namespace

StudyCache::StudyCache(QString folder) : folder_(std::move(folder)) {}

QString StudyCache::defaultFolder() {
    return QStandardPaths::writableLocation(QStandardPaths::CacheLocation) + QStringLiteral("/preprocess");
}

QString StudyCache::makeKey(const QString& inputPath, const std::string& seriesUid,
                            const PreprocessOptions& options) {
    QCryptographicHash h(QCryptographicHash::Sha1);
    h.addData(QByteArrayLiteral("vcnav-study-cache-1"));
    addFileStamp(h, QFileInfo(QCoreApplication::applicationFilePath()));
    if (inputPath.isEmpty()) {
        h.addData(QByteArrayLiteral("built-in colon phantom"));
    } else {
        const QFileInfo fi(inputPath);
        addFileStamp(h, QFileInfo(fi.canonicalFilePath().isEmpty() ? fi.absoluteFilePath() : fi.canonicalFilePath()));
        if (fi.isDir()) {
            // Every file below a DICOM folder, in a stable order.
            QStringList entries;
            QDirIterator it(fi.absoluteFilePath(), QDir::Files | QDir::NoDotAndDotDot | QDir::Hidden,
                            QDirIterator::Subdirectories);
            while (it.hasNext() && entries.size() < 200000) {
                it.next();
                const QFileInfo e = it.fileInfo();
                entries << e.filePath() + QLatin1Char('|') + QString::number(e.size()) + QLatin1Char('|') +
                               QString::number(e.lastModified().toMSecsSinceEpoch());
            }
            entries.sort();
            for (const auto& e : entries) h.addData(e.toUtf8());
        } else {
            // Sidecars and header/data pairs (X.raw + X.raw.json, X.mhd + X.raw, X.nhdr + data).
            const QDir dir = fi.absoluteDir();
            const QStringList siblings = dir.entryList({fi.completeBaseName() + QStringLiteral(".*"),
                                                        fi.fileName() + QStringLiteral(".*")},
                                                       QDir::Files, QDir::Name);
            for (const auto& s : siblings) addFileStamp(h, QFileInfo(dir.filePath(s)));
        }
    }
    h.addData(QByteArray::fromStdString("series=" + seriesUid));
    h.addData(options.cleansing ? "cleansing=1" : "cleansing=0");
    for (const auto& s : options.seedsWorld) h.addData(reinterpret_cast<const char*>(&s), sizeof s);
    // The up a --position asked for (the default otherwise: a volume's own follows from its files).
    h.addData(reinterpret_cast<const char*>(&options.segmentation.upWorld), sizeof options.segmentation.upWorld);
    addTf(h, options.tf);
    return QString::fromLatin1(h.result().toHex());
}

QString StudyCache::fileFor(const QString& key) const {
    return folder_ + QLatin1Char('/') + key + QStringLiteral(".vcnavcache");
}

std::optional<Study> StudyCache::load(const QString& key) const {
    // Only a regular file: opening a FIFO put there would block the loader thread for good.
    std::error_code ec;
    if (!std::filesystem::is_regular_file(fileFor(key).toStdString(), ec)) return std::nullopt;
    QFile f(fileFor(key));
    if (!f.open(QIODevice::ReadOnly)) return std::nullopt;
    try {
        Reader r(f);
        char magic[sizeof kMagic];
        r.raw(magic, sizeof magic);
        if (std::memcmp(magic, kMagic, sizeof kMagic) != 0 || r.pod<std::uint32_t>() != kVersion ||
            r.pod<std::uint32_t>() != kByteOrderMark || r.str() != key.toStdString())
            throw ReadError{};
        Study s;
        s.title = QString::fromStdString(r.str());
        if (r.pod<std::uint8_t>() != 0) s.series = r.series();
        s.otherSeries.resize(r.count());
        for (auto& o : s.otherSeries) o = r.series();
        s.notes.resize(r.count());
        for (auto& n : s.notes) n = r.str();
        s.tfName = r.str();
        s.tf.opacityUnitMm = r.pod<double>();
        s.tf.opacity.resize(r.count());
        for (auto& p : s.tf.opacity) {
            p.first = r.pod<double>();
            p.second = r.pod<double>();
        }
        s.tf.color.resize(r.count());
        for (auto& p : s.tf.color) {
            p.first = r.pod<double>();
            p.second = r.pod<glm::dvec3>();
        }
        s.ct = r.image<std::int16_t>();
        s.pre.lumen = r.image<std::uint8_t>();
        s.pre.renderVolume = r.image<std::int16_t>();
        s.pre.empty = r.image<std::uint8_t>();
        s.pre.renderDistance = r.image<float>();
        s.pre.navDistance = r.image<float>();
        s.pre.centerline = r.path();
        s.pre.timings.resize(r.count());
        for (auto& t : s.pre.timings) {
            t.stage = r.str();
            t.seconds = r.pod<double>();
        }
        s.pre.peakMemoryBytes = r.pod<std::uint64_t>();
        s.pre.lumenVolumeMl = r.pod<double>();
        s.pre.centerlineLengthMm = r.pod<double>();
        s.pre.lumenComponents = r.pod<std::int32_t>();
        s.pre.navOffset = r.pod<std::array<int, 3>>();
        s.pre.fluidVoxels = r.pod<std::uint64_t>();
        s.pre.centerlineMinClearanceVoxels = r.pod<double>();
        s.pre.notes.resize(r.count());
        for (auto& n : s.pre.notes) n = r.str();
        s.pre.components.resize(r.count());
        for (auto& c : s.pre.components) {
            c.voxels = r.pod<std::uint64_t>();
            c.volumeMl = r.pod<double>();
            c.meanAirHu = r.pod<double>();
            c.centroidWorld = r.pod<glm::dvec3>();
            c.lo = r.pod<std::array<int, 3>>();
            c.hi = r.pod<std::array<int, 3>>();
            c.voxel = r.pod<std::array<int, 3>>();
            c.reason = r.str();
        }
        if (r.pod<std::uint32_t>() != kByteOrderMark) throw ReadError{};
        // Damage that keeps the structure (a flipped voxel, a field's float) is caught here:
        // found by a GUI bad-input audit, such entries loaded as a black view or garbage slices.
        const std::uint32_t crc = r.crc();
        if (r.pod<std::uint32_t>() != crc || f.bytesAvailable() != 0) throw ReadError{};
        s.fromCache = true;
        return s;
    } catch (...) {
        // ReadError, or a Grid the engine refuses, or bad_alloc: the entry is unusable.
        f.close();
        QFile::remove(fileFor(key));
        return std::nullopt;
    }
}

bool StudyCache::store(const QString& key, const Study& s) const {
    if (!QDir().mkpath(folder_)) return false;
    QSaveFile f(fileFor(key));
    if (!f.open(QIODevice::WriteOnly)) return false;
    Writer w(f);
    w.raw(kMagic, sizeof kMagic);
    w.pod(kVersion);
    w.pod(kByteOrderMark);
    w.str(key.toStdString());
    w.str(s.title.toStdString());
    w.pod(static_cast<std::uint8_t>(s.series ? 1 : 0));
    if (s.series) w.series(*s.series);
    w.pod(static_cast<std::uint64_t>(s.otherSeries.size()));
    for (const auto& o : s.otherSeries) w.series(o);
    w.pod(static_cast<std::uint64_t>(s.notes.size()));
    for (const auto& n : s.notes) w.str(n);
    w.str(s.tfName);
    w.pod(s.tf.opacityUnitMm);
    w.pod(static_cast<std::uint64_t>(s.tf.opacity.size()));
    for (const auto& p : s.tf.opacity) {
        w.pod(p.first);
        w.pod(p.second);
    }
    w.pod(static_cast<std::uint64_t>(s.tf.color.size()));
    for (const auto& p : s.tf.color) {
        w.pod(p.first);
        w.pod(p.second);
    }
    w.image(s.ct);
    w.image(s.pre.lumen);
    w.image(s.pre.renderVolume);
    w.image(s.pre.empty);
    w.image(s.pre.renderDistance);
    w.image(s.pre.navDistance);
    w.path(s.pre.centerline);
    w.pod(static_cast<std::uint64_t>(s.pre.timings.size()));
    for (const auto& t : s.pre.timings) {
        w.str(t.stage);
        w.pod(t.seconds);
    }
    w.pod(static_cast<std::uint64_t>(s.pre.peakMemoryBytes));
    w.pod(s.pre.lumenVolumeMl);
    w.pod(s.pre.centerlineLengthMm);
    w.pod(static_cast<std::int32_t>(s.pre.lumenComponents));
    w.pod(s.pre.navOffset);
    w.pod(static_cast<std::uint64_t>(s.pre.fluidVoxels));
    w.pod(s.pre.centerlineMinClearanceVoxels);
    w.pod(static_cast<std::uint64_t>(s.pre.notes.size()));
    for (const auto& n : s.pre.notes) w.str(n);
    w.pod(static_cast<std::uint64_t>(s.pre.components.size()));
    for (const auto& c : s.pre.components) {
        w.pod(static_cast<std::uint64_t>(c.voxels));
        w.pod(c.volumeMl);
        w.pod(c.meanAirHu);
        w.pod(c.centroidWorld);
        w.pod(c.lo);
        w.pod(c.hi);
        w.pod(c.voxel);
        w.str(c.reason);
    }
    w.pod(kByteOrderMark);
    w.pod(w.crc());
    if (!w.ok()) {
        f.cancelWriting();
        return false;
    }
    const bool ok = f.commit();
    prune();
    return ok;
}

void StudyCache::prune() const {
    QDir dir(folder_);
    const auto files = dir.entryInfoList({QStringLiteral("*.vcnavcache")}, QDir::Files, QDir::Time);
    for (int i = kMaxEntries; i < files.size(); ++i) QFile::remove(files[i].absoluteFilePath());
    // QSaveFile's temporaries ("<entry>.vcnavcache.XXXXXX", hundreds of MB each) left by a vcnav
    // that was killed or crashed while storing: nothing else would ever remove them. (Where the
    // file system has O_TMPFILE, as ext4 and tmpfs do, Qt's temporary has no name and vanishes
    // with the process; NFS homes have none.) A writer still at work (this vcnav's other thread,
    // or another vcnav) keeps its temporary's modification time fresh; one untouched for ten
    // minutes has been abandoned.
    const QDateTime cutoff = QDateTime::currentDateTimeUtc().addSecs(-600);
    for (const QFileInfo& f : dir.entryInfoList({QStringLiteral("*.vcnavcache.*")}, QDir::Files | QDir::Hidden))
        if (f.lastModified().toUTC() < cutoff) QFile::remove(f.absoluteFilePath());
}

} // namespace vcnav::gui
