#pragma once
// vcnav [VOLUME] [--series UID] [--position P] [--play PATH.json] [--autopilot antegrade|retrograde]
//       [--frames N] [--screenshot OUT.png] [--window-screenshot OUT.png] [--size WxH]
//       [--endo-only] [--overwrite] [--quit] [--no-cache]
// Enough to run the application unattended (tests, demos) and check what it shows.
#include "flight.hpp"

#include <QSize>
#include <QString>
#include <QStringList>

#include <optional>
#include <string>

namespace vcnav::gui {

struct CommandLine {
    QString volume; // "" = the built-in phantom
    std::optional<std::string> seriesUid;
    std::string position; // --position: how the patient lay ("" = the volume's own, else supine)
    QString playPath;
    Autopilot autopilot = Autopilot::Off;
    int frames = 0; // 0: not scripted (or: until the flight ends when --quit)
    QString screenshot, windowScreenshot;
    QSize viewSize;  // --size: the endoluminal view's size in the script
    bool overwrite = false;
    bool quit = false;
    bool noCache = false;
    // --endo-only: the slice and overview docks hidden. Where OpenGL is drawn in software (no
    // GPU, or Xvfb) those views and Qt's OpenGL composition of the window take CPU time from
    // the ray caster; README ("Two commands", the demo; "The application: vcnav") has the
    // measured frame rates with and without them. The layout saved on closing stays the one the
    // run started with unless a dock is shown again.
    bool endoOnly = false;
    [[nodiscard]] bool scripted() const {
        return frames > 0 || quit || !screenshot.isEmpty() || !windowScreenshot.isEmpty();
    }
};

// Throws vcnav::InputError with a one-line message on a bad command line; sets *help when
// --help/-h was given (usage() is the text to print).
[[nodiscard]] CommandLine parseCommandLine(const QStringList& arguments, bool* help = nullptr);
[[nodiscard]] QString usage();

} // namespace vcnav::gui
