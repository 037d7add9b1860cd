// GUI logic without widgets: the command line, the study cache, opening good and bad files,
// cancelling preprocessing, autopilot, recording and playback, screenshot export, and the
// event loop running while frames render.
#include "app_controller.hpp"
#include "command_line.hpp"
#include "frame_rate.hpp"
#include "gl_environment.hpp"
#include "study_cache.hpp"
#include "test_backend.hpp"

#include "vcnav/engine/errors.hpp"
#include "vcnav/engine/preprocess.hpp"
#include "vcnav/io/json_files.hpp"
#include "vcnav/io/volume_io.hpp"

#include <QApplication>
#include <QDir>
#include <QElapsedTimer>
#include <QFile>
#include <QFileInfo>
#include <QSaveFile>
#include <QSignalSpy>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QTest>
#include <QVTKOpenGLNativeWidget.h>

#include <sys/stat.h> // mkfifo
#include <sys/time.h> // utimes

#include <algorithm>
#include <limits>

using namespace vcnav;
using namespace vcnav::gui;
using vcnav::gui::test::waitFor;

class TestGuiController : public QObject {
    Q_OBJECT
    QTemporaryDir dir_;
    QString tubeFile_;

    QString path(const QString& name) const { return dir_.filePath(name); }
    // A controller with the test backend and a study open, the first frame shown.
    std::unique_ptr<AppController> openTube(test::TestBackend& b, QSize view = QSize(96, 72)) {
        auto app = std::make_unique<AppController>(b, AppSettings{});
        app->setViewSize(view);
        app->open(tubeFile_);
        if (!waitFor([&] { return app->framesDisplayed() > 0; })) return nullptr;
        return app;
    }

    // Rewrites the cache entry of `file` (opened without a series UID, transfer function tf) as
    // one whose CRC-32 holds but whose render field lies on another grid than the render volume
    // (the renderer refuses it): an entry written so by a bug.
    static bool storeEntryFailingChecks(const QString& file, const TransferFunction& tf) {
        StudyCache cache;
        PreprocessOptions options;
        options.tf = tf;
        const QString key = StudyCache::makeKey(file, "", options);
        auto entry = cache.load(key);
        if (!entry) return false;
        const auto dims = entry->pre.renderVolume.grid().dims();
        entry->pre.renderDistance = FloatField(Grid::uniform({dims[0] + 1, dims[1], dims[2]}, glm::dvec3(1.0)), 1.0f);
        return cache.store(key, *entry);
    }

private slots:
    void initTestCase() {
        QVERIFY(dir_.isValid());
        tubeFile_ = path("tube.mha");
        io::writeMha(tubeFile_.toStdString(), test::tubeVolume());
    }

    void commandLine() {
        const CommandLine c = parseCommandLine({"vcnav", "ct.mha", "--autopilot", "retrograde", "--frames", "12",
                                                "--screenshot", "a.png", "--quit"});
        QCOMPARE(c.volume, QString("ct.mha"));
        QVERIFY(c.autopilot == Autopilot::Retrograde);
        QCOMPARE(c.frames, 12);
        QVERIFY(c.quit && c.scripted());
        QVERIFY(!c.endoOnly);
        QVERIFY(parseCommandLine({"vcnav", "--endo-only"}).endoOnly);
        QVERIFY(!parseCommandLine({"vcnav"}).scripted());
        QCOMPARE(QString::fromStdString(parseCommandLine({"vcnav", "ct.nii", "--position", "prone"}).position), QString("prone"));
        QVERIFY(parseCommandLine({"vcnav", "ct.nii"}).position.empty());
        for (const QStringList& bad : {QStringList{"vcnav", "--frames", "0"}, QStringList{"vcnav", "--frames"},
                                       QStringList{"vcnav", "--autopilot", "sideways"}, QStringList{"vcnav", "--bogus"},
                                       QStringList{"vcnav", "a.mha", "b.mha"}, QStringList{"vcnav", "--screenshot", "x.jpg"},
                                       QStringList{"vcnav", "--size", "10x10"}, QStringList{"vcnav", ""},
                                       QStringList{"vcnav", "--screenshot", ""}, QStringList{"vcnav", "--play", ""},
                                       QStringList{"vcnav", "--window-screenshot", ""}, QStringList{"vcnav", "--series", ""},
                                       QStringList{"vcnav", "--position", "sideways"}, QStringList{"vcnav", "--position"}})
            QVERIFY_EXCEPTION_THROWN((void)parseCommandLine(bad), InputError);
        bool help = false;
        (void)parseCommandLine({"vcnav", "--help"}, &help);
        QVERIFY(help);
    }

    void cacheRoundTrip() {
        test::TestBackend b;
        Study s;
        s.ct = test::tubeVolume();
        s.pre = b.preprocess(s.ct, {}, nullptr);
        s.title = "tube";
        s.tfName = "colon-wall";
        s.tf = TransferFunction::colonDefault();
        s.series = io::SeriesInfo{"1.2.3", "colon", "CT", 80, ""};
        StudyCache cache(path("cache"));
        const QString key = StudyCache::makeKey(tubeFile_, "", PreprocessOptions{});
        QVERIFY(cache.store(key, s));
        auto back = cache.load(key);
        QVERIFY(back.has_value());
        QVERIFY(back->fromCache);
        QVERIFY(back->ct.grid().sameGeometry(s.ct.grid()));
        QVERIFY(back->ct.values() == s.ct.values());
        QVERIFY(back->pre.renderDistance.values() == s.pre.renderDistance.values());
        QVERIFY(back->pre.navDistance.values() == s.pre.navDistance.values());
        QVERIFY(back->pre.lumen.values() == s.pre.lumen.values());
        QCOMPARE(back->pre.centerline.frames.size(), s.pre.centerline.frames.size());
        QCOMPARE(back->series->uid, std::string("1.2.3"));
        // A different transfer function or series is a different key.
        PreprocessOptions other;
        other.tf.opacity[1].first = -700;
        QVERIFY(StudyCache::makeKey(tubeFile_, "", other) != key);
        QVERIFY(StudyCache::makeKey(tubeFile_, "9.9", PreprocessOptions{}) != key);
        PreprocessOptions prone; // vcnav --position prone: another study than the file's own position
        prone.segmentation.upWorld = glm::dvec3(0.0, 1.0, 0.0);
        QVERIFY(StudyCache::makeKey(tubeFile_, "", prone) != key);
        // A damaged entry is a miss, and it is removed.
        {
            QFile f(cache.fileFor(key));
            QVERIFY(f.open(QIODevice::ReadWrite));
            f.resize(f.size() / 2);
        }
        QVERIFY(!cache.load(key).has_value());
        QVERIFY(!QFile::exists(cache.fileFor(key)));
        // One flipped byte in the middle (the voxels: the structure still reads) is a miss too:
        // the entry's CRC-32. Such an entry once opened as garbage slices or a black view.
        QVERIFY(cache.store(key, s));
        {
            QFile f(cache.fileFor(key));
            QVERIFY(f.open(QIODevice::ReadWrite));
            const qint64 mid = f.size() / 2;
            f.seek(mid);
            char c = 0;
            QVERIFY(f.getChar(&c));
            f.seek(mid);
            QVERIFY(f.putChar(static_cast<char>(c ^ 0x10)));
        }
        QVERIFY(!cache.load(key).has_value());
        QVERIFY(!QFile::exists(cache.fileFor(key)));
        // A damaged length (the title's, 8 GiB) is a miss at once, not an 8 GiB allocation.
        QVERIFY(cache.store(key, s));
        {
            QFile f(cache.fileFor(key));
            QVERIFY(f.open(QIODevice::ReadWrite));
            const QByteArray all = f.readAll();
            const QByteArray title("tube");
            const int at = all.indexOf(title) - 8; // the u64 length before the title's bytes
            QVERIFY(at > 0);
            const std::uint64_t huge = std::uint64_t{8} << 30;
            f.seek(at);
            f.write(reinterpret_cast<const char*>(&huge), sizeof huge);
        }
        QElapsedTimer t;
        t.start();
        QVERIFY(!cache.load(key).has_value());
        QVERIFY2(t.elapsed() < 2000, "the damaged length was read as a size");
        // An entry that is not a regular file (a FIFO) is a miss, without blocking on it.
        QFile::remove(cache.fileFor(key));
        QCOMPARE(::mkfifo(cache.fileFor(key).toLocal8Bit().constData(), 0600), 0);
        QVERIFY(!cache.load(key).has_value());
        QVERIFY(cache.store(key, s)); // QSaveFile renames its new file over it
        QVERIFY(cache.load(key).has_value());
        // The temporaries of stores that never finished (a vcnav killed while storing): one
        // untouched for an hour is removed by the next store, one being written is left alone.
        // Where the file system has O_TMPFILE (ext4, xfs, tmpfs) QSaveFile's temporary has no
        // name and a killed store leaves nothing; elsewhere (NFS homes) it is "<entry>.XXXXXX",
        // Qt's naming, which the test uses where QSaveFile makes no named file itself.
        const auto temporaries = [&] {
            QStringList names;
            for (const QString& n : QDir(cache.folder()).entryList(QDir::Files | QDir::Hidden))
                if (!n.endsWith(QLatin1String(".vcnavcache"))) names << n;
            return names;
        };
        QCOMPARE(temporaries().size(), 0);
        const auto leaveTemporary = [&](const QString& entry, QSaveFile& f) {
            const int had = temporaries().size();
            f.setFileName(cache.fileFor(entry));
            QVERIFY(f.open(QIODevice::WriteOnly));
            QVERIFY(f.write("partial", 7) == 7);
            QVERIFY(f.flush());
            if (temporaries().size() == had + 1) return; // Qt named it
            QCOMPARE(temporaries().size(), had);        // O_TMPFILE: no name
            QFile named(f.fileName() + QStringLiteral(".AbCdEf"));
            QVERIFY(named.open(QIODevice::WriteOnly));
            QVERIFY(named.write("partial", 7) == 7);
        };
        QSaveFile abandoned;
        leaveTemporary(QStringLiteral("killed while storing"), abandoned);
        QCOMPARE(temporaries().size(), 1);
        const QString abandonedName = temporaries().front();
        QVERIFY2(abandonedName.startsWith(QFileInfo(abandoned.fileName()).fileName() + "."), qPrintable(abandonedName));
        const QString abandonedPath = QDir(cache.folder()).filePath(abandonedName);
        const struct timeval hourAgo[2] = {{::time(nullptr) - 3600, 0}, {::time(nullptr) - 3600, 0}};
        QCOMPARE(::utimes(abandonedPath.toLocal8Bit().constData(), hourAgo), 0);
        QSaveFile writing;
        leaveTemporary(QStringLiteral("being written"), writing);
        QCOMPARE(temporaries().size(), 2);
        QVERIFY(cache.store(key, s));
        QCOMPARE(temporaries().size(), 1);
        QVERIFY(temporaries().front() != abandonedName);
    }

    void frameRate() {
        // Frames 1/30 s apart, then one delivered 0.03 ms after the last (two results in one pass
        // of the event loop): the rate stays about 30 (the exponential average it replaced read
        // 6690), a pause keeps the last rate, and frames after it make a new one.
        FrameRate r;
        QCOMPARE(r.fps(), 0.0);
        std::int64_t t = 1'000'000'000;
        for (int i = 0; i < 40; ++i, t += 33'333'333) r.frameAt(t);
        QVERIFY2(std::abs(r.fps() - 30.0) < 0.01, qPrintable(QString::number(r.fps())));
        t -= 33'333'333;
        r.frameAt(t + 30'000);
        QVERIFY2(r.fps() > 29.0 && r.fps() < 32.0, qPrintable(QString::number(r.fps())));
        t += 5'000'000'000;
        r.frameAt(t);
        QVERIFY2(r.fps() > 29.0 && r.fps() < 32.0, qPrintable(QString::number(r.fps())));
        // The new window's first frames: two 0.03 ms apart still show the last rate.
        r.frameAt(t + 30'000);
        QVERIFY2(r.fps() > 29.0 && r.fps() < 32.0, qPrintable(QString::number(r.fps())));
        for (int i = 1; i <= 10; ++i) r.frameAt(t + 30'000 + i * 50'000'000);
        QVERIFY2(std::abs(r.fps() - 11.0 / 0.50003) < 0.01, qPrintable(QString::number(r.fps())));
        // A still spell shorter than the window: 10 frames at 30 fps, 1.9 s of rest, a frame.
        // The rest is not counted (it read 4.5 fps); the next frames make a new window.
        FrameRate s;
        t = 0;
        for (int i = 0; i < 10; ++i, t += 33'333'333) s.frameAt(t);
        t += 1'900'000'000;
        s.frameAt(t);
        QVERIFY2(s.fps() > 29.0 && s.fps() < 31.0, qPrintable(QString::number(s.fps())));
        for (int i = 1; i <= 9; ++i) s.frameAt(t + i * 40'000'000);
        QVERIFY2(std::abs(s.fps() - 25.0) < 0.01, qPrintable(QString::number(s.fps())));
        // Slow frames, 600 ms apart, are a rate (1.67 fps), not pauses.
        FrameRate slow;
        for (int i = 0; i < 8; ++i) slow.frameAt(static_cast<std::int64_t>(i) * 600'000'000);
        QVERIFY2(std::abs(slow.fps() - 1.0 / 0.6) < 0.01, qPrintable(QString::number(slow.fps())));
    }

    void openGood() {
        test::TestBackend b;
        auto app = openTube(b);
        QVERIFY(app);
        QVERIFY(app->study());
        QVERIFY(!app->study()->fromCache);
        const QImage img = app->lastImage();
        QCOMPARE(img.size(), QSize(96, 72));
        // The wall is visible: the image is not uniform.
        QSet<QRgb> colours;
        for (int y = 0; y < img.height(); y += 4)
            for (int x = 0; x < img.width(); x += 4) colours.insert(img.pixel(x, y));
        QVERIFY2(colours.size() > 10, "the first frame shows nothing");
        QCOMPARE(b.preprocessCalls.load(), 1);
        // The second opening comes from the disk cache, without preprocessing.
        QSignalSpy changed(app.get(), &AppController::studyChanged);
        app->open(tubeFile_);
        QVERIFY(waitFor([&] { return changed.count() == 1; }));
        QVERIFY(app->study()->fromCache);
        QCOMPARE(b.preprocessCalls.load(), 1);
    }

    // A cache entry with a right CRC-32 whose fields fail the renderer's checks (here a render
    // field on another grid) is preprocessed again and replaced, not an error at every opening.
    void cacheEntryFailingChecksIsRebuilt() {
        const QString file = path("tube-recache.mha");
        io::writeMha(file.toStdString(), test::tubeVolume());
        test::TestBackend b;
        auto app = std::make_unique<AppController>(b, AppSettings{});
        app->setViewSize(QSize(64, 48));
        QSignalSpy changed(app.get(), &AppController::studyChanged);
        QSignalSpy errors(app.get(), &AppController::errorOccurred);
        app->open(file);
        QVERIFY(waitFor([&] { return changed.count() == 1; }));
        QCOMPARE(b.preprocessCalls.load(), 1);
        QVERIFY(storeEntryFailingChecks(file, app->study()->tf));
        app->open(file);
        QVERIFY(waitFor([&] { return changed.count() == 2; }));
        QCOMPARE(errors.count(), 0);
        QVERIFY(!app->study()->fromCache);
        QCOMPARE(b.preprocessCalls.load(), 2);
        QVERIFY(waitFor([&] { return app->framesDisplayed() > 0; }));
        // The entry written again opens from the cache.
        app->open(file);
        QVERIFY(waitFor([&] { return changed.count() == 3; }));
        QVERIFY(app->study()->fromCache);
        QCOMPARE(b.preprocessCalls.load(), 2);
        QCOMPARE(errors.count(), 0);
    }

    // The same for a folder of several series whose entry was stored without naming one (a
    // scripted run takes io's default series): the window's opening, which asks for a series
    // when nothing is cached, must rebuild that entry without asking, or it stays bad.
    void cacheEntryOfSeveralSeriesFailingChecksIsRebuilt() {
        const QString file = path("tube-series.mha");
        io::writeMha(file.toStdString(), test::tubeVolume());
        test::TestBackend b;
        b.fakeSeries = io::SeriesInfo{"1.2.3", "A", "CT", 10, ""};
        b.fakeOtherSeries = {io::SeriesInfo{"1.2.4", "B", "CT", 10, ""}};
        auto app = std::make_unique<AppController>(b, AppSettings{});
        app->setViewSize(QSize(64, 48));
        QSignalSpy changed(app.get(), &AppController::studyChanged);
        QSignalSpy asked(app.get(), &AppController::seriesChoice);
        app->setAskSeries(false);
        app->open(file);
        QVERIFY(waitFor([&] { return changed.count() == 1; }));
        QCOMPARE(b.preprocessCalls.load(), 1);
        QVERIFY(storeEntryFailingChecks(file, app->study()->tf));
        app->setAskSeries(true); // the window's way
        app->open(file);
        QVERIFY(waitFor([&] { return changed.count() == 2; }));
        QCOMPARE(asked.count(), 0);
        QCOMPARE(b.preprocessCalls.load(), 2);
        app->open(file);
        QVERIFY(waitFor([&] { return changed.count() == 3; }));
        QVERIFY(app->study()->fromCache);
        QCOMPARE(b.preprocessCalls.load(), 2);
        QCOMPARE(asked.count(), 0);
    }

    // Mesa's shader cache is turned off where its disk is (nearly) full, and only there; a
    // user's own setting is kept.
    void mesaShaderCacheOffOnLowDisk() {
        const QByteArray keepDir = qgetenv("MESA_SHADER_CACHE_DIR"), keepOff = qgetenv("MESA_SHADER_CACHE_DISABLE"),
                         keepGlsl = qgetenv("MESA_GLSL_CACHE_DISABLE");
        qputenv("MESA_SHADER_CACHE_DISABLE", ""); // empty: unset, as Mesa reads it
        qunsetenv("MESA_GLSL_CACHE_DISABLE");
        qputenv("MESA_SHADER_CACHE_DIR", path("mesa/not/made/yet").toLocal8Bit());
        QCOMPARE(QString::fromStdString(turnOffMesaShaderCacheIfDiskLow(0)), QString());
        QVERIFY(qgetenv("MESA_SHADER_CACHE_DISABLE").isEmpty());
        const std::string note = turnOffMesaShaderCacheIfDiskLow(std::numeric_limits<std::uint64_t>::max());
        QVERIFY2(note.find(dir_.path().toStdString()) != std::string::npos, note.c_str()); // the folder that exists
        QCOMPARE(qgetenv("MESA_SHADER_CACHE_DISABLE"), QByteArray("true"));
        QCOMPARE(qgetenv("MESA_GLSL_CACHE_DISABLE"), QByteArray("true"));
        qputenv("MESA_SHADER_CACHE_DISABLE", "false");
        qunsetenv("MESA_GLSL_CACHE_DISABLE");
        QCOMPARE(QString::fromStdString(turnOffMesaShaderCacheIfDiskLow(std::numeric_limits<std::uint64_t>::max())), QString());
        QCOMPARE(qgetenv("MESA_SHADER_CACHE_DISABLE"), QByteArray("false"));
        auto restore = [](const char* name, const QByteArray& v) {
            if (v.isNull()) qunsetenv(name);
            else qputenv(name, v);
        };
        restore("MESA_SHADER_CACHE_DIR", keepDir);
        restore("MESA_SHADER_CACHE_DISABLE", keepOff);
        restore("MESA_GLSL_CACHE_DISABLE", keepGlsl);
    }

    void openBadFile() {
        test::TestBackend b;
        AppController app(b, AppSettings{});
        QSignalSpy errors(&app, &AppController::errorOccurred);
        const QString bad = path("broken.mha");
        {
            QFile f(bad);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write("ObjectType = Image\nNDims = 3\nDimSize = 100000 100000 100000\nElementType = MET_SHORT\n"
                    "ElementDataFile = LOCAL\nxx");
        }
        app.open(bad);
        QVERIFY(waitFor([&] { return errors.count() == 1; }));
        QVERIFY(!errors.at(0).at(1).toString().isEmpty());
        app.open(path("does-not-exist.mha"));
        QVERIFY(waitFor([&] { return errors.count() == 2; }));
        QVERIFY(errors.at(1).at(1).toString().contains("does-not-exist"));
        QVERIFY(!app.study());
        // The application keeps working: a good file opens after the bad ones.
        app.setViewSize(QSize(64, 48));
        app.open(tubeFile_);
        QVERIFY(waitFor([&] { return app.framesDisplayed() > 0; }));
    }

    void openStudyWithoutLumen() {
        // A volume of soft tissue only: the segmentation finds no lumen, and the message says so
        // (it used to be the camera's "navigation field must have at least 2 voxels on every
        // axis"); nothing is shown or cached, and a good study opens after it.
        test::TestBackend b;
        AppController app(b, AppSettings{});
        QSignalSpy errors(&app, &AppController::errorOccurred);
        const QString tissue = path("tissue.mha");
        io::writeMha(tissue.toStdString(), Volume(Grid::uniform({20, 20, 20}, glm::dvec3(1.0)), 40));
        app.open(tissue);
        QVERIFY(waitFor([&] { return errors.count() == 1; }));
        const QString msg = errors.at(0).at(1).toString();
        QVERIFY2(msg.contains(QString::fromLatin1(kNoLumenFound)), qPrintable(msg));
        QVERIFY(!msg.contains("navigation field"));
        QVERIFY(!app.study());
        app.setViewSize(QSize(64, 48));
        app.open(tubeFile_);
        QVERIFY(waitFor([&] { return app.framesDisplayed() > 0; }));
    }

    void preprocessCancel() {
        test::TestBackend b;
        b.blockPreprocessUntilCancelled = true;
        AppController app(b, AppSettings{});
        app.setUseCache(false);
        QSignalSpy cancelled(&app, &AppController::openCancelled);
        QSignalSpy progress(&app, &AppController::progress);
        app.openPhantom();
        QVERIFY(app.loader().busy());
        QVERIFY(waitFor([&] { return progress.count() > 0 && b.preprocessCalls > 0; }, 5000));
        QElapsedTimer t;
        t.start();
        app.cancelOpen();
        QVERIFY(waitFor([&] { return cancelled.count() == 1; }, 5000));
        QVERIFY2(t.elapsed() < 2000, "cancel took too long");
        QVERIFY(!app.loader().busy());
        QVERIFY(!app.study());
        b.blockPreprocessUntilCancelled = false;
        app.setViewSize(QSize(64, 48));
        app.openPhantom();
        QVERIFY(waitFor([&] { return app.framesDisplayed() > 0; }));
    }

    void autopilotStartStop() {
        test::TestBackend b;
        auto app = openTube(b);
        QVERIFY(app);
        auto& fl = app->flight();
        const glm::dvec3 start = fl.pose().eye;
        // The speed shown is the speed flown: 1 mm/s up to the camera's hard cap (150 mm/s).
        fl.setSpeed(1000.0);
        QCOMPARE(fl.speed(), 150.0);
        fl.setSpeed(0.001);
        QCOMPARE(fl.speed(), 1.0);
        fl.setSpeed(30.0);
        fl.startAutopilot(Autopilot::Antegrade);
        QVERIFY(fl.mode() == FlightController::Mode::Autopilot);
        QVERIFY(waitFor([&] { return fl.pose().eye.z > start.z + 5.0; }, 10000));
        const auto shown = app->framesDisplayed();
        QVERIFY(waitFor([&] { return app->framesDisplayed() > shown + 3; }, 10000));
        QVERIFY(fl.clearanceMm() >= 2.0 - 1e-6); // two voxel widths of 1 mm
        fl.stopAutopilot();
        QVERIFY(fl.mode() == FlightController::Mode::Manual);
        QTest::qWait(200);
        const glm::dvec3 stopped = fl.pose().eye;
        QTest::qWait(300);
        QVERIFY(glm::length(fl.pose().eye - stopped) < 1e-9);
        // Space toggles: on again in the last direction.
        fl.toggleAutopilot();
        QVERIFY(fl.mode() == FlightController::Mode::Autopilot);
        QVERIFY(fl.autopilotDirection() == Autopilot::Antegrade);
        fl.toggleAutopilot();
        QVERIFY(fl.mode() == FlightController::Mode::Manual);
    }

    void continueInNextSegment() {
        // A tube with a neck too narrow for the clearance: the autopilot stops before it, says
        // that N goes on, and N jumps past the neck and flies on to the end.
        const QString necked = path("necked.mha");
        io::writeMha(necked.toStdString(), test::tubeVolume(1.2));
        test::TestBackend b;
        AppController app(b, AppSettings{});
        app.setViewSize(QSize(64, 48));
        app.open(necked);
        QVERIFY(waitFor([&] { return app.framesDisplayed() > 0; }));
        auto& fl = app.flight();
        QVERIFY(!fl.canContinueInNextSegment());
        QVERIFY(!fl.continueInNextSegment());
        fl.setSpeed(100.0);
        fl.goToStart(Autopilot::Antegrade);
        fl.startAutopilot(Autopilot::Antegrade);
        QVERIFY(waitFor([&] { return fl.mode() == FlightController::Mode::Manual; }, 20000));
        QVERIFY2(fl.stopMessage().find("too narrow") != std::string::npos, fl.stopMessage().c_str());
        QVERIFY(fl.canContinueInNextSegment());
        const double before = fl.pose().eye.z - 40.0; // the neck's middle, world z = local z here
        QVERIFY2(std::abs(before) > 3.0, qPrintable(QString::number(before)));
        QVERIFY(fl.continueInNextSegment());
        QVERIFY(fl.mode() == FlightController::Mode::Autopilot);
        const double after = fl.pose().eye.z - 40.0;
        QVERIFY2(before * after < 0.0 && std::abs(after) > 3.0, qPrintable(QString("%1 -> %2").arg(before).arg(after)));
        QVERIFY(fl.clearanceMm() >= 2.0 - 1e-6);
        QVERIFY(waitFor([&] { return fl.mode() == FlightController::Mode::Manual; }, 20000));
        QVERIFY2(fl.stopMessage().find("too narrow") == std::string::npos, fl.stopMessage().c_str());
        QVERIFY2(fl.stopMessage().find("arrived") != std::string::npos, fl.stopMessage().c_str());
        QVERIFY(!fl.canContinueInNextSegment());
        QVERIFY(!fl.continueInNextSegment());
    }

    void recordAndPlayBack() {
        test::TestBackend b;
        auto app = openTube(b);
        QVERIFY(app);
        auto& fl = app->flight();
        app->setLockstep(true); // one 1/30 s step per displayed frame: a deterministic flight
        // A recording of at least `frames` frames flown on autopilot.
        auto record = [&](Autopilot direction, std::size_t frames) {
            fl.startRecording();
            fl.startAutopilot(direction);
            app->requestFrame();
            const bool enough = waitFor([&] { return fl.recorded().frames.size() >= frames; }, 30000);
            fl.stopAutopilot();
            fl.stopRecording();
            return enough;
        };
        QVERIFY(record(Autopilot::Antegrade, 40));
        const Path rec = fl.recorded();
        QVERIFY(rec.frames.back().t > 1.0);
        QVERIFY(glm::length(rec.frames.back().pose.eye - rec.frames.front().pose.eye) > 5.0);
        // The recovery copy was written while recording (off the GUI thread, from the text kept
        // between copies); the last one, at the stop, is the whole recording.
        app->waitForRecoveryCopy();
        QVERIFY(QFile::exists(app->recoveryFile()));
        const Path recovered = io::readPath(app->recoveryFile().toStdString());
        QCOMPARE(recovered.frames.size(), rec.frames.size());
        for (std::size_t i = 0; i < rec.frames.size(); ++i) {
            QCOMPARE(recovered.frames[i].t, rec.frames[i].t);
            QVERIFY(glm::length(recovered.frames[i].pose.eye - rec.frames[i].pose.eye) < 1e-9);
        }
        const QString file = path("flight.json");
        QSignalSpy saved(app.get(), &AppController::recordingSaved);
        app->saveRecording(file);
        QVERIFY(waitFor([&] { return saved.count() == 1; }));
        QCOMPARE(saved.at(0).at(0).toString(), file);
        // A second recording replaces the copy with its own frames only.
        QVERIFY(record(Autopilot::Retrograde, 5));
        app->waitForRecoveryCopy();
        QCOMPARE(io::readPath(app->recoveryFile().toStdString()).frames.size(), fl.recorded().frames.size());
        QVERIFY(fl.recorded().frames.size() < rec.frames.size());
        // A short recording (under a second: copied only at its stop), then a longer one: the
        // longer one's copies hold its own frames only (the text kept between copies belongs to
        // one recording).
        QVERIFY(record(Autopilot::Antegrade, 45));
        app->waitForRecoveryCopy();
        {
            const Path now = fl.recorded(), copy = io::readPath(app->recoveryFile().toStdString());
            QCOMPARE(copy.frames.size(), now.frames.size());
            for (std::size_t i = 0; i < now.frames.size(); ++i)
                QVERIFY(glm::length(copy.frames[i].pose.eye - now.frames[i].pose.eye) < 1e-9);
        }
        const Path back = io::readPath(file.toStdString());
        QCOMPARE(back.frames.size(), rec.frames.size());

        QSignalSpy opened(app.get(), &AppController::pathOpened);
        app->openPath(file, /*play=*/false);
        QVERIFY(app->pathOpening());
        QVERIFY(waitFor([&] { return opened.count() == 1; }));
        QVERIFY(!app->pathOpening());
        QVERIFY(fl.mode() == FlightController::Mode::Playback);
        QVERIFY(!fl.playing());
        QVERIFY(glm::length(fl.pose().eye - rec.frames.front().pose.eye) < 1e-6);
        fl.stepFrames(1);
        QVERIFY(glm::length(fl.pose().eye - rec.frames[1].pose.eye) < 1e-6);
        fl.stepFrames(-1);
        QVERIFY(glm::length(fl.pose().eye - rec.frames[0].pose.eye) < 1e-6);
        fl.seek(fl.player().duration() / 2);
        QVERIFY(!fl.playing());
        fl.setPlaybackRate(4.0);
        fl.play();
        QVERIFY(fl.playing());
        QVERIFY(waitFor([&] { return !fl.playing(); }, 20000));
        QVERIFY(glm::length(fl.pose().eye - rec.frames.back().pose.eye) < 1e-6);
        fl.stopPlayback();
        QVERIFY(fl.mode() == FlightController::Mode::Manual);
        // A broken path file: an error, and playback is not entered.
        QSignalSpy errors(app.get(), &AppController::errorOccurred);
        {
            QFile f(path("bad.json"));
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write(R"({"format":"vcnav-path","version":1,"frames":[{"t":0,"eye":[1,2]}]})");
        }
        app->openPath(path("bad.json"));
        QVERIFY(waitFor([&] { return errors.count() == 1; }));
        QVERIFY(errors.at(0).at(1).toString().contains(QStringLiteral("bad.json")));
        QVERIFY(!app->pathOpening());
        QCOMPARE(opened.count(), 1);
        QVERIFY(fl.mode() == FlightController::Mode::Manual);
    }

    // Path files are read and written off the GUI thread (an hour's recording: 12 MB, about a
    // second to parse), in the order asked; the newest open wins; closing waits for a save.
    void pathFilesOffTheGuiThread() {
        test::TestBackend b;
        auto app = openTube(b);
        QVERIFY(app);
        auto& fl = app->flight();
        app->setLockstep(true);
        fl.startRecording();
        fl.startAutopilot(Autopilot::Antegrade);
        app->requestFrame();
        QVERIFY(waitFor([&] { return fl.recorded().frames.size() >= 8; }, 30000));
        fl.stopAutopilot();
        fl.stopRecording();
        const Path rec = fl.recorded();
        b.pathFileDelayMs = 700;
        QSignalSpy saved(app.get(), &AppController::recordingSaved), opened(app.get(), &AppController::pathOpened),
            errors(app.get(), &AppController::errorOccurred);
        int ticks = 0;
        QTimer timer;
        connect(&timer, &QTimer::timeout, [&] { ++ticks; });
        timer.start(10);
        // A save, then an open of the same file: the open reads what the save wrote.
        const QString file = path("slow.json");
        QElapsedTimer t;
        t.start();
        app->saveRecording(file);
        app->openPath(file, /*play=*/false);
        QVERIFY2(t.elapsed() < 350, qPrintable(QString("asking took %1 ms").arg(t.elapsed())));
        QVERIFY(app->pathOpening());
        QVERIFY(waitFor([&] { return opened.count() == 1; }));
        QCOMPARE(saved.count(), 1);
        QCOMPARE(errors.count(), 0);
        QVERIFY2(ticks >= 10, qPrintable(QString("only %1 timer ticks in %2 ms").arg(ticks).arg(t.elapsed())));
        QVERIFY(fl.mode() == FlightController::Mode::Playback);
        QCOMPARE(static_cast<std::size_t>(fl.player().frameCount()), rec.frames.size());
        fl.stopPlayback();
        // The newest open wins: the missing file's error is dropped, the second file plays.
        app->openPath(path("missing.json"), false);
        app->openPath(file, /*play=*/true);
        QVERIFY(waitFor([&] { return opened.count() == 2; }));
        QVERIFY(!app->pathOpening());
        QTest::qWait(50);
        QCOMPARE(errors.count(), 0);
        QVERIFY(fl.mode() == FlightController::Mode::Playback);
        // Playing, or played to the end already: the path is a fraction of a second long, and a
        // loaded machine can take that long to get here (seen once in the whole suite).
        QVERIFY2(fl.playing() || fl.playbackTime() > 0.0, "the path opened to play did not play");
        fl.stopPlayback();
        // A path read while another study is opened is not played in it.
        b.pathFileDelayMs = 0;
        b.holdPathReads = true;
        QSignalSpy studies(app.get(), &AppController::studyChanged), notes(app.get(), &AppController::statusMessage);
        app->openPath(file);
        app->open(tubeFile_);
        QVERIFY(waitFor([&] { return studies.count() == 1; }));
        b.holdPathReads = false;
        QVERIFY(waitFor([&] { return !app->pathOpening(); }));
        QCOMPARE(opened.count(), 2);
        QCOMPARE(errors.count(), 0);
        QVERIFY(fl.mode() != FlightController::Mode::Playback);
        QVERIFY(std::any_of(notes.begin(), notes.end(),
                            [](const QList<QVariant>& n) { return n.at(0).toString().contains(QStringLiteral("not played")); }));
        // finishFileJobs (the window's close) waits for the jobs and delivers their results at
        // once: a save that fails is reported before the window could go.
        app->saveRecording(path("no-such-folder/x.json"));
        QVERIFY(app->fileJobsPending());
        app->finishFileJobs();
        QVERIFY(!app->fileJobsPending());
        QCOMPARE(errors.count(), 1);
        QCOMPARE(app->savesFailed(), 1u);
        // A save asked for just before closing is on disk, whole, when the controller is gone.
        b.pathFileDelayMs = 700;
        const QString last = path("closing.json");
        app->saveRecording(last);
        QVERIFY(!QFile::exists(last));
        app.reset();
        QCOMPARE(io::readPath(last.toStdString()).frames.size(), rec.frames.size());
        // Without a study: an error at once, nothing read.
        AppController bare(b, AppSettings{});
        QSignalSpy bareErrors(&bare, &AppController::errorOccurred);
        bare.openPath(file);
        QCOMPARE(bareErrors.count(), 1);
        QVERIFY(!bare.pathOpening());
    }

    void viewScreenshot() {
        test::TestBackend b;
        auto app = openTube(b, QSize(80, 60));
        QVERIFY(app);
        QSignalSpy saved(app.get(), &AppController::screenshotSaved);
        const QString a = path("view.png"), big = path("view-big.png");
        app->saveViewScreenshot(a);
        QVERIFY(waitFor([&] { return saved.count() == 1; }));
        QImage img(a);
        QCOMPARE(img.size(), QSize(80, 60));
        // A larger size is rendered offscreen by the same engine.
        app->saveViewScreenshot(big, QSize(240, 180));
        QVERIFY(waitFor([&] { return saved.count() == 2; }));
        QImage large(big);
        QCOMPARE(large.size(), QSize(240, 180));
        // Same view: the large image scaled down resembles the small one.
        const QImage down = large.scaled(80, 60, Qt::IgnoreAspectRatio, Qt::SmoothTransformation).convertToFormat(QImage::Format_RGB32);
        const QImage small = img.convertToFormat(QImage::Format_RGB32);
        double diff = 0;
        for (int y = 0; y < 60; ++y)
            for (int x = 0; x < 80; ++x) diff += std::abs(qGray(down.pixel(x, y)) - qGray(small.pixel(x, y)));
        QVERIFY2(diff / (80 * 60) < 25.0, qPrintable(QString("mean difference %1").arg(diff / (80 * 60))));
    }

    void tfPresetBuildsOffTheGuiThread() {
        test::TestBackend b;
        auto app = openTube(b);
        QVERIFY(app);
        QVERIFY(app->tfPresets().size() >= 2);
        // Presets that share the study's empty set go straight to a new renderer; the others
        // (all of the built-in ones) first get a render field in the background. Both end in
        // a renderer built off the GUI thread, which here takes 600 ms.
        b.makeRendererDelayMs = 600;
        for (const TfPreset& p : app->tfPresets()) {
            if (p.name == app->currentTfName()) continue;
            const auto installed = app->renderersInstalled();
            QElapsedTimer t;
            t.start();
            app->setTfPreset(p.name);
            QVERIFY2(t.elapsed() < 300, qPrintable(QString("setTfPreset(%1) blocked for %2 ms").arg(p.name).arg(t.elapsed())));
            // The event loop keeps turning while the renderer is built: no gap between two
            // ticks of a 10 ms timer comes near the build's 600 ms.
            QElapsedTimer sinceTick;
            sinceTick.start();
            qint64 maxGap = 0;
            QTimer timer;
            connect(&timer, &QTimer::timeout, [&] {
                maxGap = std::max(maxGap, sinceTick.restart());
            });
            timer.start(10);
            QVERIFY2(waitFor([&] { return app->renderersInstalled() > installed; }),
                     qPrintable("no renderer installed for " + p.name));
            timer.stop();
            QVERIFY2(maxGap < 300, qPrintable(QString("the event loop stood still for %1 ms").arg(maxGap)));
            QCOMPARE(app->currentTfName(), p.name); // a new empty set: named once its field is ready
            const auto frames = app->framesDisplayed();
            QVERIFY(waitFor([&] { app->requestFrame(); return app->framesDisplayed() > frames; }));
        }
        // Quick changes coalesce: seven while a build runs give far fewer builds than seven.
        QVERIFY(waitFor([&] { return !app->loader().busy(); }));
        const QString x = app->currentTfName();
        const QString y = app->tfPresets()[0].name == x ? app->tfPresets()[1].name : app->tfPresets()[0].name;
        const int made = b.renderersMade.load();
        const auto installed = app->renderersInstalled();
        for (int i = 0; i < 7; ++i) app->setTfPreset(i % 2 ? x : y); // y, x, ..., y: the last choice wins
        QVERIFY(waitFor([&] { return app->renderersInstalled() > installed && !app->loader().busy(); }));
        QTest::qWait(2000); // a build still to come
        QVERIFY2(b.renderersMade.load() - made <= 3, qPrintable(QString("%1 renderers built").arg(b.renderersMade.load() - made)));
        QCOMPARE(app->currentTfName(), y);
        // Back to the preset in use while another one's field is computed: the field is dropped.
        app->setTfPreset(x);
        app->setTfPreset(y);
        QVERIFY(waitFor([&] { return !app->loader().busy(); }));
        QTest::qWait(1500);
        QCOMPARE(app->currentTfName(), y);
        b.makeRendererDelayMs = 0;
    }

    void eventLoopRespondsWhileRendering() {
        test::TestBackend b;
        auto app = openTube(b);
        QVERIFY(app);
        b.renderDelayMs = 250; // every frame now takes at least 250 ms on the render thread
        app->flight().startAutopilot(Autopilot::Antegrade);
        int ticks = 0;
        QTimer timer;
        connect(&timer, &QTimer::timeout, [&] { ++ticks; });
        timer.start(10);
        const auto before = app->framesDisplayed();
        QElapsedTimer t;
        t.start();
        // Time spent inside requestFrame(): were it to wait for the frame in flight, nearly all
        // of the 1.5 s would be spent there. (Single requests may take a while on a loaded
        // machine when the scheduler stalls this thread, so the total is what is checked.)
        qint64 inRequestNs = 0;
        int requests = 0;
        while (t.elapsed() < 1500) {
            QElapsedTimer r;
            r.start();
            app->requestFrame();
            inRequestNs += r.nsecsElapsed();
            ++requests;
            QCoreApplication::processEvents(QEventLoop::AllEvents, 5);
        }
        timer.stop();
        const auto frames = app->framesDisplayed() - before;
        QVERIFY2(ticks >= 60, qPrintable(QString("only %1 timer ticks in 1.5 s").arg(ticks)));
        const double share = static_cast<double>(inRequestNs) / (t.elapsed() * 1e6);
        QVERIFY2(share < 0.5, qPrintable(QString("%1 requests took %2% of the time").arg(requests).arg(share * 100)));
        QVERIFY(frames >= 2);
        QVERIFY(frames <= 7); // latest-request slot: requests are not queued up
        b.renderDelayMs = 0;
    }
};

int main(int argc, char** argv) {
    QTemporaryDir home;
    test::prepareEnvironment(home);
    QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
    QApplication app(argc, argv);
    initApplication();
    TestGuiController t;
    return QTest::qExec(&t, argc, argv);
}

#include "test_gui_controller.moc"
