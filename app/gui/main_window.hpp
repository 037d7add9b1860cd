#pragma once
// The main window: a thin view of AppController. Endoluminal view in the centre; docks for the
// MPR slices, the 3-D overview, the playback timeline and the help panel (their layout is a
// setting). Every action has a shortcut; the help panel lists them from the actions
// themselves.
#include "app_controller.hpp"

#include <QMainWindow>
#include <QPointer>
#include <QTimer>

#include <array>

class QAction;
class QActionGroup;
class QDockWidget;
class QLabel;
class QMenu;
class QProgressBar;
class QPushButton;
class QSlider;
class QTextBrowser;
class QToolButton;

namespace vcnav::gui {

class EndoView;
class MprView;
class OverviewView;

class MainWindow final : public QMainWindow {
    Q_OBJECT
public:
    explicit MainWindow(AppController& app, QWidget* parent = nullptr);
    ~MainWindow() override;

    [[nodiscard]] EndoView* endoView() const { return endo_; }
    [[nodiscard]] MprView* mprView(int i) const { return mpr_[static_cast<std::size_t>(i)]; }
    [[nodiscard]] OverviewView* overview() const { return overview_; }
    [[nodiscard]] QAction* action(const QString& objectName) const;
    [[nodiscard]] QString statusText() const; // the status bar's labels joined (tests)
    // Fixes the endoluminal view's size (scripted runs: --size).
    void setEndoViewSize(QSize size);
    // --endo-only: hides the slice and overview docks for this run (the View menu shows them
    // again); the layout saved on closing is then the one the run started with, unless a dock
    // is shown again.
    void hideSideViewsForThisRun();
    // Which of the two docks are shown: "slices and overview", "slices", "overview" or "".
    [[nodiscard]] QString sideViewsShown() const;
    [[nodiscard]] QByteArray layoutToSave() const; // what saveSettings stores as the window state
    void saveSettings();

    // The actions' slots, public for tests and the script.
    void openVolumeDialog();
    void openFolderDialog();
    void saveViewScreenshotDialog(bool chooseSize);
    void saveWindowScreenshotDialog();
    void saveRecordingDialog();
    void openPathDialog();
    void openPathFile(const QString& file);

    // What View > Study information shows: the study, its grid, what preprocessing found and
    // every note of loading and preprocessing (the patient's position, components left out,
    // narrow parts); "" without a study.
    [[nodiscard]] QString studyInfoText() const;
    // A message in the status bar for ms milliseconds (0: until the next), cut with an ellipsis
    // where the permanent fields begin (QStatusBar clips it mid-letter); the whole text is the
    // status bar's tooltip while it shows.
    void showStatus(const QString& text, int ms);
    // The message shown when the autopilot stops: what to do next first (N continues in the
    // next segment), then the camera's reason, which is long (positions in mm, the clearance).
    [[nodiscard]] static QString autopilotStopText(const std::string& why, bool canContinue);

protected:
    bool eventFilter(QObject* watched, QEvent* event) override;
    void closeEvent(QCloseEvent* e) override;
    void dragEnterEvent(QDragEnterEvent* e) override;
    void dropEvent(QDropEvent* e) override;

private:
    void buildActions();
    void buildDocks();
    void buildStatusBar();
    void fitStatus();
    void refreshRecent();
    void refreshStatus();
    void refreshPlayback();
    void onStudyChanged();
    void onPose();
    void onSeriesChoice(const io::SeriesInfo& loaded, const std::vector<io::SeriesInfo>& others);
    QString helpHtml() const;
    QAction* addAction(QMenu* menu, const QString& name, const QString& text, const QKeySequence& key,
                       std::function<void()> slot);

    AppController& app_;
    EndoView* endo_ = nullptr;
    std::array<MprView*, 3> mpr_{};
    OverviewView* overview_ = nullptr;
    QDockWidget *slicesDock_ = nullptr, *overviewDock_ = nullptr, *playDock_ = nullptr, *helpDock_ = nullptr;
    // The layout before hideSideViewsForThisRun, saved instead of the current one until a dock
    // is shown again (empty: save the current one).
    QByteArray startLayout_;
    QTextBrowser* help_ = nullptr;
    QMenu* recentMenu_ = nullptr;
    QActionGroup *modeGroup_ = nullptr, *tfGroup_ = nullptr, *scaleGroup_ = nullptr;
    QLabel *fpsLabel_ = nullptr, *modeLabel_ = nullptr, *clearLabel_ = nullptr, *flightLabel_ = nullptr;
    QProgressBar* progress_ = nullptr;
    QString statusFull_, statusShown_; // the message showStatus was given, and what of it fits
    QTimer statusTimer_;
    QPushButton* cancel_ = nullptr;
    QSlider* timeline_ = nullptr;
    QLabel* timeLabel_ = nullptr;
    QToolButton* playButton_ = nullptr;
    QAction* recordAction_ = nullptr;
    QString lastDir_;
    bool sliderDragging_ = false;
};

} // namespace vcnav::gui
