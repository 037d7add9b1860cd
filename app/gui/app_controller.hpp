#pragma once
// The application without its widgets: owns the open study, the loader, the render thread and
// the flight, and the settings. The main window is a thin view of it; the GUI tests and the
// scripted command line drive it directly.
//
// Ownership: AppController borrows the Backend (it must outlive the controller). The study is
// a shared_ptr<const Study>: the render thread, the offscreen screenshot job and the views
// each hold a reference while they use it.
#include "backend.hpp"
#include "flight.hpp"
#include "frame_loop.hpp"
#include "frame_rate.hpp"
#include "settings.hpp"
#include "study_loader.hpp"

#include "vcnav/io/json_files.hpp"

#include <QElapsedTimer>
#include <QFuture>
#include <QImage>
#include <QObject>
#include <QSize>
#include <QThreadPool>
#include <QTimer>

#include <atomic>
#include <cstdint>
#include <memory>
#include <mutex>
#include <optional>
#include <string>
#include <vector>

namespace vcnav::gui {

// Resources, organisation and application names (QSettings, QStandardPaths): call once after
// the QApplication is built (main and the GUI tests).
void initApplication();

struct TfPreset {
    QString name;  // file stem: "colon-wall"
    QString title; // menu text
    TransferFunction tf;
};
// The presets in resources/tf/*.json (compiled into the executable as :/tf/).
[[nodiscard]] std::vector<TfPreset> loadTfPresets(Backend& backend);

class AppController : public QObject {
    Q_OBJECT
public:
    AppController(Backend& backend, AppSettings settings, QObject* parent = nullptr);
    ~AppController() override;

    Backend& backend() { return backend_; }
    StudyLoader& loader() { return loader_; }
    FrameLoop& frames() { return frames_; }
    FlightController& flight() { return flight_; }
    [[nodiscard]] const AppSettings& settings() const { return settings_; }
    AppSettings& mutableSettings() { return settings_; }
    [[nodiscard]] std::shared_ptr<const Study> study() const { return study_; }
    [[nodiscard]] const std::vector<TfPreset>& tfPresets() const { return presets_; }

    // Opening. path "" = the built-in phantom. Errors arrive as errorOccurred().
    // position: how the patient lay (vcnav --position), overriding the volume's own; "" keeps it.
    void open(const QString& path, std::optional<std::string> seriesUid = std::nullopt, std::string position = {});
    void openPhantom() { open(QString()); }
    void cancelOpen() { loader_.cancel(); }
    void setAskSeries(bool ask) { askSeries_ = ask; }
    [[nodiscard]] const QString& pendingPath() const { return pendingPath_; } // the last open()
    void setUseCache(bool use) { useCache_ = use; }

    // View settings (persisted by the owner through settings()).
    void setViewSize(QSize devicePixels);
    void setFov(double deg);
    void setRenderMode(RenderMode mode);
    void setRenderScale(double scale);
    void setSpeed(double mmPerS);
    void setTfPreset(const QString& name);
    [[nodiscard]] QString currentTfName() const { return tfName_; }

    // The frame loop: ticking with wall-clock time, or one fixed step per displayed frame
    // (lockstep; scripted runs, so a flight of N frames is the same on every machine).
    void setLockstep(bool on, double dtSeconds = 1.0 / 30.0);
    [[nodiscard]] bool lockstep() const { return lockstep_; }
    void requestFrame();
    [[nodiscard]] const QImage& lastImage() const { return lastImage_; }
    [[nodiscard]] const FrameResult& lastFrame() const { return last_; }
    [[nodiscard]] std::uint64_t framesDisplayed() const { return displayed_; }
    // Renderers installed for a change of transfer function (built off the GUI thread).
    [[nodiscard]] std::uint64_t renderersInstalled() const { return renderersInstalled_; }
    [[nodiscard]] double framesPerSecond() const { return frameRate_.fps(); }
    [[nodiscard]] ViewParams currentView() const;
    [[nodiscard]] RenderSettings currentRenderSettings() const;

    // Files. The callers (the window's dialogs, the script) have already confirmed overwriting:
    // see messages.hpp. Path files are read and written off the GUI thread, one job at a time
    // in the order asked (a save, then an open of the same file, reads what was saved): an
    // hour's recording is 12 MB, 0.03 s to parse (0.35-0.6 s before parsePath's one-pass
    // route) and 0.2 s to format, which held the window still when done here. Each ends in a signal: recordingSaved or pathOpened, or
    // errorOccurred. The recording is saved as it is when asked.
    void saveRecording(const QString& path);
    // Loads the path for playback when it has been read (and plays it when `play`). The newest
    // request wins (an older one not yet read is skipped); a path read after another study was
    // opened is not played (statusMessage says so).
    void openPath(const QString& path, bool play = true);
    [[nodiscard]] bool pathOpening() const { return pathsAsked_.load() != pathsDone_; }
    [[nodiscard]] bool fileJobsPending() const { return fileJobsQueued_ > 0; }
    // Waits for every path job and delivers its signals now (closing: a save that fails is shown
    // while the window can still be kept open; savesFailed() counts them).
    void finishFileJobs();
    [[nodiscard]] std::uint64_t savesFailed() const { return savesFailed_; }
    // Frames of a serial below this were requested before the path now played was loaded.
    [[nodiscard]] std::uint64_t pathFromSerial() const { return pathFromSerial_; }
    // The endoluminal view as PNG: size empty = the last frame as shown; otherwise rendered
    // offscreen at that size by the same engine, in the background (screenshotSaved or
    // errorOccurred follow). `with`: more images saved in the same set (the window's, for a
    // scripted run): all files are written or none is; screenshotSaved follows for each.
    struct NamedImage {
        QString path;
        QImage image;
    };
    void saveViewScreenshot(const QString& path, QSize size = {}, const std::vector<NamedImage>& with = {});
    bool saveImage(const QString& path, const QImage& image);
    [[nodiscard]] QString recoveryFile() const;
    // Until the recovery copies handed to the background writer are on disk (tests, closing).
    void waitForRecoveryCopy();

signals:
    void studyChanged();
    void frameDisplayed();
    void statusChanged();
    void busyChanged(bool busy);
    void progress(const QString& stage, double fraction);
    void seriesChoice(const vcnav::io::SeriesInfo& loaded, const std::vector<vcnav::io::SeriesInfo>& others);
    void errorOccurred(const QString& title, const QString& message);
    void screenshotSaved(const QString& path);
    void recordingSaved(const QString& path);
    void pathOpened(const QString& path); // the flight is in playback (playing if asked)
    void statusMessage(const QString& message); // for the status bar
    void openCancelled();

private:
    void onStudy(std::shared_ptr<const Study> study);
    void onField(std::shared_ptr<const Study> study, std::shared_ptr<const FloatField> field,
                 const TransferFunction& tf, const QString& name);
    void onFrame(const FrameResult& r);
    void installRenderer();
    void onTick();

    Backend& backend_;
    AppSettings settings_;
    std::vector<TfPreset> presets_;
    StudyLoader loader_;
    FrameLoop frames_;
    FlightController flight_;
    std::shared_ptr<const Study> study_;
    std::shared_ptr<const FloatField> field_; // render field for tf_ when it is not the study's
    TransferFunction tf_ = TransferFunction::colonDefault();
    QString tfName_ = QStringLiteral("colon-wall");
    QString requestedTf_; // the preset last chosen (setTfPreset)
    QSize viewSize_{640, 480};
    bool askSeries_ = true, useCache_ = true;
    bool lockstep_ = false;
    double lockstepDt_ = 1.0 / 30.0;
    QTimer ticker_;
    QElapsedTimer tickClock_, fpsClock_;
    QImage lastImage_;
    FrameResult last_;
    std::uint64_t displayed_ = 0;
    FrameRate frameRate_;
    QString pendingPath_;
    OpenRequest lastOpen_; // the last open(), for opening again without the cache
    // The recording's recovery copy: its text kept between copies, and one background writer.
    void writeRecoveryCopy(std::string text);
    io::PathText recoveryText_;
    std::uint64_t recoveryRecording_ = 0;
    std::mutex recoveryMutex_;
    std::optional<std::string> recoveryNext_; // the newest copy not yet taken by the writer
    bool recoveryWriting_ = false;
    QFuture<void> recoveryJob_;
    QFuture<void> shot_;  // the offscreen screenshot in flight
    // Path files: one worker, so jobs run in the order asked. pathsAsked_/pathsDone_ count the
    // opens asked for (written by the GUI thread, read by the worker too: it skips a superseded
    // open) and those whose result has arrived (GUI thread only).
    QThreadPool fileJobs_;
    std::atomic<std::uint64_t> pathsAsked_{0};
    std::uint64_t pathsDone_ = 0;
    int fileJobsQueued_ = 0; // asked for, result not yet delivered (GUI thread)
    std::uint64_t savesFailed_ = 0, pathFromSerial_ = 0;
    std::atomic<bool> closing_{false};
    void onPathRead(std::uint64_t request, const QString& file, std::shared_ptr<Path> path, const QString& error,
                    bool play, const std::shared_ptr<const Study>& askedIn);
    QFuture<void> build_; // a renderer being built for a new transfer function (installRenderer)
    bool buildAgain_ = false;
    std::uint64_t renderersInstalled_ = 0;
};

} // namespace vcnav::gui
