// The main window under a virtual display: a bad file gives a message box and the window keeps
// working; --endo-only hides the side views; flying and exporting from the actions; a click in
// a slice moves the camera.
#include "app_controller.hpp"
#include "endo_view.hpp"
#include "main_window.hpp"
#include "messages.hpp"
#include "test_backend.hpp"
#include "vtk_convert.hpp"
#include "vtk_views.hpp"

#include "vcnav/engine/centerline.hpp"
#include "vcnav/io/volume_io.hpp"

#include <QAction>
#include <QApplication>
#include <QDockWidget>
#include <QFile>
#include <QSignalSpy>
#include <QStatusBar>
#include <QLabel>
#include <QSurfaceFormat>
#include <QTemporaryDir>
#include <QTest>
#include <vtkCamera.h>
#include <vtkCellArray.h>
#include <vtkIdList.h>
#include <vtkNew.h>
#include <vtkPolyData.h>
#include <vtkRenderer.h>
#include <QVTKOpenGLNativeWidget.h>
#include <vtkRenderWindow.h>

using namespace vcnav;
using namespace vcnav::gui;
using vcnav::gui::test::waitFor;

// QSKIP returns from the function it is in: a macro, so that it ends the test function.
#define REQUIRE_GL()                                                                               \
    do {                                                                                           \
        QString why_;                                                                              \
        if (!test::openGlAvailable(&why_)) QSKIP(qPrintable(why_));                                \
    } while (false)

// The main window at 1000x700 on the test backend, shown.
struct Shown {
    test::TestBackend b;
    AppController app{b, AppSettings{}};
    MainWindow w{app};
    Shown() {
        w.resize(1000, 700);
        w.show();
    }
};

class TestGuiWindow : public QObject {
    Q_OBJECT
    QTemporaryDir dir_;
    QString tube_;
    QStringList messages_;

    // The window shown, the tube opened and its first frame displayed.
    bool showTube(Shown& s) {
        if (!QTest::qWaitForWindowExposed(&s.w)) return false;
        s.app.open(tube_);
        return waitFor([&] { return s.app.framesDisplayed() > 0; });
    }

private slots:
    void initTestCase() {
        tube_ = dir_.filePath("tube.mha");
        io::writeMha(tube_.toStdString(), test::tubeVolume());
        // Every message box is recorded and dismissed as soon as it is shown.
        setMessageHook([this](QMessageBox& box) {
            messages_ << box.text();
            box.done(QMessageBox::Ok);
        });
    }

    void badFileShowsMessageBoxAndAppKeepsWorking() {
        REQUIRE_GL();
        test::TestBackend b;
        AppController app(b, AppSettings{});
        MainWindow w(app);
        w.show();
        QVERIFY(QTest::qWaitForWindowExposed(&w));
        messages_.clear();
        const QString bad = dir_.filePath("garbage.nii");
        {
            QFile f(bad);
            QVERIFY(f.open(QIODevice::WriteOnly));
            f.write("this is not a NIfTI file");
        }
        app.open(bad);
        QVERIFY(waitFor([&] { return messages_.size() == 1; }));
        QVERIFY(!messages_.first().isEmpty());
        QVERIFY(waitFor([&] { return !w.findChild<QMessageBox*>("vcnavMessage"); }, 2000)); // dismissed
        QVERIFY(!app.study());
        app.open(tube_);
        QVERIFY(waitFor([&] { return app.framesDisplayed() > 0; }));
        QVERIFY(w.windowTitle().contains("tube.mha"));
        QVERIFY(w.statusText().contains("clearance"));
        QCOMPARE(messages_.size(), 1);
    }

    void endoOnlyHidesSideViews() {
        REQUIRE_GL();
        Shown shown;
        QVERIFY(QTest::qWaitForWindowExposed(&shown.w));
        auto& [backend, app, w] = shown;
        QCOMPARE(w.sideViewsShown(), QString("slices and overview"));
        QVERIFY(w.mprView(0)->isVisible() && w.overview()->isVisible());
        const QByteArray before = w.saveState();
        // --endo-only: no slice or overview view is shown (so none is drawn), the flight is.
        w.hideSideViewsForThisRun();
        QCOMPARE(w.sideViewsShown(), QString());
        QVERIFY(!w.mprView(0)->isVisible() && !w.mprView(2)->isVisible() && !w.overview()->isVisible());
        app.open(tube_);
        QVERIFY(waitFor([&] { return app.framesDisplayed() > 0; }));
        QVERIFY(w.endoView()->isVisible());
        // Closing now would keep the layout the run started with, not the hidden docks.
        QVERIFY(w.saveState() != before);
        QCOMPARE(w.layoutToSave(), before);
        // The View menu brings a dock back; from then on the layout as it is is the one saved.
        auto* slices = w.findChild<QDockWidget*>(QStringLiteral("slicesDock"));
        QVERIFY(slices && !slices->toggleViewAction()->isChecked());
        slices->toggleViewAction()->trigger();
        QCOMPARE(w.sideViewsShown(), QString("slices"));
        QVERIFY(w.mprView(0)->isVisible() && !w.overview()->isVisible());
        QCOMPARE(w.layoutToSave(), w.saveState());
        w.saveSettings();
        QCOMPARE(app.settings().windowState, w.saveState());
    }

    void flyAndExport() {
        REQUIRE_GL();
        Shown shown;
        QVERIFY(showTube(shown));
        auto& [backend, app, w] = shown;
        const glm::dvec3 start = app.flight().pose().eye;
        w.action("autopilotToggle")->trigger();
        QVERIFY(app.flight().mode() == FlightController::Mode::Autopilot);
        QVERIFY(w.statusText().contains("autopilot"));
        QVERIFY(waitFor([&] { return app.flight().pose().eye.z > start.z + 3.0; }, 15000));
        w.action("autopilotToggle")->trigger();
        QVERIFY(app.flight().mode() == FlightController::Mode::Manual);
        // Render mode from its action, reflected in the status bar.
        w.action("mode_prc")->trigger();
        QVERIFY(app.settings().mode == RenderMode::PRC);
        QVERIFY(w.statusText().contains("PRC"));
        // The whole window, with the VTK views in it.
        const QImage shot = w.grab().toImage();
        QCOMPARE(shot.size(), w.size() * w.devicePixelRatioF());
        const QString out = dir_.filePath("window.png");
        QVERIFY(app.saveImage(out, shot));
        QCOMPARE(QImage(out).size(), shot.size());
        // Never overwrite without asking: the answer "no" leaves the file alone.
        setOverwriteAnswer([](const QString&) { return false; });
        QVERIFY(!confirmOverwrite(&w, out));
        setOverwriteAnswer([](const QString&) { return true; });
        QVERIFY(confirmOverwrite(&w, out));
        setOverwriteAnswer({});
        QVERIFY(confirmOverwrite(&w, dir_.filePath("new.png")));
    }

    void mprClickMovesCamera() {
        REQUIRE_GL();
        Shown shown;
        QVERIFY(showTube(shown));
        auto& [backend, app, w] = shown;
        MprView* axial = w.mprView(0);
        QCOMPARE(axial->axis(), 2);
        axial->renderWindow()->Render();
        const glm::dvec3 before = app.flight().pose().eye;
        // The axial slice shows the whole 40 x 40 mm cross-section centred in the view; a click
        // 30% of the way from the centre to the left edge lies inside the tube, left of the axis.
        const QPoint p(axial->width() / 2 - static_cast<int>(0.3 * std::min(axial->width(), axial->height()) / 2),
                       axial->height() / 2);
        QTest::mouseClick(axial, Qt::LeftButton, Qt::NoModifier, p);
        QVERIFY(waitFor([&] { return glm::length(app.flight().pose().eye - before) > 1.0; }, 5000));
        const glm::dvec3 after = app.flight().pose().eye;
        QVERIFY2(after.x < before.x - 1.0, qPrintable(QString("x %1 -> %2").arg(before.x).arg(after.x)));
        QVERIFY(std::abs(after.z - before.z) < 1.0); // stays in the slice
        QVERIFY(app.flight().clearanceMm() >= 2.0 - 1e-6);
    }

    void longStatusMessageIsElidedWithTheWholeAsTooltip() {
        // The autopilot's stop message on the abdomen CT ran on under the permanent fields, cut
        // mid-letter, and its hint (N continues) came last, unseen.
        Shown shown;
        QVERIFY(QTest::qWaitForWindowExposed(&shown.w));
        MainWindow& w = shown.w;
        const QString why = MainWindow::autopilotStopText(
            "stopped at (3.5, -257.2, 272.4) mm, 1.2 mm along the centerline: the lumen ahead at (2.0, "
            "-257.0, 274.2) mm is too narrow for the 6.0 mm clearance; the next segment can be continued",
            true);
        QVERIFY2(why.startsWith("Autopilot stopped, N continues in the next segment: stopped at"), qPrintable(why));
        QVERIFY(MainWindow::autopilotStopText("x", false) == "Autopilot stopped: x");
        QVERIFY(MainWindow::autopilotStopText("", true) == "Autopilot: end of the centerline");
        QString text = why;
        for (int i = 0; i < 4; ++i) text += " " + why; // longer than any screen
        w.showStatus(text, 0);
        QStatusBar* bar = w.statusBar();
        const QString shownText = bar->currentMessage();
        QVERIFY2(shownText.endsWith(QChar(0x2026)) && shownText.startsWith("Autopilot stopped, N continues"),
                 qPrintable(shownText));
        // It fits left of the first permanent field, and the tooltip holds all of it.
        int right = bar->width();
        for (QLabel* l : bar->findChildren<QLabel*>())
            if (l->isVisible() && l->x() > 0) right = std::min(right, l->x());
        QVERIFY2(bar->fontMetrics().horizontalAdvance(shownText) <= right - 8,
                 qPrintable(QString("%1 px, room %2").arg(bar->fontMetrics().horizontalAdvance(shownText)).arg(right - 8)));
        QCOMPARE(bar->toolTip(), text);
        // Fitted again when the window is narrowed or widened (it was cut once, when shown).
        const auto widthOf = [&] { return bar->fontMetrics().horizontalAdvance(bar->currentMessage()); };
        const int wide = widthOf();
        w.resize(700, 700);
        QVERIFY(waitFor([&] { return widthOf() < wide - 200; }, 3000));
        QVERIFY(bar->currentMessage().endsWith(QChar(0x2026)));
        w.resize(1000, 700);
        QVERIFY(waitFor([&] { return widthOf() == wide; }, 3000));
        // A short one is shown whole; the tooltip goes with the message, and its time is kept
        // across fitting it again.
        w.showStatus("Saved x.png", 0);
        QCOMPARE(bar->currentMessage(), QString("Saved x.png"));
        bar->clearMessage();
        QVERIFY(bar->toolTip().isEmpty());
        w.showStatus(text, 300);
        w.resize(900, 700);
        QVERIFY(waitFor([&] { return bar->currentMessage().isEmpty(); }, 3000));
        QVERIFY(bar->toolTip().isEmpty());
    }

    void studyInformationShowsTheNotes() {
        // View > Study information (Ctrl+I): the study, its grid and lumen, and every note of
        // loading and preprocessing, which the window showed nowhere before (the cleansing's
        // assumption about the patient's position among them: a .mha has none).
        REQUIRE_GL();
        Shown shown;
        QVERIFY(showTube(shown));
        auto& [backend, app, w] = shown;
        const QString text = w.studyInfoText();
        QVERIFY2(text.contains("Grid: 40 x 40 x 80 voxels") && text.contains("Lumen: ") && text.contains("Notes:"),
                 qPrintable(text));
        QVERIFY2(text.contains("cleansing: no patient position in the file: taken as supine"), qPrintable(text));
        messages_.clear();
        w.action("studyInfo")->trigger();
        QVERIFY(waitFor([&] { return messages_.size() == 1; }));
        QCOMPARE(messages_.first(), text);
    }

    void centerlineBreaksAtComponentJumps() {
        // The overview draws the centerline piece by piece: the jump from one lumen component to
        // the next (more than kCenterlineJumpVoxels voxel widths between consecutive points) runs
        // through tissue and was drawn as a straight line across the abdomen (seen on the
        // abdomen CT). Pieces: 5 points 1 mm apart, a jump of 20 mm, 4 points, a jump, 1 point.
        const Grid grid = Grid::uniform({10, 10, 10}, glm::dvec3(1.0, 1.0, 2.0), glm::dvec3(-5.0, 0.0, 0.0));
        Path path;
        auto add = [&](double x, double y) { path.frames.push_back({0.0, CameraPose{{x, y, 1.0}, {1, 0, 0}, {0, 0, 1}}}); };
        for (int i = 0; i < 5; ++i) add(i, 0);
        for (int i = 0; i < 4; ++i) add(4 + i, 20);
        add(30, 30);
        const double jump = kCenterlineJumpVoxels * grid.maxVoxelWidth(); // 6 mm
        auto pieces = pathPolyline(path, grid, jump);
        QCOMPARE(pieces->GetNumberOfLines(), vtkIdType{2}); // the lone last point draws nothing
        QCOMPARE(pieces->GetNumberOfPoints(), vtkIdType{9});
        vtkNew<vtkIdList> ids;
        pieces->GetLines()->InitTraversal();
        QVERIFY(pieces->GetLines()->GetNextCell(ids));
        QCOMPARE(ids->GetNumberOfIds(), vtkIdType{5});
        QVERIFY(pieces->GetLines()->GetNextCell(ids));
        QCOMPARE(ids->GetNumberOfIds(), vtkIdType{4});
        double p[3];
        pieces->GetPoint(ids->GetId(0), p); // local mm: world less the origin
        QCOMPARE(p[0], 9.0);
        QCOMPARE(p[1], 20.0);
        // Without a break, one line through every point (a recorded flight, say).
        auto whole = pathPolyline(path, grid);
        QCOMPARE(whole->GetNumberOfLines(), vtkIdType{1});
        QCOMPARE(whole->GetNumberOfPoints(), vtkIdType{10});
    }

    void overviewFramesTheLumen() {
        // The overview's camera is centred on the lumen's surface: the tube's axis lies at local
        // x = y = 19.5 mm (voxel centres 0..39), its lumen from z = 3 to 76. Framing every actor
        // once took in the eye marker at the grid's corner too (centre about 14.8, 14.8).
        REQUIRE_GL();
        Shown shown;
        QVERIFY(showTube(shown));
        auto& [backend, app, w] = shown;
        double fp[3];
        w.overview()->renderer()->GetActiveCamera()->GetFocalPoint(fp);
        QVERIFY2(std::abs(fp[0] - 19.5) < 1.0 && std::abs(fp[1] - 19.5) < 1.0 && std::abs(fp[2] - 39.5) < 2.0,
                 qPrintable(QString("focal point %1 %2 %3").arg(fp[0]).arg(fp[1]).arg(fp[2])));
        // The view pyramid in proportion: a tenth of the lumen's diagonal (about 20 x 20 x 74 mm),
        // not the 25 mm that dwarfed small lumens.
        QVERIFY2(w.overview()->markerSizeMm() > 6.0 && w.overview()->markerSizeMm() < 10.0,
                 qPrintable(QString::number(w.overview()->markerSizeMm())));
    }
};

int main(int argc, char** argv) {
    QTemporaryDir home;
    test::prepareEnvironment(home);
    QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
    QApplication app(argc, argv);
    initApplication();
    TestGuiWindow t;
    return QTest::qExec(&t, argc, argv);
}

#include "test_gui_window.moc"
