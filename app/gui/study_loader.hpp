#pragma once
// Opens a study in the background: the disk cache, else load (io) and preprocess (engine),
// reporting progress and accepting cancellation. Lives on the GUI thread; the work runs on a
// thread of QThreadPool and its results come back as queued signals.
//
// A folder with several DICOM series: the first pass loads the series io chooses and, when the
// request named none and others exist, stops with seriesChoice(); the owner asks the reader
// and calls continueWith() (the same series: preprocessing goes on with the volume already
// read) or start() again with the chosen UID.
#include "backend.hpp"
#include "study.hpp"
#include "study_cache.hpp"

#include <QFuture>
#include <QObject>
#include <QString>
#include <QTimer>

#include <functional>

#include <atomic>
#include <memory>
#include <mutex>
#include <optional>

namespace vcnav::gui {

struct OpenRequest {
    QString path; // "" = the built-in colon phantom
    std::optional<std::string> seriesUid;
    TransferFunction tf = TransferFunction::colonDefault();
    std::string tfName = "colon-wall";
    bool cleansing = true;
    bool useCache = true;
    bool askSeries = true; // false: take io's default series without asking (scripted runs)
    // --position: how the patient lay, overriding the volume's own Patient Position ("": the
    // volume's, else supine). Part of the cache key; the volume's own follows from its files.
    std::string position;
};

// Progress that the worker threads write and the GUI thread polls (thread-safe).
class ProgressBridge final : public Progress {
public:
    void report(std::string_view stage, double fraction) override;
    [[nodiscard]] bool cancelled() const override { return cancel_.load(); }
    void cancel() { cancel_.store(true); }
    void snapshot(QString* stage, double* fraction) const;

private:
    std::atomic<bool> cancel_{false};
    mutable std::mutex mutex_;
    std::string stage_ = "starting";
    double fraction_ = 0.0;
};

class StudyLoader : public QObject {
    Q_OBJECT
public:
    // backend is borrowed and must outlive the loader.
    explicit StudyLoader(Backend& backend, QObject* parent = nullptr);
    ~StudyLoader() override; // cancels and waits for the running job

    void setCache(std::optional<StudyCache> cache) { cache_ = std::move(cache); } // nullopt: no cache
    // Starts opening (a running job is cancelled first; its result is dropped).
    void start(const OpenRequest& request);
    // After seriesChoice(): go on with the series already loaded.
    void continueWith();
    // The render distance field for another transfer function (emits fieldReady or failed).
    void retune(std::shared_ptr<const Study> study, const TransferFunction& tf, const std::string& name);
    void cancel();
    [[nodiscard]] bool busy() const { return busy_; }
    // Blocks until the running job ended (tests and shutdown).
    void wait();

signals:
    void progress(const QString& stage, double fraction);
    void seriesChoice(const vcnav::io::SeriesInfo& loaded, const std::vector<vcnav::io::SeriesInfo>& others);
    void finished(std::shared_ptr<const vcnav::gui::Study> study);
    void fieldReady(std::shared_ptr<const vcnav::gui::Study> study, std::shared_ptr<const vcnav::FloatField> field,
                    const vcnav::TransferFunction& tf, const QString& name);
    void failed(const QString& message);
    void cancelled();
    void busyChanged(bool busy);

private:
    std::pair<std::uint64_t, std::shared_ptr<ProgressBridge>> begin();
    void setBusy(bool b);
    void finishJob(std::uint64_t generation, std::function<void()> deliver);
    void runGuarded(std::uint64_t generation, const std::function<void()>& job);
    std::shared_ptr<Study> buildStudy(const OpenRequest& request, io::LoadedVolume& loaded, ProgressBridge& progress);
    // The options a request asks for (what the cache key covers).
    [[nodiscard]] static PreprocessOptions requestOptions(const OpenRequest& request);

    Backend& backend_;
    std::optional<StudyCache> cache_ = StudyCache();
    QFuture<void> future_;
    std::shared_ptr<ProgressBridge> progress_;
    QTimer poll_;
    bool busy_ = false;
    std::uint64_t generation_ = 0;
    OpenRequest request_;
    std::shared_ptr<io::LoadedVolume> pendingVolume_; // between seriesChoice() and continueWith()
};

} // namespace vcnav::gui
