#pragma once
// The scripted run of the command line (--play, --autopilot, --frames, --screenshot, --quit):
// opens the study, starts the flight, counts displayed frames, saves the screenshots and
// quits with 0, or with 2 and one line on stderr on an error. Without --quit, errors are
// shown in message boxes and the window stays open.
#include "command_line.hpp"

#include <QElapsedTimer>
#include <QObject>

namespace vcnav::gui {

class AppController;
class MainWindow;

class ScriptRunner : public QObject {
    Q_OBJECT
public:
    ScriptRunner(const CommandLine& cl, AppController& app, MainWindow& window, QObject* parent = nullptr);
    void start();

signals:
    void done(int exitCode);

private:
    void onStudy();
    void onFrame();
    void checkFlightEnded(); // finishes the run once no flight goes on (after the events queued)
    void finish();
    void fail(const QString& message);
    void maybeQuit();

    CommandLine cl_;
    AppController& app_;
    MainWindow& window_;
    bool flying_ = false, waitingForPath_ = false, finishing_ = false, failed_ = false;
    int pendingShots_ = 0;
    QElapsedTimer clock_;
    double renderMsSum_ = 0.0;
    int rendered_ = 0;
};

} // namespace vcnav::gui
