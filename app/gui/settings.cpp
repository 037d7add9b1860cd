#include "settings.hpp"

#include <QCoreApplication>
#include <QFileInfo>
#include <QStandardPaths>
#include <QSettings>

#include <algorithm>
#include <cmath>

namespace vcnav::gui {

const char* modeName(RenderMode m) {
    switch (m) {
    case RenderMode::PRC: return "prc";
    case RenderMode::DFB: return "dfb";
    case RenderMode::LEAP: return "leap";
    case RenderMode::ORACLE: return "oracle";
    }
    return "leap";
}

std::optional<RenderMode> modeFromName(const QString& name) {
    for (RenderMode m : {RenderMode::PRC, RenderMode::DFB, RenderMode::LEAP, RenderMode::ORACLE})
        if (name.compare(QLatin1String(modeName(m)), Qt::CaseInsensitive) == 0) return m;
    return std::nullopt;
}

QString AppSettings::file() {
    return QStandardPaths::writableLocation(QStandardPaths::GenericConfigLocation) + QLatin1Char('/') +
           QCoreApplication::organizationName() + QLatin1Char('/') + QCoreApplication::applicationName() +
           QStringLiteral(".conf");
}

AppSettings AppSettings::load(QSettings& s) {
    AppSettings a;
    // Out-of-range or garbled values fall back to the defaults (a settings file is user data).
    const double fov = s.value("view/fovDeg", a.fovDeg).toDouble();
    if (std::isfinite(fov) && fov >= 20.0 && fov <= 150.0) a.fovDeg = fov;
    if (auto m = modeFromName(s.value("view/renderMode", "leap").toString())) a.mode = *m;
    const QString tf = s.value("view/tfPreset", a.tfPreset).toString();
    if (!tf.isEmpty()) a.tfPreset = tf;
    const double speed = s.value("flight/speedMmPerS", a.speedMmPerS).toDouble();
    if (std::isfinite(speed) && speed >= 1.0 && speed <= 200.0) a.speedMmPerS = speed;
    const double scale = s.value("view/renderScale", a.renderScale).toDouble();
    if (std::isfinite(scale) && scale >= 0.25 && scale <= 1.0) a.renderScale = scale;
    a.threads = std::clamp(s.value("view/threads", 0).toInt(), 0, 1024);
    a.geometry = s.value("window/geometry").toByteArray();
    a.windowState = s.value("window/state").toByteArray();
    a.recentFiles = s.value("files/recent").toStringList();
    while (a.recentFiles.size() > kMaxRecent) a.recentFiles.removeLast();
    return a;
}

void AppSettings::save(QSettings& s) const {
    s.setValue("view/fovDeg", fovDeg);
    s.setValue("view/renderMode", QString::fromLatin1(modeName(mode)));
    s.setValue("view/tfPreset", tfPreset);
    s.setValue("flight/speedMmPerS", speedMmPerS);
    s.setValue("view/renderScale", renderScale);
    s.setValue("view/threads", threads);
    s.setValue("window/geometry", geometry);
    s.setValue("window/state", windowState);
    s.setValue("files/recent", recentFiles);
}

void AppSettings::addRecent(const QString& path) {
    const QString abs = QFileInfo(path).absoluteFilePath();
    recentFiles.removeAll(abs);
    recentFiles.prepend(abs);
    while (recentFiles.size() > kMaxRecent) recentFiles.removeLast();
}

} // namespace vcnav::gui
