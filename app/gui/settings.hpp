#pragma once
// Settings that persist between sessions (QSettings, organisation "vcnav", application
// "vcnav"): field of view, render mode, transfer-function preset, speed, render scale, window
// layout and recent files.
#include "vcnav/engine/renderer.hpp"

#include <QByteArray>
#include <QString>
#include <QStringList>

#include <optional>

class QSettings;

namespace vcnav::gui {

// "prc", "dfb", "leap", "oracle" (the CLI's names, DESIGN.md sec. 6).
[[nodiscard]] const char* modeName(RenderMode m);
[[nodiscard]] std::optional<RenderMode> modeFromName(const QString& name);

struct AppSettings {
    double fovDeg = 90.0;
    RenderMode mode = RenderMode::LEAP;
    QString tfPreset = QStringLiteral("colon-wall");
    double speedMmPerS = 20.0;
    double renderScale = 1.0; // endoluminal image size relative to the view (0.25 .. 1)
    int threads = 0;          // 0: all cores
    QByteArray geometry, windowState;
    QStringList recentFiles;
    static constexpr int kMaxRecent = 8;

    // The one settings file (INI), both read and written through it: the path Qt gives a native
    // QSettings of this organisation and application on Linux, named so that it can be checked
    // before QSettings opens it (main.cpp).
    static QString file();
    static AppSettings load(QSettings& s);
    void save(QSettings& s) const;
    void addRecent(const QString& path);
};

} // namespace vcnav::gui
