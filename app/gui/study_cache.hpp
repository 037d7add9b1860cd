#pragma once
// On-disk cache of preprocessing results, so that opening a study a second time is instant.
//
// One file per study under the cache folder (QStandardPaths::CacheLocation/preprocess by
// default), named by the SHA-1 of a key that covers everything the result depends on: the
// input (canonical path plus size and modification time of every file under it), the series
// chosen, the transfer function, the preprocessing options and the executable itself (its path,
// size and modification time: a rebuilt vcnav never reads results of older code). The format is
// a private binary dump (native byte order, a magic and a version, the key repeated inside);
// any mismatch or read error is a cache miss and the file is removed. Files are written with
// QSaveFile (temporary file and rename). Only the newest kMaxEntries files are kept, and a
// temporary that no writer has touched for ten minutes (a vcnav killed while storing) is removed.
#include "study.hpp"

#include <QString>
#include <memory>
#include <optional>

namespace vcnav::gui {

class StudyCache {
public:
    static constexpr int kMaxEntries = 4;
    explicit StudyCache(QString folder = defaultFolder());
    [[nodiscard]] static QString defaultFolder();

    // The key of a study: inputPath "" means the built-in phantom.
    [[nodiscard]] static QString makeKey(const QString& inputPath, const std::string& seriesUid,
                                         const PreprocessOptions& options);

    // nullopt on a miss (or a damaged entry, which is removed).
    [[nodiscard]] std::optional<Study> load(const QString& key) const;
    // Returns false (and leaves no partial file) when the entry cannot be written.
    bool store(const QString& key, const Study& study) const;

    [[nodiscard]] QString fileFor(const QString& key) const;
    [[nodiscard]] const QString& folder() const { return folder_; }

private:
    void prune() const;
    QString folder_;
};

} // namespace vcnav::gui
