#include "app_controller.hpp"

#include "vcnav/engine/errors.hpp"
#include "vcnav/io/atomic_file.hpp"

#include <QApplication>
#include <QDir>
#include <QIcon>
#include <QDirIterator>
#include <QFile>
#include <QFileInfo>
#include <QStandardPaths>
#include <QtConcurrent/QtConcurrentRun>

#include <algorithm>
#include <filesystem>

// Q_INIT_RESOURCE declares a function: it must be used outside any namespace.
static void initVcnavResources() { Q_INIT_RESOURCE(vcnav); }

namespace vcnav::gui {

void initApplication() {
    // The resources live in the static library vcnav_gui: register them explicitly.
    initVcnavResources();
    QCoreApplication::setOrganizationName(QStringLiteral("vcnav"));
    QCoreApplication::setApplicationName(QStringLiteral("vcnav"));
    QCoreApplication::setApplicationVersion(QStringLiteral("0.1.0"));
    QApplication::setWindowIcon(QIcon(QStringLiteral(":/icons/vcnav.svg")));
}

std::vector<TfPreset> loadTfPresets(Backend& backend) {
    std::vector<TfPreset> out;
    QStringList files;
    QDirIterator it(QStringLiteral(":/tf"), {QStringLiteral("*.json")}, QDir::Files);
    while (it.hasNext()) files << it.next();
    files.sort();
    for (const QString& f : files) {
        QFile file(f);
        if (!file.open(QIODevice::ReadOnly)) continue;
        const QByteArray json = file.readAll();
        TfPreset p;
        p.name = QFileInfo(f).completeBaseName();
        p.title = p.name;
        p.title.replace(QLatin1Char('-'), QLatin1Char(' '));
        p.title[0] = p.title[0].toUpper();
        try {
            p.tf = backend.parseTransferFunction(json.toStdString());
        } catch (const std::exception&) {
            // Presets are compiled in and tested (test_gui_controller); a preset that does not
            // parse (a build without the io reader) is left out of the menu.
            continue;
        }
        out.push_back(std::move(p));
    }
    if (std::none_of(out.begin(), out.end(), [](const TfPreset& p) { return p.name == "colon-wall"; }))
        out.insert(out.begin(), TfPreset{QStringLiteral("colon-wall"), QStringLiteral("Colon wall"),
                                         TransferFunction::colonDefault()});
    return out;
}

AppController::AppController(Backend& backend, AppSettings settings, QObject* parent)
    : QObject(parent), backend_(backend), settings_(std::move(settings)), presets_(loadTfPresets(backend)),
      loader_(backend) {
    for (const auto& p : presets_)
        if (p.name == settings_.tfPreset) {
            tf_ = p.tf;
            tfName_ = p.name;
        }
    settings_.tfPreset = tfName_;
    flight_.setSpeed(settings_.speedMmPerS);
    flight_.setRecordingSink([this](const Path& p) {
        // The recovery copy: a crash loses at most the last second of a recording (issue 8).
        // Only the frames added since the last copy are formatted here (PathText); the file is
        // written off the GUI thread. Writing the whole path here, every second, held the GUI
        // thread for about 250 ms per second an hour into a recording (108000 frames, 12 MB).
        try {
            if (flight_.recordingNumber() != recoveryRecording_) {
                recoveryText_.reset();
                recoveryRecording_ = flight_.recordingNumber();
            }
            recoveryText_.update(p);
            writeRecoveryCopy(recoveryText_.text(p, settings_.fovDeg));
        } catch (const std::exception&) {
            // The recording itself is in memory; losing the recovery copy is not worth an
            // interruption in the middle of a flight.
        }
    });

    connect(&loader_, &StudyLoader::finished, this, &AppController::onStudy);
    connect(&loader_, &StudyLoader::fieldReady, this, &AppController::onField);
    connect(&loader_, &StudyLoader::failed, this,
            [this](const QString& msg) { emit errorOccurred(tr("Cannot open the study"), msg); });
    connect(&loader_, &StudyLoader::cancelled, this, &AppController::openCancelled);
    connect(&loader_, &StudyLoader::busyChanged, this, &AppController::busyChanged);
    connect(&loader_, &StudyLoader::progress, this, &AppController::progress);
    connect(&loader_, &StudyLoader::seriesChoice, this, &AppController::seriesChoice);
    connect(&frames_, &FrameLoop::frameReady, this, &AppController::onFrame);
    connect(&flight_, &FlightController::poseChanged, this, &AppController::requestFrame);
    connect(&flight_, &FlightController::modeChanged, this, &AppController::statusChanged);

    fileJobs_.setMaxThreadCount(1);
    ticker_.setInterval(15);
    connect(&ticker_, &QTimer::timeout, this, &AppController::onTick);
    tickClock_.start();
    fpsClock_.start();
    ticker_.start();
}

AppController::~AppController() {
    // A recording being saved is written whole (an open not yet begun is skipped). A failure
    // here can only go to stderr: the window has already checked its saves (closeEvent).
    closing_.store(true);
    fileJobs_.waitForDone();
    waitForRecoveryCopy();
    shot_.waitForFinished();
    build_.waitForFinished();
    loader_.cancel();
    loader_.wait();
}

// One writer at a time, off the GUI thread; a copy that arrives while one is being written
// waits, and only the newest waiting copy is written (each holds the whole recording).
void AppController::writeRecoveryCopy(std::string text) {
    {
        std::lock_guard<std::mutex> lock(recoveryMutex_);
        recoveryNext_ = std::move(text);
        if (recoveryWriting_) return; // the running writer takes it next
        recoveryWriting_ = true;
    }
    const std::filesystem::path file = recoveryFile().toStdString();
    recoveryJob_ = QtConcurrent::run([this, file] {
        for (;;) {
            std::string next;
            {
                std::lock_guard<std::mutex> lock(recoveryMutex_);
                if (!recoveryNext_) {
                    recoveryWriting_ = false;
                    return;
                }
                next = std::move(*recoveryNext_);
                recoveryNext_.reset();
            }
            try {
                std::error_code ec;
                std::filesystem::create_directories(file.parent_path(), ec);
                io::writeFileAtomic(file, next);
            } catch (const std::exception&) {
                // As above: the recording is in memory; the next copy tries again.
            }
        }
    });
}

void AppController::waitForRecoveryCopy() {
    for (;;) {
        recoveryJob_.waitForFinished();
        std::lock_guard<std::mutex> lock(recoveryMutex_);
        if (!recoveryWriting_) return;
    }
}

QString AppController::recoveryFile() const {
    return QStandardPaths::writableLocation(QStandardPaths::AppDataLocation) +
           QStringLiteral("/recovery/last-recording.json");
}

void AppController::open(const QString& path, std::optional<std::string> seriesUid, std::string position) {
    OpenRequest r;
    r.path = path;
    r.seriesUid = std::move(seriesUid);
    r.position = std::move(position);
    r.tf = tf_;
    r.tfName = tfName_.toStdString();
    r.useCache = useCache_;
    r.askSeries = askSeries_;
    pendingPath_ = path;
    lastOpen_ = r;
    loader_.start(r);
}

void AppController::onStudy(std::shared_ptr<const Study> study) {
    try {
        auto renderer = std::shared_ptr<ViewRenderer>(
            backend_.makeRenderer(study->pre.renderVolume, study->pre.renderDistance, study->tf));
        auto camera = backend_.makeCamera(*study);
        // The old study stays alive until the render thread lets go of it.
        frames_.setRenderer(renderer, study);
        study_ = study;
        buildAgain_ = false; // a transfer-function build still running is for the old study
        field_.reset();
        tf_ = study->tf;
        tfName_ = QString::fromStdString(study->tfName);
        lastImage_ = QImage();
        flight_.setCamera(std::move(camera));
        if (!study->source.isEmpty()) settings_.addRecent(study->source);
        emit studyChanged();
        emit statusChanged();
        requestFrame();
    } catch (const std::exception& e) {
        // A cache entry whose CRC-32 holds but whose fields fail the renderer's checks (written
        // so by a bug, or by another version) would fail the same way at every opening: the
        // study is loaded and preprocessed again instead, and the new entry replaces it. Once
        // per opening, so that a study that fails when freshly built still reports its error.
        if (study->fromCache && lastOpen_.useCache && study->source == lastOpen_.path) {
            lastOpen_.useCache = false;
            // The entry was stored for this request as it stands: for a folder of several series
            // opened without naming one, io's default series, which the cache hit did not ask
            // about. Asking now would store only the chosen series' entry and leave this one.
            lastOpen_.askSeries = false;
            emit statusMessage(tr("The cached copy of the study could not be shown; preprocessing it again"));
            loader_.start(lastOpen_);
            return;
        }
        emit errorOccurred(tr("Cannot show the study"), QString::fromStdString(e.what()));
    }
}

// A renderer for the current transfer function, built off the GUI thread: building one
// (the render field quantised, a visibility bit per cell) took 0.19 s on the colon phantom and
// 0.42 s on the 512x512x98 chest CT of ../shared/data (`vcnav-cli render` prints it), growing
// with the voxel count, and the menu must not freeze for it. The old
// renderer keeps drawing until the new one is ready. Requests that come while a build runs are
// coalesced: the running build's result is dropped and one more build starts for the latest
// state, so quick clicks through the presets never pile up renderers in memory.
void AppController::installRenderer() {
    if (!study_) return;
    if (build_.isRunning()) {
        buildAgain_ = true;
        return;
    }
    buildAgain_ = false;
    auto study = study_;
    auto field = field_;
    const TransferFunction tf = tf_;
    build_ = QtConcurrent::run([this, study, field, tf] {
        std::shared_ptr<ViewRenderer> renderer;
        QString error;
        try {
            renderer = std::shared_ptr<ViewRenderer>(
                backend_.makeRenderer(study->pre.renderVolume, field ? *field : study->pre.renderDistance, tf));
        } catch (const std::bad_alloc&) {
            error = tr("Not enough memory for the renderer.");
        } catch (const std::exception& e) {
            error = QString::fromStdString(e.what());
        }
        QMetaObject::invokeMethod(
            this,
            [this, study, field, renderer, error] {
                if (buildAgain_) { // superseded while it was built
                    installRenderer();
                    return;
                }
                if (study != study_) return; // another study was opened meanwhile
                if (!error.isEmpty()) {
                    emit errorOccurred(tr("Cannot render"), error);
                    return;
                }
                struct Hold {
                    std::shared_ptr<const Study> s;
                    std::shared_ptr<const FloatField> f;
                };
                frames_.setRenderer(renderer, std::make_shared<Hold>(Hold{study, field}));
                ++renderersInstalled_;
                requestFrame();
            },
            Qt::QueuedConnection);
    });
}

void AppController::onField(std::shared_ptr<const Study> study, std::shared_ptr<const FloatField> field,
                            const TransferFunction& tf, const QString& name) {
    if (study != study_ || name != requestedTf_) return;
    field_ = std::move(field);
    tf_ = tf;
    tfName_ = name;
    settings_.tfPreset = name;
    installRenderer();
    emit statusChanged();
}

void AppController::setTfPreset(const QString& name) {
    auto it = std::find_if(presets_.begin(), presets_.end(), [&](const TfPreset& p) { return p.name == name; });
    if (it == presets_.end()) return;
    // The latest choice wins: a render field still being computed for an earlier choice is
    // dropped when it arrives (onField), also when the user went back to the current preset.
    requestedTf_ = name;
    if (name == tfName_) return;
    settings_.tfPreset = name;
    if (!study_) {
        tf_ = it->tf;
        tfName_ = name;
        emit statusChanged();
        return;
    }
    if (name.toStdString() == study_->tfName ||
        sameEmptySet(study_->tf, it->tf)) {
        // Same empty set (DESIGN.md sec. 4): the study's render field is exact for it too.
        field_.reset();
        tf_ = it->tf;
        tfName_ = name;
        installRenderer();
        emit statusChanged();
        return;
    }
    // The render field depends on the transfer function: recompute it in the background.
    loader_.retune(study_, it->tf, name.toStdString());
}

void AppController::setViewSize(QSize s) {
    if (s.width() < 1 || s.height() < 1 || s == viewSize_) return;
    viewSize_ = s;
    requestFrame();
}

void AppController::setFov(double deg) {
    settings_.fovDeg = std::clamp(deg, 20.0, 150.0);
    requestFrame();
    emit statusChanged();
}

void AppController::setRenderMode(RenderMode mode) {
    settings_.mode = mode;
    requestFrame();
    emit statusChanged();
}

void AppController::setRenderScale(double scale) {
    settings_.renderScale = std::clamp(scale, 0.25, 1.0);
    requestFrame();
}

void AppController::setSpeed(double mmPerS) {
    flight_.setSpeed(mmPerS);
    settings_.speedMmPerS = flight_.speed();
    emit statusChanged();
}

void AppController::setLockstep(bool on, double dt) {
    lockstep_ = on;
    lockstepDt_ = dt;
    if (on)
        ticker_.stop();
    else {
        tickClock_.restart();
        ticker_.start();
    }
}

ViewParams AppController::currentView() const {
    ViewParams v;
    v.pose = flight_.pose();
    v.fovDeg = settings_.fovDeg;
    v.width = std::max(16, static_cast<int>(viewSize_.width() * settings_.renderScale));
    v.height = std::max(16, static_cast<int>(viewSize_.height() * settings_.renderScale));
    return v;
}

RenderSettings AppController::currentRenderSettings() const {
    RenderSettings r;
    r.mode = settings_.mode;
    r.threads = settings_.threads;
    return r;
}

void AppController::requestFrame() {
    if (!study_ || !flight_.hasCamera()) return;
    frames_.request(currentView(), currentRenderSettings());
}

void AppController::onFrame(const FrameResult& r) {
    last_ = r;
    lastImage_ = r.image;
    ++displayed_;
    frameRate_.frameAt(fpsClock_.nsecsElapsed());
    emit frameDisplayed();
    emit statusChanged();
    if (lockstep_ && r.serial >= pathFromSerial_) {
        // One fixed step of simulated time per displayed frame; a frame is requested only when
        // the pose changes, so a still camera ends the chain (the script then stops waiting).
        flight_.tick(lockstepDt_);
    }
}

void AppController::onTick() {
    const double dt = std::min(0.1, static_cast<double>(tickClock_.nsecsElapsed()) * 1e-9);
    tickClock_.restart();
    flight_.tick(dt);
}

namespace {
// A file job's failure as the message shown (the job runs on a worker: nothing may escape it).
template <class F>
QString errorOf(F&& job) {
    try {
        job();
        return {};
    } catch (const std::bad_alloc&) {
        return QCoreApplication::translate("vcnav::gui::AppController", "Not enough memory.");
    } catch (const std::exception& e) {
        return QString::fromStdString(e.what());
    }
}
} // namespace

void AppController::saveRecording(const QString& file) {
    // The recording as it is now (a copy: the flight may record on while the file is written).
    std::shared_ptr<Path> p;
    if (const QString error = errorOf([&] { p = std::make_shared<Path>(flight_.recorded()); }); !error.isEmpty()) {
        emit errorOccurred(tr("Cannot save the recording"), error);
        return;
    }
    p->fovDeg = settings_.fovDeg;
    if (p->frames.empty()) {
        emit errorOccurred(tr("Cannot save the recording"), tr("nothing has been recorded"));
        return;
    }
    ++fileJobsQueued_;
    QtConcurrent::run(&fileJobs_, [this, file, p] {
        const QString error = errorOf([&] { backend_.writePath(file.toStdString(), *p); });
        QMetaObject::invokeMethod(
            this,
            [this, file, error] {
                --fileJobsQueued_;
                if (error.isEmpty()) {
                    emit recordingSaved(file);
                } else {
                    ++savesFailed_;
                    emit errorOccurred(tr("Cannot save the recording"), error);
                }
            },
            Qt::QueuedConnection);
    });
}

void AppController::openPath(const QString& file, bool play) {
    if (!study_) {
        emit errorOccurred(tr("Cannot open the path"), tr("open a study before playing a path"));
        return;
    }
    const std::uint64_t request = pathsAsked_.load() + 1;
    pathsAsked_.store(request);
    ++fileJobsQueued_;
    QtConcurrent::run(&fileJobs_, [this, file, request, play, study = study_] {
        auto p = std::make_shared<Path>();
        // A newer open asked for meanwhile, or the controller closing: this file is not read.
        const bool wanted = pathsAsked_.load() == request && !closing_.load();
        const QString error = !wanted ? QString() : errorOf([&] {
            *p = backend_.readPath(file.toStdString());
            if (p->frames.empty()) throw InputError(file.toStdString() + ": the path has no frames");
        });
        QMetaObject::invokeMethod(
            this,
            [this, request, file, p, error, play, study, wanted] {
                --fileJobsQueued_;
                onPathRead(request, file, wanted ? p : nullptr, error, play, study);
            },
            Qt::QueuedConnection);
    });
}

void AppController::onPathRead(std::uint64_t request, const QString& file, std::shared_ptr<Path> path,
                               const QString& error, bool play, const std::shared_ptr<const Study>& askedIn) {
    // One worker and queued calls: results arrive in the order asked.
    pathsDone_ = request;
    if (request != pathsAsked_.load() || (!path && error.isEmpty())) return; // a newer open was asked for
    if (study_ != askedIn) {
        // Another study was opened while the file was read: a path belongs to the study it was
        // asked for (opening a study ends any playback, flight.cpp).
        emit statusMessage(tr("%1 was not played: another study was opened").arg(QFileInfo(file).fileName()));
        return;
    }
    if (!error.isEmpty()) {
        emit errorOccurred(tr("Cannot open the path"), error);
        return;
    }
    // Frames requested before this belong to the view before the path (ScriptRunner and the
    // lockstep tick leave them out).
    pathFromSerial_ = frames_.lastSerial() + 1;
    flight_.loadPlayback(std::move(*path));
    if (play) flight_.play();
    emit pathOpened(file);
}

void AppController::finishFileJobs() {
    fileJobs_.waitForDone();
    // Their results, queued to this object: delivered now (errorOccurred, recordingSaved, ...).
    QCoreApplication::sendPostedEvents(this, QEvent::MetaCall);
}

namespace {
// A QImage's pixels as tightly packed RGBA rows (what Backend::writePng takes).
std::vector<std::uint8_t> rgbaOf(const QImage& image) {
    const QImage rgba = image.convertToFormat(QImage::Format_RGBA8888);
    std::vector<std::uint8_t> px(static_cast<std::size_t>(rgba.width()) * rgba.height() * 4);
    for (int y = 0; y < rgba.height(); ++y)
        std::copy_n(rgba.constScanLine(y), rgba.width() * 4, px.data() + static_cast<std::size_t>(y) * rgba.width() * 4);
    return px;
}
} // namespace

bool AppController::saveImage(const QString& path, const QImage& image) {
    try {
        const std::vector<std::uint8_t> px = rgbaOf(image);
        backend_.writePng(path.toStdString(), px, image.width(), image.height());
        return true;
    } catch (const std::exception& e) {
        emit errorOccurred(tr("Cannot save the image"), QString::fromStdString(e.what()));
        return false;
    }
}

void AppController::saveViewScreenshot(const QString& path, QSize size, const std::vector<NamedImage>& with) {
    if (!study_) {
        emit errorOccurred(tr("Cannot save the screenshot"), tr("No study is open."));
        return;
    }
    if (size.isEmpty()) size = viewSize_;
    // Every file of the set is staged (checked: its folder exists, no two are one file) before
    // any work, written under a temporary name beside its target, and renamed into place only
    // when all were written: a second file that cannot be written (a full disk) leaves neither.
    auto tx = std::make_shared<io::OutputTransaction>();
    struct Staged {
        std::filesystem::path file;
        std::vector<std::uint8_t> rgba;
        QSize size;
    };
    auto files = std::make_shared<std::vector<Staged>>();
    QStringList targets;
    std::filesystem::path viewFile;
    try {
        viewFile = tx->stageFile(path.toStdString());
        targets << path;
        for (const NamedImage& n : with) {
            files->push_back({tx->stageFile(n.path.toStdString()), rgbaOf(n.image), n.image.size()});
            targets << n.path;
        }
    } catch (const std::exception& e) {
        emit errorOccurred(tr("Cannot save the screenshot"), QString::fromStdString(e.what()));
        return;
    }
    auto writeAll = [this, tx, files, viewFile](const std::vector<std::uint8_t>& view, QSize viewSize) {
        tx->write([&] {
            backend_.writePng(viewFile, view, viewSize.width(), viewSize.height());
            for (const Staged& f : *files) backend_.writePng(f.file, f.rgba, f.size.width(), f.size.height());
        });
    };
    const ViewParams shown = currentView();
    if (!lastImage_.isNull() && lastImage_.size() == size && last_.view.pose.eye == shown.pose.eye &&
        last_.view.pose.forward == shown.pose.forward) {
        try {
            writeAll(rgbaOf(lastImage_), lastImage_.size());
        } catch (const std::exception& e) {
            emit errorOccurred(tr("Cannot save the screenshot"), QString::fromStdString(e.what()));
            return;
        }
        for (const QString& t : targets) emit screenshotSaved(t);
        return;
    }
    // Offscreen, by the same engine, with its own renderer (a first frame: no LEAP history).
    ViewParams view = shown;
    view.width = size.width();
    view.height = size.height();
    const RenderSettings rs = currentRenderSettings();
    auto study = study_;
    auto field = field_;
    const TransferFunction tf = tf_;
    shot_.waitForFinished();
    shot_ = QtConcurrent::run([this, targets, view, rs, study, field, tf, writeAll] {
        QString error;
        try {
            auto r = backend_.makeRenderer(study->pre.renderVolume, field ? *field : study->pre.renderDistance, tf);
            Frame f;
            r->render(view, rs, f, nullptr);
            writeAll(f.rgba, QSize(f.width, f.height));
        } catch (const std::bad_alloc&) {
            error = tr("Not enough memory for an image of %1 x %2.").arg(view.width).arg(view.height);
        } catch (const std::exception& e) {
            error = QString::fromStdString(e.what());
        }
        QMetaObject::invokeMethod(
            this,
            [this, targets, error] {
                if (!error.isEmpty())
                    emit errorOccurred(tr("Cannot save the screenshot"), error);
                else
                    for (const QString& t : targets) emit screenshotSaved(t);
            },
            Qt::QueuedConnection);
    });
}

} // namespace vcnav::gui
