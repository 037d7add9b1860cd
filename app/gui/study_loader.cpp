#include "study_loader.hpp"

#include "vcnav/engine/errors.hpp"
#include "vcnav/engine/patient_position.hpp"
#include "vcnav/engine/preprocess.hpp"

#include <QElapsedTimer>
#include <QFileInfo>
#include <QtConcurrent/QtConcurrentRun>

namespace vcnav::gui {

void ProgressBridge::report(std::string_view stage, double fraction) {
    std::lock_guard lock(mutex_);
    stage_.assign(stage);
    fraction_ = fraction;
}

void ProgressBridge::snapshot(QString* stage, double* fraction) const {
    std::lock_guard lock(mutex_);
    *stage = QString::fromStdString(stage_);
    *fraction = fraction_;
}

StudyLoader::StudyLoader(Backend& backend, QObject* parent) : QObject(parent), backend_(backend) {
    poll_.setInterval(100);
    connect(&poll_, &QTimer::timeout, this, [this] {
        if (!progress_) return;
        QString stage;
        double fraction = 0.0;
        progress_->snapshot(&stage, &fraction);
        emit progress(stage, fraction);
    });
}

StudyLoader::~StudyLoader() {
    cancel();
    wait();
}

void StudyLoader::cancel() {
    if (progress_) progress_->cancel();
}

void StudyLoader::wait() { future_.waitForFinished(); }

void StudyLoader::setBusy(bool b) {
    if (b == busy_) return;
    busy_ = b;
    if (b)
        poll_.start();
    else
        poll_.stop();
    emit busyChanged(b);
}

std::pair<std::uint64_t, std::shared_ptr<ProgressBridge>> StudyLoader::begin() {
    // One job at a time: the previous one is cancelled and awaited (its queued results carry
    // an old generation number and are dropped).
    cancel();
    wait();
    const std::uint64_t gen = ++generation_;
    progress_ = std::make_shared<ProgressBridge>();
    setBusy(true);
    return {gen, progress_};
}

void StudyLoader::finishJob(std::uint64_t generation, std::function<void()> deliver) {
    QMetaObject::invokeMethod(
        this,
        [this, generation, deliver = std::move(deliver)] {
            if (generation != generation_) return;
            setBusy(false);
            deliver();
        },
        Qt::QueuedConnection);
}

void StudyLoader::runGuarded(std::uint64_t gen, const std::function<void()>& job) {
    try {
        job();
    } catch (const Cancelled&) {
        finishJob(gen, [this] { emit cancelled(); });
    } catch (const std::bad_alloc&) {
        finishJob(gen, [this] { emit failed(tr("Not enough memory for this study.")); });
    } catch (const std::exception& e) {
        const QString msg = QString::fromStdString(e.what());
        finishJob(gen, [this, msg] { emit failed(msg); });
    }
}

PreprocessOptions StudyLoader::requestOptions(const OpenRequest& request) {
    PreprocessOptions options;
    options.cleansing = request.cleansing;
    options.tf = request.tf;
    if (!request.position.empty()) {
        const auto up = upFromPatientPosition(request.position);
        if (!up) throw InputError("'" + request.position + "' is not a patient position");
        options.segmentation.upWorld = *up;
    }
    return options;
}

std::shared_ptr<Study> StudyLoader::buildStudy(const OpenRequest& request, io::LoadedVolume& loaded,
                                               ProgressBridge& progress) {
    const PreprocessOptions options = requestOptions(request);
    // The volume's own position when none was asked for. The cache key (made before the volume
    // is read) leaves it out: it follows from the files, which the key covers.
    PreprocessOptions run = options;
    // (requestOptions has refused a request.position that is none.)
    const PositionChoice choice =
        *choosePatientPosition(request.position.empty() ? std::nullopt : std::optional<std::string_view>(request.position),
                               loaded.patientPosition);
    run.segmentation.upWorld = choice.up;
    std::string position;
    switch (choice.source) {
    case PositionSource::Given:
        position = "the patient taken as " + describePatientPosition(request.position) + " (--position " + request.position + ")";
        break;
    case PositionSource::FromVolume:
        position = "the patient lay " + describePatientPosition(loaded.patientPosition) + " (" + loaded.patientPosition +
                   (loaded.format == "dicom" ? ", from the series)" : ")");
        break;
    case PositionSource::Default:
        position = loaded.patientPosition.empty()
                       ? std::string("no patient position in the file: taken as supine (vcnav --position to change)")
                       : "the series' patient position " + loaded.patientPosition + " is not known: taken as supine";
        break;
    }
    auto study = std::make_shared<Study>();
    study->source = request.path;
    study->title = request.path.isEmpty() ? QStringLiteral("built-in colon phantom")
                                          : QFileInfo(request.path).fileName();
    if (loaded.series && !loaded.series->description.empty())
        study->title += QStringLiteral(" - ") + QString::fromStdString(loaded.series->description);
    study->series = loaded.series;
    study->otherSeries = loaded.otherSeries;
    study->notes = loaded.notes;
    if (request.cleansing) study->notes.push_back("cleansing: " + position);
    study->tf = request.tf;
    study->tfName = request.tfName;
    study->pre = backend_.preprocess(loaded.volume, run, &progress);
    // No lumen at all (a CT without insufflated bowel, a single slice, a volume of tissue only):
    // nowhere to put the camera. Said as the segmentation says it, before the cache stores it;
    // it used to surface as the camera's "navigation field must have at least 2 voxels on every
    // axis". A lumen without a centerline (too narrow to fly) still opens for flying by hand.
    if (study->pre.lumenComponents == 0)
        throw InputError(std::string(kNoLumenFound) + ": vcnav flies through an air-filled colon (a CT colonography study)");
    study->ct = std::move(loaded.volume);
    if (cache_) {
        progress.report("writing the cache", 1.0);
        cache_->store(StudyCache::makeKey(request.path, request.seriesUid.value_or(""), options), *study);
        // Also under the UID of the series actually loaded, so that naming it later hits too.
        if (loaded.series && !request.seriesUid)
            cache_->store(StudyCache::makeKey(request.path, loaded.series->uid, options), *study);
    }
    return study;
}

void StudyLoader::start(const OpenRequest& request) {
    request_ = request;
    pendingVolume_.reset();
    auto [gen, progress] = begin();
    future_ = QtConcurrent::run([this, gen = gen, request, progress = progress] {
        runGuarded(gen, [&] {
            QElapsedTimer clock;
            clock.start();
            const PreprocessOptions options = requestOptions(request);
            if (request.useCache && cache_) {
                progress->report("reading the cache", 0.0);
                const QString key = StudyCache::makeKey(request.path, request.seriesUid.value_or(""), options);
                if (auto cached = cache_->load(key)) {
                    auto study = std::make_shared<Study>(std::move(*cached));
                    study->source = request.path;
                    study->preprocessSeconds = static_cast<double>(clock.elapsed()) / 1000.0;
                    finishJob(gen, [this, study] { emit finished(study); });
                    return;
                }
            }
            auto loaded = std::make_shared<io::LoadedVolume>();
            progress->report("loading", 0.0);
            if (request.path.isEmpty()) {
                loaded->volume = backend_.builtInPhantom();
                loaded->format = "phantom";
                loaded->patientPosition = "HFS"; // the built-in colon phantom lies supine
            } else {
                io::LoadOptions lo;
                lo.seriesUid = request.seriesUid;
                *loaded = backend_.load(request.path.toStdString(), lo);
            }
            if (progress->cancelled()) throw Cancelled();
            if (request.askSeries && !request.seriesUid && loaded->series && !loaded->otherSeries.empty()) {
                finishJob(gen, [this, loaded] {
                    pendingVolume_ = loaded;
                    emit seriesChoice(*loaded->series, loaded->otherSeries);
                });
                return;
            }
            auto study = buildStudy(request, *loaded, *progress);
            study->preprocessSeconds = static_cast<double>(clock.elapsed()) / 1000.0;
            finishJob(gen, [this, study] { emit finished(study); });
        });
    });
}

void StudyLoader::continueWith() {
    auto loaded = pendingVolume_;
    pendingVolume_.reset();
    if (!loaded) return;
    OpenRequest r = request_;
    r.seriesUid = loaded->series ? std::optional<std::string>(loaded->series->uid) : std::nullopt;
    r.askSeries = false;
    // The volume is in memory already: preprocess it without reading the files again.
    auto [gen, progress] = begin();
    future_ = QtConcurrent::run([this, gen = gen, r, loaded, progress = progress] {
        runGuarded(gen, [&] {
            QElapsedTimer clock;
            clock.start();
            auto study = buildStudy(r, *loaded, *progress);
            study->preprocessSeconds = static_cast<double>(clock.elapsed()) / 1000.0;
            finishJob(gen, [this, study] { emit finished(study); });
        });
    });
}

void StudyLoader::retune(std::shared_ptr<const Study> study, const TransferFunction& tf, const std::string& name) {
    auto [gen, progress] = begin();
    const QString qname = QString::fromStdString(name);
    future_ = QtConcurrent::run([this, gen = gen, study, tf, qname, progress = progress] {
        runGuarded(gen, [&] {
            auto field = std::make_shared<const FloatField>(
                backend_.renderDistanceFor(study->pre.renderVolume, tf, progress.get()));
            finishJob(gen, [this, study, field, tf, qname] { emit fieldReady(study, field, tf, qname); });
        });
    });
}

} // namespace vcnav::gui
