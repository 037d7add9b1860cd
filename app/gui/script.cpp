#include "script.hpp"

#include "app_controller.hpp"
#include "main_window.hpp"
#include "messages.hpp"

#include <QCoreApplication>
#include <QFileInfo>
#include <QTimer>

#include <cstdio>

namespace vcnav::gui {

ScriptRunner::ScriptRunner(const CommandLine& cl, AppController& app, MainWindow& window, QObject* parent)
    : QObject(parent), cl_(cl), app_(app), window_(window) {}

void ScriptRunner::start() {
    if (cl_.scripted()) {
        app_.setAskSeries(false);
        if (cl_.frames > 0) app_.setLockstep(true);
    }
    if (cl_.noCache) app_.setUseCache(false);
    if (!cl_.viewSize.isEmpty()) window_.setEndoViewSize(cl_.viewSize);
    if (cl_.endoOnly) window_.hideSideViewsForThisRun();
    connect(&app_, &AppController::studyChanged, this, &ScriptRunner::onStudy);
    connect(&app_, &AppController::frameDisplayed, this, &ScriptRunner::onFrame);
    if (cl_.quit)
        connect(&app_, &AppController::errorOccurred, this,
                [this](const QString& title, const QString& msg) { fail(title + ": " + msg); });
    connect(&app_, &AppController::screenshotSaved, this, [this](const QString& path) {
        std::printf("vcnav: wrote %s\n", qPrintable(path));
        std::fflush(stdout);
        --pendingShots_;
        maybeQuit();
    });
    app_.open(cl_.volume, cl_.seriesUid, cl_.position);
}

void ScriptRunner::fail(const QString& message) {
    if (failed_) return;
    failed_ = finishing_ = true;
    std::fprintf(stderr, "vcnav: %s\n", qPrintable(message.simplified()));
    emit done(2);
}

void ScriptRunner::onStudy() {
    if (flying_) return;
    flying_ = true;
    // What loading and preprocessing noted (the window shows them under View > Study information).
    if (const auto study = app_.study()) {
        for (const auto& n : study->allNotes()) std::printf("vcnav: note: %s\n", n.c_str());
        std::fflush(stdout);
    }
    clock_.start();
    if (!cl_.playPath.isEmpty()) {
        // Read in the background; the flight (and the frames counted) start when it is loaded.
        waitingForPath_ = true;
        connect(&app_, &AppController::pathOpened, this, [this] {
            waitingForPath_ = false;
            clock_.restart();
        });
        connect(&app_, &AppController::errorOccurred, this, [this] {
            // The path could not be read (with --quit the run has failed): no flight then.
            if (waitingForPath_ && !app_.pathOpening()) {
                waitingForPath_ = false;
                checkFlightEnded();
            }
        });
        app_.openPath(cl_.playPath);
    } else if (cl_.autopilot != Autopilot::Off) {
        app_.flight().startAutopilot(cl_.autopilot);
    }
}

void ScriptRunner::onFrame() {
    if (!flying_ || waitingForPath_ || finishing_ || !cl_.scripted()) return;
    // A frame asked for before the path was loaded (the study's first view) is not the flight's.
    if (!cl_.playPath.isEmpty() && app_.lastFrame().serial < app_.pathFromSerial()) return;
    renderMsSum_ += app_.lastFrame().stats.renderMs;
    ++rendered_;
    if (cl_.frames > 0 && rendered_ >= cl_.frames) {
        finish();
        return;
    }
    // The flight ended (a still camera requests no more frames), or there is no flight. While
    // the autopilot flies or a path plays the flight goes on even when no frame is in work: a
    // frame that renders faster than the ticker's interval leaves the renderer idle between
    // ticks (found by a GUI audit: a 64x64 view ended such a run after 3 frames, exit 0).
    checkFlightEnded();
}

void ScriptRunner::checkFlightEnded() {
    QTimer::singleShot(0, this, [this] {
        const FlightController& fl = app_.flight();
        const bool flightGoesOn = fl.mode() == FlightController::Mode::Autopilot || fl.playing();
        if (!finishing_ && !waitingForPath_ && !flightGoesOn && !app_.frames().busy()) finish();
    });
}

void ScriptRunner::finish() {
    if (finishing_) return;
    finishing_ = true;
    const double s = static_cast<double>(clock_.elapsed()) / 1000.0;
    const QString shown = window_.sideViewsShown();
    std::printf("vcnav: %d frames in %.2f s (%.1f frames/s), mean render time %.1f ms, mode %s, view %dx%d%s\n",
                rendered_, s, s > 0 ? rendered_ / s : 0.0, rendered_ ? renderMsSum_ / rendered_ : 0.0,
                modeName(app_.settings().mode), app_.lastImage().width(), app_.lastImage().height(),
                qPrintable(shown.isEmpty() ? QStringLiteral(", endoluminal view only") : ", with " + shown));
    if (cl_.autopilot != Autopilot::Off && app_.flight().mode() != FlightController::Mode::Autopilot) {
        const std::string why = app_.flight().stopMessage();
        std::printf("vcnav: the autopilot stopped: %s\n", why.empty() ? "end of the centerline" : why.c_str());
    }
    std::fflush(stdout);
    auto allowed = [this](const QString& path) {
        if (cl_.overwrite || !QFileInfo::exists(path)) return true;
        if (cl_.quit) {
            fail(path + " exists; not replacing it (give --overwrite to replace it)");
            return false;
        }
        return confirmOverwrite(&window_, path);
    };
    const bool window = !cl_.windowScreenshot.isEmpty() && allowed(cl_.windowScreenshot) && !failed_;
    const bool view = !cl_.screenshot.isEmpty() && !failed_ && allowed(cl_.screenshot);
    if (view) {
        // Both screenshots as one set (written together or not at all).
        std::vector<AppController::NamedImage> with;
        if (window) with.push_back({cl_.windowScreenshot, window_.grab().toImage()});
        pendingShots_ += 1 + static_cast<int>(with.size());
        app_.saveViewScreenshot(cl_.screenshot, app_.lastImage().size(), with);
    } else if (window && !failed_) {
        if (app_.saveImage(cl_.windowScreenshot, window_.grab().toImage())) {
            std::printf("vcnav: wrote %s\n", qPrintable(cl_.windowScreenshot));
            std::fflush(stdout);
        }
    }
    maybeQuit();
}

void ScriptRunner::maybeQuit() {
    if (finishing_ && !failed_ && pendingShots_ <= 0 && cl_.quit) emit done(0);
}

} // namespace vcnav::gui
