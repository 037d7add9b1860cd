#include "main_window.hpp"

#include "endo_view.hpp"
#include "messages.hpp"
#include "study.hpp"
#include "vtk_convert.hpp"
#include "vtk_views.hpp"

#include <QAction>
#include <QActionGroup>
#include <QApplication>
#include <QCloseEvent>
#include <QComboBox>
#include <QDockWidget>
#include <QDragEnterEvent>
#include <QEvent>
#include <QFileDialog>
#include <QFileInfo>
#include <QHBoxLayout>
#include <QInputDialog>
#include <QLabel>
#include <QMenuBar>
#include <QMimeData>
#include <QProgressBar>
#include <QPushButton>
#include <QSettings>
#include <QSlider>
#include <QStatusBar>
#include <QTextBrowser>
#include <QToolButton>
#include <QVBoxLayout>

#include <vtkImageData.h>
#include <vtkPolyData.h>

#include <cmath>

namespace vcnav::gui {

MainWindow::MainWindow(AppController& app, QWidget* parent) : QMainWindow(parent), app_(app) {
    setWindowTitle(QStringLiteral("vcnav"));
    setWindowIcon(QIcon(QStringLiteral(":/icons/vcnav.svg")));
    setAcceptDrops(true);
    setDockNestingEnabled(true);
    endo_ = new EndoView(this);
    endo_->setPlaceholder(tr("Opening..."));
    endo_->setFovDeg(app_.settings().fovDeg);
    setCentralWidget(endo_);
    buildDocks();
    buildActions();
    buildStatusBar();

    connect(endo_, &EndoView::renderSizeChanged, &app_, &AppController::setViewSize);
    connect(endo_, &EndoView::look, &app_.flight(), &FlightController::look);
    connect(endo_, &EndoView::held, &app_.flight(), &FlightController::setHeld);
    connect(&app_, &AppController::frameDisplayed, this, [this] { endo_->setImage(app_.lastImage()); });
    connect(&app_, &AppController::statusChanged, this, &MainWindow::refreshStatus);
    connect(&app_, &AppController::studyChanged, this, &MainWindow::onStudyChanged);
    connect(&app_.flight(), &FlightController::poseChanged, this, &MainWindow::onPose);
    connect(&app_.flight(), &FlightController::playbackChanged, this, &MainWindow::refreshPlayback);
    connect(&app_.flight(), &FlightController::modeChanged, this, &MainWindow::refreshPlayback);
    connect(&app_.flight(), &FlightController::autopilotFinished, this, [this] {
        showStatus(autopilotStopText(app_.flight().stopMessage(), app_.flight().canContinueInNextSegment()), 15000);
    });
    connect(&app_.flight(), &FlightController::recordingChanged, this, [this](bool on) {
        recordAction_->setChecked(on);
        refreshStatus();
    });
    connect(&app_, &AppController::errorOccurred, this, [this](const QString& title, const QString& msg) {
        statusBar()->clearMessage(); // "Saving ..." or "Reading ..." has ended
        showError(this, title, msg);
    });
    const auto saved = [this](const QString& path) { showStatus(tr("Saved %1").arg(path), 5000); };
    connect(&app_, &AppController::screenshotSaved, this, saved);
    connect(&app_, &AppController::recordingSaved, this, saved);
    connect(&app_, &AppController::pathOpened, this, [this](const QString& path) {
        showStatus(tr("Playing %1").arg(QFileInfo(path).fileName()), 5000);
    });
    connect(&app_, &AppController::statusMessage, this,
            [this](const QString& message) { showStatus(message, 8000); });
    connect(&app_, &AppController::openCancelled, this,
            [this] { showStatus(tr("Opening cancelled"), 5000); });
    connect(&app_, &AppController::seriesChoice, this, &MainWindow::onSeriesChoice);
    connect(&app_, &AppController::busyChanged, this, [this](bool busy) {
        progress_->setVisible(busy);
        cancel_->setVisible(busy);
        if (busy) progress_->setValue(0);
        if (!busy && !app_.study()) endo_->setPlaceholder(tr("No study open.\nFile > Open, or drop a DICOM folder or a volume file here."));
    });
    connect(&app_, &AppController::progress, this, [this](const QString& stage, double f) {
        progress_->setValue(static_cast<int>(std::lround(f * 100.0)));
        progress_->setFormat(stage + QStringLiteral(" %p%"));
        if (!app_.study()) endo_->setPlaceholder(tr("Preparing the study: %1").arg(stage));
    });

    resize(1400, 900);
    if (!app_.settings().geometry.isEmpty()) restoreGeometry(app_.settings().geometry);
    if (!app_.settings().windowState.isEmpty())
        restoreState(app_.settings().windowState);
    else // first start: slices and overview wide enough to read beside the endoluminal view
        resizeDocks({slicesDock_, overviewDock_}, {300, 360}, Qt::Horizontal);
    refreshRecent();
    refreshStatus();
    refreshPlayback();
}

MainWindow::~MainWindow() = default;

QAction* MainWindow::action(const QString& name) const { return findChild<QAction*>(name); }

QAction* MainWindow::addAction(QMenu* menu, const QString& name, const QString& text, const QKeySequence& key,
                               std::function<void()> slot) {
    auto* a = new QAction(text, this);
    a->setObjectName(name);
    if (!key.isEmpty()) a->setShortcut(key);
    a->setShortcutContext(Qt::WindowShortcut);
    connect(a, &QAction::triggered, this, [slot = std::move(slot)] { slot(); });
    menu->addAction(a);
    QMainWindow::addAction(a); // shortcuts work while the menu bar is hidden, too
    return a;
}

void MainWindow::buildActions() {
    auto& fl = app_.flight();
    QMenu* file = menuBar()->addMenu(tr("&File"));
    addAction(file, "openVolume", tr("&Open volume file..."), QKeySequence::Open, [this] { openVolumeDialog(); });
    addAction(file, "openFolder", tr("Open &DICOM folder..."), QKeySequence(tr("Ctrl+Shift+O")),
              [this] { openFolderDialog(); });
    addAction(file, "openPhantom", tr("Open the built-in &phantom"), QKeySequence(tr("Ctrl+Shift+P")),
              [this] { app_.openPhantom(); });
    recentMenu_ = file->addMenu(tr("Open &recent"));
    file->addSeparator();
    addAction(file, "saveView", tr("Save &view as PNG..."), QKeySequence(tr("F12")),
              [this] { saveViewScreenshotDialog(false); });
    addAction(file, "saveViewSized", tr("Save view as PNG at a chosen &size..."), QKeySequence(tr("Shift+F12")),
              [this] { saveViewScreenshotDialog(true); });
    addAction(file, "saveWindow", tr("Save &window as PNG..."), QKeySequence(tr("Ctrl+F12")),
              [this] { saveWindowScreenshotDialog(); });
    file->addSeparator();
    addAction(file, "quit", tr("&Quit"), QKeySequence::Quit, [this] { close(); });

    QMenu* flight = menuBar()->addMenu(tr("F&light"));
    addAction(flight, "autopilotToggle", tr("Start/stop &autopilot"), QKeySequence(Qt::Key_Space),
              [&fl] { fl.toggleAutopilot(); });
    addAction(flight, "autopilotAntegrade", tr("Autopilot &antegrade (rectum to caecum)"), QKeySequence(tr("F5")),
              [&fl] { fl.startAutopilot(Autopilot::Antegrade); });
    addAction(flight, "autopilotRetrograde", tr("Autopilot &retrograde (caecum to rectum)"), QKeySequence(tr("F6")),
              [&fl] { fl.startAutopilot(Autopilot::Retrograde); });
    QAction* next = addAction(flight, "continueSegment", tr("Continue in the &next segment (past a collapsed part)"),
                              QKeySequence(Qt::Key_N), [this, &fl] {
                                  if (fl.continueInNextSegment()) return;
                                  showStatus(
                                      fl.mode() == FlightController::Mode::Playback
                                          ? tr("No next segment to continue in during playback")
                                          : tr("No next segment to continue in: the autopilot has not stopped "
                                               "here before a part too narrow to pass"),
                                      5000);
                              });
    next->setAutoRepeat(false); // a held N says it once
    addAction(flight, "goStart", tr("Go to the &start"), QKeySequence(Qt::Key_Home),
              [&fl] { fl.goToStart(Autopilot::Antegrade); });
    addAction(flight, "goEnd", tr("Go to the &end"), QKeySequence(Qt::Key_End),
              [&fl] { fl.goToStart(Autopilot::Retrograde); });
    addAction(flight, "faster", tr("&Faster"), QKeySequence(Qt::Key_Plus),
              [this] { app_.setSpeed(app_.flight().speed() * 1.25); });
    addAction(flight, "slower", tr("S&lower"), QKeySequence(Qt::Key_Minus),
              [this] { app_.setSpeed(app_.flight().speed() / 1.25); });
    flight->addSeparator();
    recordAction_ = addAction(flight, "record", tr("&Record flight"), QKeySequence(Qt::Key_R), [&fl] {
        if (fl.recording())
            fl.stopRecording();
        else
            fl.startRecording();
    });
    recordAction_->setCheckable(true);
    addAction(flight, "saveRecording", tr("&Save recording..."), QKeySequence::Save, [this] { saveRecordingDialog(); });

    QMenu* play = menuBar()->addMenu(tr("&Playback"));
    addAction(play, "openPath", tr("&Open path file..."), QKeySequence(tr("Ctrl+P")), [this] { openPathDialog(); });
    addAction(play, "playRecording", tr("Play the &recording"), QKeySequence(tr("Ctrl+R")), [this, &fl] {
        if (fl.recording()) fl.stopRecording();
        if (fl.recorded().frames.empty()) {
            showStatus(tr("Nothing recorded yet (R starts recording)"), 5000);
            return;
        }
        fl.loadPlayback(fl.recorded());
        fl.play();
    });
    addAction(play, "playPause", tr("&Play/pause"), QKeySequence(Qt::Key_P), [&fl] { fl.togglePlay(); });
    addAction(play, "stepForward", tr("Step &forward"), QKeySequence(Qt::Key_Period), [&fl] { fl.stepFrames(1); });
    addAction(play, "stepBack", tr("Step &back"), QKeySequence(Qt::Key_Comma), [&fl] { fl.stepFrames(-1); });
    addAction(play, "playFaster", tr("Play f&aster"), QKeySequence(Qt::Key_BracketRight),
              [&fl] { fl.setPlaybackRate(fl.playbackRate() * 2.0); });
    addAction(play, "playSlower", tr("Play &slower"), QKeySequence(Qt::Key_BracketLeft),
              [&fl] { fl.setPlaybackRate(fl.playbackRate() / 2.0); });
    addAction(play, "leavePlayback", tr("&Leave playback (fly from here)"), QKeySequence(Qt::Key_Escape),
              [&fl] { fl.stopPlayback(); });

    QMenu* view = menuBar()->addMenu(tr("&View"));
    QMenu* modes = view->addMenu(tr("Render &mode"));
    modeGroup_ = new QActionGroup(this);
    int n = 1;
    for (RenderMode m : {RenderMode::PRC, RenderMode::DFB, RenderMode::LEAP, RenderMode::ORACLE}) {
        const QString name = QString::fromLatin1(modeName(m));
        QAction* a = addAction(modes, "mode_" + name, name.toUpper(), QKeySequence(QString::number(n++)),
                               [this, m] { app_.setRenderMode(m); });
        a->setCheckable(true);
        a->setChecked(app_.settings().mode == m);
        modeGroup_->addAction(a);
    }
    QMenu* tfs = view->addMenu(tr("&Transfer function"));
    tfGroup_ = new QActionGroup(this);
    for (const auto& p : app_.tfPresets()) {
        QAction* a = addAction(tfs, "tf_" + p.name, p.title, {}, [this, name = p.name] { app_.setTfPreset(name); });
        a->setCheckable(true);
        a->setChecked(p.name == app_.currentTfName());
        tfGroup_->addAction(a);
    }
    QMenu* scales = view->addMenu(tr("Render &resolution"));
    scaleGroup_ = new QActionGroup(this);
    for (auto [scale, text] : {std::pair{1.0, tr("Full")}, {0.5, tr("Half")}, {0.25, tr("Quarter")}}) {
        QAction* a = addAction(scales, QStringLiteral("scale_%1").arg(static_cast<int>(scale * 100)), text, {},
                               [this, scale = scale] { app_.setRenderScale(scale); });
        a->setCheckable(true);
        a->setChecked(std::abs(app_.settings().renderScale - scale) < 1e-6);
        scaleGroup_->addAction(a);
    }
    addAction(view, "fov", tr("&Field of view..."), QKeySequence(Qt::Key_F), [this] {
        bool ok = false;
        const double fov = QInputDialog::getDouble(this, tr("Field of view"), tr("Vertical field of view (degrees):"),
                                                   app_.settings().fovDeg, 20.0, 150.0, 0, &ok);
        if (ok) {
            app_.setFov(fov);
            endo_->setFovDeg(fov);
        }
    });
    view->addSeparator();
    for (QDockWidget* d : {slicesDock_, overviewDock_, playDock_, helpDock_}) view->addAction(d->toggleViewAction());
    addAction(view, "studyInfo", tr("Study &information..."), QKeySequence(tr("Ctrl+I")), [this] {
        const QString text = studyInfoText();
        showInfo(this, tr("Study information"), text.isEmpty() ? tr("No study open.") : text);
    });
    addAction(view, "resetLayout", tr("Reset &layout"), {}, [this] {
        for (QDockWidget* d : {slicesDock_, overviewDock_, playDock_}) {
            d->setFloating(false);
            d->show();
        }
        addDockWidget(Qt::RightDockWidgetArea, slicesDock_);
        addDockWidget(Qt::RightDockWidgetArea, overviewDock_);
        addDockWidget(Qt::BottomDockWidgetArea, playDock_);
        helpDock_->hide();
    });

    QMenu* helpMenu = menuBar()->addMenu(tr("&Help"));
    helpDock_->toggleViewAction()->setShortcut(QKeySequence::HelpContents);
    helpDock_->toggleViewAction()->setText(tr("&Keys and mouse"));
    helpMenu->addAction(helpDock_->toggleViewAction());
    QMainWindow::addAction(helpDock_->toggleViewAction());
    addAction(helpMenu, "about", tr("&About vcnav"), {}, [this] {
        showInfo(this, tr("About vcnav"),
                 tr("vcnav %1: virtual colonoscopy with a CPU space-leaping ray caster after Wan, Sadiq and "
                    "Kaufman, \"Fast and Reliable Space Leaping for Interactive Volume Rendering\" (IEEE "
                    "Visualization 2002).")
                     .arg(QApplication::applicationVersion()));
    });
    help_->setHtml(helpHtml());
}

QString MainWindow::helpHtml() const {
    QString h = tr("<h3>Flying</h3><table>"
                   "<tr><td><b>W</b> / <b>Up</b></td><td>fly forward (hold)</td></tr>"
                   "<tr><td><b>S</b> / <b>Down</b></td><td>fly backward (hold)</td></tr>"
                   "<tr><td><b>A</b>, <b>D</b> / <b>Left</b>, <b>Right</b></td><td>turn (hold)</td></tr>"
                   "<tr><td>drag in the view</td><td>look around</td></tr>"
                   "<tr><td>click in a slice or the overview</td><td>move the camera there (nearest place at two "
                   "voxels from the wall)</td></tr></table>"
                   "<p>Click the endoluminal view first so that it has the keyboard.</p><h3>Shortcuts</h3><table>");
    for (QAction* a : actions()) {
        if (a->shortcut().isEmpty()) continue;
        h += QStringLiteral("<tr><td><b>%1</b></td><td>%2</td></tr>")
                 .arg(a->shortcut().toString(QKeySequence::NativeText).toHtmlEscaped(),
                      a->text().remove(QLatin1Char('&')).toHtmlEscaped());
    }
    h += tr("</table><h3>Slices and overview</h3><p>Slices: drag with the left button for window/level, right "
            "button to zoom, middle button to pan. Overview: left button rotates, right zooms, middle pans.</p>");
    return h;
}

void MainWindow::buildDocks() {
    auto* slices = new QWidget;
    auto* sl = new QVBoxLayout(slices);
    sl->setContentsMargins(2, 2, 2, 2);
    const char* names[3] = {"Axial", "Coronal", "Sagittal"};
    const int axes[3] = {2, 1, 0};
    for (int i = 0; i < 3; ++i) {
        auto* label = new QLabel(tr(names[i]));
        sl->addWidget(label);
        mpr_[static_cast<std::size_t>(i)] = new MprView(axes[i], slices);
        mpr_[static_cast<std::size_t>(i)]->setObjectName(QString::fromLatin1(names[i]).toLower());
        sl->addWidget(mpr_[static_cast<std::size_t>(i)], 1);
        connect(mpr_[static_cast<std::size_t>(i)], &VtkView::clickedLocal, this, [this](glm::dvec3 local) {
            if (auto s = app_.study()) app_.flight().moveTo(s->ct.grid().localToWorld(local));
        });
    }
    slicesDock_ = new QDockWidget(tr("Slices"), this);
    slicesDock_->setObjectName(QStringLiteral("slicesDock"));
    slicesDock_->setWidget(slices);
    addDockWidget(Qt::RightDockWidgetArea, slicesDock_);

    overview_ = new OverviewView(this);
    overview_->setObjectName(QStringLiteral("overview"));
    connect(overview_, &VtkView::clickedLocal, this, [this](glm::dvec3 local) {
        if (auto s = app_.study()) app_.flight().moveTo(s->ct.grid().localToWorld(local));
    });
    overviewDock_ = new QDockWidget(tr("Overview"), this);
    overviewDock_->setObjectName(QStringLiteral("overviewDock"));
    overviewDock_->setWidget(overview_);
    addDockWidget(Qt::RightDockWidgetArea, overviewDock_);
    splitDockWidget(slicesDock_, overviewDock_, Qt::Horizontal);
    // A dock shown again from the View menu: the layout as it is now is the one to keep.
    for (QDockWidget* d : {slicesDock_, overviewDock_})
        connect(d->toggleViewAction(), &QAction::triggered, this, [this](bool on) {
            if (on) startLayout_.clear();
        });

    auto* bar = new QWidget;
    auto* bl = new QHBoxLayout(bar);
    bl->setContentsMargins(4, 2, 4, 2);
    auto tool = [&](const QString& text, const QString& tip, std::function<void()> f) {
        auto* b = new QToolButton;
        b->setText(text);
        b->setToolTip(tip);
        b->setFocusPolicy(Qt::NoFocus);
        connect(b, &QToolButton::clicked, this, [f = std::move(f)] { f(); });
        bl->addWidget(b);
        return b;
    };
    auto& fl = app_.flight();
    tool(QStringLiteral("|<"), tr("Step back (,)"), [&fl] { fl.stepFrames(-1); });
    playButton_ = tool(tr("Play"), tr("Play/pause (P)"), [&fl] { fl.togglePlay(); });
    tool(QStringLiteral(">|"), tr("Step forward (.)"), [&fl] { fl.stepFrames(1); });
    timeline_ = new QSlider(Qt::Horizontal);
    timeline_->setObjectName(QStringLiteral("timeline"));
    timeline_->setRange(0, 1000);
    timeline_->setFocusPolicy(Qt::NoFocus);
    connect(timeline_, &QSlider::sliderPressed, this, [this] { sliderDragging_ = true; });
    connect(timeline_, &QSlider::sliderReleased, this, [this] { sliderDragging_ = false; });
    connect(timeline_, &QSlider::valueChanged, this, [this, &fl](int v) {
        if (!timeline_->isSliderDown() && !sliderDragging_) return; // moved by refreshPlayback
        fl.seek(fl.player().duration() * v / 1000.0);
    });
    connect(timeline_, &QSlider::actionTriggered, this, [this, &fl](int) {
        // Clicks in the groove (page steps) seek too.
        if (!timeline_->isSliderDown())
            QMetaObject::invokeMethod(this, [this, &fl] { fl.seek(fl.player().duration() * timeline_->value() / 1000.0); },
                                      Qt::QueuedConnection);
    });
    bl->addWidget(timeline_, 1);
    timeLabel_ = new QLabel;
    timeLabel_->setMinimumWidth(170);
    bl->addWidget(timeLabel_);
    auto* rate = new QComboBox;
    rate->setFocusPolicy(Qt::NoFocus);
    for (double r : {0.25, 0.5, 1.0, 2.0, 4.0}) rate->addItem(QStringLiteral("%1x").arg(r), r);
    rate->setCurrentIndex(2);
    connect(rate, qOverload<int>(&QComboBox::activated), this,
            [rate, &fl](int i) { fl.setPlaybackRate(rate->itemData(i).toDouble()); });
    connect(&fl, &FlightController::playbackChanged, rate, [rate, &fl] {
        const int i = rate->findData(fl.playbackRate());
        if (i >= 0) rate->setCurrentIndex(i);
    });
    bl->addWidget(rate);
    // One row: the dock must not take the endoluminal view's height.
    bar->setMaximumHeight(bar->sizeHint().height() + 4);
    playDock_ = new QDockWidget(tr("Playback"), this);
    playDock_->setObjectName(QStringLiteral("playbackDock"));
    playDock_->setWidget(bar);
    addDockWidget(Qt::BottomDockWidgetArea, playDock_);

    help_ = new QTextBrowser;
    helpDock_ = new QDockWidget(tr("Help"), this);
    helpDock_->setObjectName(QStringLiteral("helpDock"));
    helpDock_->setWidget(help_);
    addDockWidget(Qt::LeftDockWidgetArea, helpDock_);
    helpDock_->hide();
}

void MainWindow::buildStatusBar() {
    auto label = [this](int minWidth) {
        auto* l = new QLabel;
        l->setMinimumWidth(minWidth);
        l->setContentsMargins(6, 0, 6, 0); // a field that outgrows its width does not run into the next
        statusBar()->addPermanentWidget(l);
        return l;
    };
    // The whole of a message cut by showStatus is the tooltip while it shows. Another message
    // (a menu item's status tip) or none ends it.
    connect(statusBar(), &QStatusBar::messageChanged, statusBar(), [this](const QString& shown) {
        if (shown.isEmpty() || shown != statusShown_) {
            statusFull_.clear();
            statusShown_.clear();
            statusTimer_.stop();
            statusBar()->setToolTip({});
        }
    });
    statusTimer_.setSingleShot(true);
    connect(&statusTimer_, &QTimer::timeout, statusBar(), &QStatusBar::clearMessage);
    statusBar()->installEventFilter(this);
    flightLabel_ = label(160);
    modeLabel_ = label(90);
    fpsLabel_ = label(150);
    clearLabel_ = label(150);
    progress_ = new QProgressBar;
    progress_->setRange(0, 100);
    progress_->setMinimumWidth(220);
    progress_->setVisible(false);
    cancel_ = new QPushButton(tr("Cancel"));
    cancel_->setObjectName(QStringLiteral("cancelOpen"));
    cancel_->setVisible(false);
    connect(cancel_, &QPushButton::clicked, &app_, &AppController::cancelOpen);
    statusBar()->addWidget(progress_);
    statusBar()->addWidget(cancel_);
}

void MainWindow::showStatus(const QString& text, int ms) {
    statusFull_ = text;
    statusShown_.clear();
    statusTimer_.stop();
    fitStatus();
    if (ms > 0) statusTimer_.start(ms);
}

void MainWindow::fitStatus() {
    if (statusFull_.isEmpty()) return;
    QStatusBar* bar = statusBar();
    // QStatusBar draws a message from x = 6 to 2 pixels short of the first permanent field
    // shown (QStatusBarPrivate::messageRect). Fitted again whenever the bar is resized or laid
    // out (eventFilter): before the window is shown the bar is narrow.
    int right = bar->width() - 12;
    for (QLabel* l : {flightLabel_, modeLabel_, fpsLabel_, clearLabel_})
        if (l && l->isVisible() && l->x() > 0) right = std::min(right, l->x() - 2);
    const int room = right - 6;
    const QString shown = room > 0 ? bar->fontMetrics().elidedText(statusFull_, Qt::ElideRight, room) : statusFull_;
    if (shown == statusShown_ && bar->currentMessage() == shown) return;
    statusShown_ = shown;
    bar->showMessage(shown); // cleared by statusTimer_, so that fitting it again keeps its time
    bar->setToolTip(statusFull_);
}

bool MainWindow::eventFilter(QObject* watched, QEvent* event) {
    if (watched == statusBar() && (event->type() == QEvent::Resize || event->type() == QEvent::LayoutRequest) &&
        !statusFull_.isEmpty())
        // After the bar has handled it: the permanent fields are then where they will be drawn.
        QTimer::singleShot(0, this, [this] { fitStatus(); });
    return QMainWindow::eventFilter(watched, event);
}

QString MainWindow::autopilotStopText(const std::string& why, bool canContinue) {
    if (why.empty()) return tr("Autopilot: end of the centerline");
    const QString reason = QString::fromStdString(why);
    return canContinue ? tr("Autopilot stopped, N continues in the next segment: %1").arg(reason)
                       : tr("Autopilot stopped: %1").arg(reason);
}

QString MainWindow::statusText() const {
    return QStringList{flightLabel_->text(), modeLabel_->text(), fpsLabel_->text(), clearLabel_->text()}.join(" | ");
}

void MainWindow::refreshStatus() {
    const auto& fl = app_.flight();
    QString flight;
    switch (fl.mode()) {
    case FlightController::Mode::Manual: flight = tr("manual"); break;
    case FlightController::Mode::Autopilot:
        flight = tr("autopilot %1").arg(QString::fromLatin1(toString(fl.autopilotDirection())));
        break;
    case FlightController::Mode::Playback: flight = tr("playback"); break;
    }
    flight += tr(", %1 mm/s").arg(fl.speed(), 0, 'f', 0);
    if (fl.recording()) flight += tr(", REC");
    flightLabel_->setText(flight);
    modeLabel_->setText(QString::fromLatin1(modeName(app_.settings().mode)).toUpper() +
                        (app_.lastFrame().stats.leapFellBack ? tr(" (DFB)") : QString()));
    fpsLabel_->setText(app_.study() ? tr("%1 fps, %2 ms")
                                          .arg(app_.framesPerSecond(), 0, 'f', 1)
                                          .arg(app_.lastFrame().stats.renderMs, 0, 'f', 1)
                                    : QString());
    clearLabel_->setText(app_.study() ? tr("clearance %1 mm").arg(fl.clearanceMm(), 0, 'f', 1) : QString());
    if (modeGroup_)
        for (QAction* a : modeGroup_->actions())
            a->setChecked(a->objectName() == QStringLiteral("mode_") + QString::fromLatin1(modeName(app_.settings().mode)));
    if (tfGroup_)
        for (QAction* a : tfGroup_->actions()) a->setChecked(a->objectName() == QStringLiteral("tf_") + app_.currentTfName());
}

void MainWindow::refreshPlayback() {
    const auto& fl = app_.flight();
    const auto& pl = fl.player();
    const bool has = !pl.empty();
    timeline_->setEnabled(has);
    playButton_->setText(fl.playing() ? tr("Pause") : tr("Play"));
    if (!sliderDragging_ && has) {
        const QSignalBlocker block(timeline_);
        timeline_->setValue(pl.duration() > 0 ? static_cast<int>(std::lround(1000.0 * fl.playbackTime() / pl.duration())) : 0);
    }
    timeLabel_->setText(has ? tr("%1 / %2 s, frame %3 / %4")
                                  .arg(fl.playbackTime(), 0, 'f', 1)
                                  .arg(pl.duration(), 0, 'f', 1)
                                  .arg(pl.frameAt(fl.playbackTime()) + 1)
                                  .arg(pl.frameCount())
                            : tr("no path loaded"));
    refreshStatus();
}

void MainWindow::onStudyChanged() {
    auto study = app_.study();
    if (!study) return;
    setWindowTitle(QStringLiteral("vcnav - ") + study->title);
    const auto image = toDisplayImage(study->ct);
    for (MprView* m : mpr_) m->setStudy(study, image);
    overview_->setStudy(study, lumenSurface(study->pre.lumen));
    endo_->setPlaceholder(QString());
    const std::size_t notes = study->allNotes().size();
    const QString more = notes ? tr(" (%n note(s): Ctrl+I)", "", static_cast<int>(notes)) : QString();
    showStatus((study->fromCache ? tr("Opened %1 from the cache in %2 s").arg(study->title).arg(study->preprocessSeconds, 0, 'f', 1)
                                 : tr("Opened %1, preprocessed in %2 s").arg(study->title).arg(study->preprocessSeconds, 0, 'f', 1)) +
                   more,
               8000);
    refreshRecent();
    onPose();
    endo_->setFocus();
}

QString MainWindow::studyInfoText() const {
    const auto study = app_.study();
    if (!study) return {};
    const Grid& g = study->ct.grid();
    QStringList lines;
    lines << tr("%1").arg(study->title);
    lines << tr("Source: %1").arg(study->source.isEmpty() ? tr("the built-in colon phantom") : study->source);
    if (study->series)
        lines << tr("Series: %1, %2 slices").arg(QString::fromStdString(study->series->uid.empty() ? "(no UID)" : study->series->uid))
                     .arg(study->series->slices);
    lines << tr("Grid: %1 x %2 x %3 voxels of %4 x %5 x %6 mm (%7)")
                 .arg(g.dim(0)).arg(g.dim(1)).arg(g.dim(2))
                 .arg(g.spacing(0), 0, 'g', 4).arg(g.spacing(1), 0, 'g', 4).arg(g.spacing(2), 0, 'g', 4)
                 .arg(QString::fromUtf8(toString(g.kind())));
    lines << tr("Lumen: %1 ml in %2 component(s); centerline %3 mm; transfer function %4")
                 .arg(study->pre.lumenVolumeMl, 0, 'f', 1).arg(study->pre.lumenComponents)
                 .arg(study->pre.centerlineLengthMm, 0, 'f', 0).arg(QString::fromStdString(study->tfName));
    lines << (study->fromCache ? tr("Read from the cache in %1 s").arg(study->preprocessSeconds, 0, 'f', 1)
                               : tr("Loaded and preprocessed in %1 s").arg(study->preprocessSeconds, 0, 'f', 1));
    if (const std::vector<std::string> notes = study->allNotes(); !notes.empty()) {
        lines << QString() << tr("Notes:");
        for (const auto& n : notes) lines << QStringLiteral("- ") + QString::fromStdString(n);
    }
    return lines.join(QLatin1Char('\n'));
}

void MainWindow::onPose() {
    const CameraPose p = app_.flight().pose();
    for (MprView* m : mpr_) m->setCamera(p, app_.settings().fovDeg);
    overview_->setCamera(p, app_.settings().fovDeg);
    refreshStatus();
}

void MainWindow::onSeriesChoice(const io::SeriesInfo& loaded, const std::vector<io::SeriesInfo>& others) {
    std::vector<io::SeriesInfo> all{loaded};
    all.insert(all.end(), others.begin(), others.end());
    QStringList items;
    for (const auto& s : all)
        items << QStringLiteral("%1 (%2, %3 slices) %4")
                     .arg(QString::fromStdString(s.description.empty() ? "no description" : s.description),
                          QString::fromStdString(s.modality))
                     .arg(s.slices)
                     .arg(QString::fromStdString(s.uid));
    bool ok = false;
    const QString pick = QInputDialog::getItem(this, tr("Choose a series"), tr("This folder holds several series:"),
                                               items, 0, false, &ok);
    if (!ok) {
        showStatus(tr("Opening cancelled"), 5000);
        return;
    }
    const int i = static_cast<int>(items.indexOf(pick));
    if (i <= 0)
        app_.loader().continueWith();
    else
        app_.open(app_.pendingPath(), all[static_cast<std::size_t>(i)].uid);
}

void MainWindow::refreshRecent() {
    recentMenu_->clear();
    for (const QString& f : app_.settings().recentFiles) {
        QAction* a = recentMenu_->addAction(f);
        connect(a, &QAction::triggered, this, [this, f] {
            lastDir_ = f;
            app_.open(f);
        });
    }
    recentMenu_->setEnabled(!app_.settings().recentFiles.isEmpty());
}

void MainWindow::openVolumeDialog() {
    const QString f = QFileDialog::getOpenFileName(
        this, tr("Open a volume"), QString(),
        tr("Volumes (*.mha *.mhd *.nrrd *.nhdr *.nii *.nii.gz *.raw *.dcm);;All files (*)"));
    if (f.isEmpty()) return;
    lastDir_ = f;
    app_.open(f);
}

void MainWindow::openFolderDialog() {
    const QString d = QFileDialog::getExistingDirectory(this, tr("Open a DICOM folder"));
    if (d.isEmpty()) return;
    lastDir_ = d;
    app_.open(d);
}

void MainWindow::saveViewScreenshotDialog(bool chooseSize) {
    QSize size;
    if (chooseSize) {
        bool ok = false;
        const QString s = QInputDialog::getText(this, tr("Image size"), tr("Width x height in pixels:"),
                                                QLineEdit::Normal, QStringLiteral("1920x1080"), &ok);
        if (!ok) return;
        const QStringList wh = s.split(QLatin1Char('x'));
        const int w = wh.size() == 2 ? wh[0].trimmed().toInt() : 0, h = wh.size() == 2 ? wh[1].trimmed().toInt() : 0;
        if (w < 16 || h < 16 || w > 8192 || h > 8192) {
            showError(this, tr("Image size"), tr("'%1' is not a size from 16x16 to 8192x8192.").arg(s));
            return;
        }
        size = QSize(w, h);
    }
    // QFileDialog asks before replacing an existing file.
    const QString f = QFileDialog::getSaveFileName(this, tr("Save the view"), QStringLiteral("vcnav-view.png"),
                                                   tr("PNG images (*.png)"));
    if (f.isEmpty()) return;
    app_.saveViewScreenshot(f, size);
}

void MainWindow::saveWindowScreenshotDialog() {
    const QString f = QFileDialog::getSaveFileName(this, tr("Save the window"), QStringLiteral("vcnav-window.png"),
                                                   tr("PNG images (*.png)"));
    if (f.isEmpty()) return;
    if (app_.saveImage(f, grab().toImage())) showStatus(tr("Saved %1").arg(f), 5000);
}

void MainWindow::saveRecordingDialog() {
    auto& fl = app_.flight();
    if (fl.recording()) fl.stopRecording();
    if (fl.recorded().frames.empty()) {
        showError(this, tr("Save recording"), tr("Nothing has been recorded yet: press R to start and stop recording."));
        return;
    }
    const QString f = QFileDialog::getSaveFileName(this, tr("Save the recording"), QStringLiteral("flight.json"),
                                                   tr("Path files (*.json)"));
    if (f.isEmpty()) return;
    app_.saveRecording(f); // written in the background: recordingSaved or errorOccurred follow
    showStatus(tr("Saving %1...").arg(f), 0);
}

void MainWindow::openPathDialog() {
    const QString f = QFileDialog::getOpenFileName(this, tr("Open a path file"), QString(), tr("Path files (*.json);;All files (*)"));
    if (f.isEmpty()) return;
    openPathFile(f);
}

void MainWindow::openPathFile(const QString& f) {
    // Read in the background (an hour's path file is 12 MB): pathOpened or errorOccurred follow.
    app_.openPath(f);
    if (app_.pathOpening()) showStatus(tr("Reading %1...").arg(f), 0);
}

void MainWindow::setEndoViewSize(QSize size) {
    endo_->setFixedSize(size);
    app_.setViewSize(endo_->renderSize());
}

void MainWindow::hideSideViewsForThisRun() {
    startLayout_ = saveState();
    for (QDockWidget* d : {slicesDock_, overviewDock_}) d->hide();
}

QString MainWindow::sideViewsShown() const {
    const bool slices = !slicesDock_->isHidden(), overview = !overviewDock_->isHidden();
    return slices && overview ? QStringLiteral("slices and overview")
           : slices           ? QStringLiteral("slices")
           : overview         ? QStringLiteral("overview")
                              : QString();
}

QByteArray MainWindow::layoutToSave() const {
    return startLayout_.isEmpty() ? saveState() : startLayout_;
}

void MainWindow::saveSettings() {
    auto& s = app_.mutableSettings();
    s.geometry = saveGeometry();
    s.windowState = layoutToSave();
    QSettings qs(AppSettings::file(), QSettings::IniFormat);
    s.save(qs);
}

void MainWindow::closeEvent(QCloseEvent* e) {
    if (app_.fileJobsPending()) {
        // A recording being saved: wait for it here, where a failure can still be shown and the
        // window kept open (the recording is in memory; save it elsewhere).
        QApplication::setOverrideCursor(Qt::WaitCursor);
        const auto failed = app_.savesFailed();
        app_.finishFileJobs();
        QApplication::restoreOverrideCursor();
        if (app_.savesFailed() != failed) {
            e->ignore();
            return;
        }
    }
    saveSettings();
    QMainWindow::closeEvent(e);
}

void MainWindow::dragEnterEvent(QDragEnterEvent* e) {
    if (e->mimeData()->hasUrls() && !e->mimeData()->urls().isEmpty() && e->mimeData()->urls().first().isLocalFile())
        e->acceptProposedAction();
}

void MainWindow::dropEvent(QDropEvent* e) {
    const auto urls = e->mimeData()->urls();
    if (urls.isEmpty() || !urls.first().isLocalFile()) return;
    const QString f = urls.first().toLocalFile();
    // A path file dropped while a study is open is played back; anything else is a study.
    if (f.endsWith(QStringLiteral(".json"), Qt::CaseInsensitive) && !f.endsWith(QStringLiteral(".raw.json")) &&
        app_.study() && QFileInfo(f).isFile()) {
        openPathFile(f);
    } else {
        lastDir_ = f;
        app_.open(f);
    }
    e->acceptProposedAction();
}

} // namespace vcnav::gui
