// vcnav: the desktop application (issue 7). Thin: parse the command line, build the window on
// top of AppController, run the script when one is given.
#include "app_controller.hpp"
#include "command_line.hpp"
#include "gl_environment.hpp"
#include "main_window.hpp"
#include "script.hpp"

#include "vcnav/engine/errors.hpp"
#include "vcnav/io/atomic_file.hpp"

#include <QApplication>
#include <QSettings>

#include <filesystem>
#include <QSurfaceFormat>
#include <QVTKOpenGLNativeWidget.h>

#include <cstdio>
#include <string>

int main(int argc, char** argv) {
    using namespace vcnav::gui;
    // Before any thread (Qt's, VTK's, the loader's): a Ctrl+C in the terminal, a SIGTERM or a
    // closed terminal removes the screenshots and path files still being written under their
    // temporary names before vcnav ends (io/atomic_file.hpp). The study cache's own temporaries
    // are QSaveFile's; StudyCache removes those it finds abandoned.
    vcnav::io::removeTemporariesOnSignals();
    // The command line first: --help and a bad option need no display.
    QStringList args;
    for (int i = 0; i < argc; ++i) args << QString::fromLocal8Bit(argv[i]);
    CommandLine cl;
    try {
        bool help = false;
        cl = parseCommandLine(args, &help);
        if (help) {
            std::fputs(qPrintable(usage()), stdout);
            return 0;
        }
    } catch (const vcnav::InputError& e) {
        std::fprintf(stderr, "vcnav: %s\n", e.what());
        return 2;
    }

    // Before any OpenGL context: Mesa's shader cache on a full disk crashes the driver.
    if (const std::string note = turnOffMesaShaderCacheIfDiskLow(); !note.empty())
        std::fprintf(stderr, "vcnav: note: %s\n", note.c_str());
    // Before QApplication: VTK's OpenGL2 views need a core-profile context of their own format.
    QSurfaceFormat::setDefaultFormat(QVTKOpenGLNativeWidget::defaultFormat());
    QApplication qapp(argc, argv);
    initApplication();
    try {
        auto backend = engineBackend();
        // QSettings opens its file in its constructor: a FIFO (or a device) there would block the
        // start for good (found by a GUI bad-input audit), so anything but a regular file is an
        // error. The file checked is the file read and written (AppSettings::file; a default
        // QSettings would also read organisation-wide and /etc/xdg fallbacks, unchecked).
        const QString conf = AppSettings::file();
        std::error_code ec;
        const auto st = std::filesystem::status(conf.toStdString(), ec);
        if (!ec && std::filesystem::exists(st) && !std::filesystem::is_regular_file(st))
            throw vcnav::InputError("the settings file " + conf.toStdString() + " is not a regular file; remove it");
        QSettings qs(conf, QSettings::IniFormat);
        AppController app(*backend, AppSettings::load(qs));
        MainWindow window(app);
        window.show();
        ScriptRunner script(cl, app, window);
        // A scripted run leaves the reader's settings alone (its window size is the script's).
        QObject::connect(&script, &ScriptRunner::done, &qapp, [](int code) { QApplication::exit(code); });
        script.start();
        return QApplication::exec();
    } catch (const vcnav::InputError& e) {
        std::fprintf(stderr, "vcnav: %s\n", e.what());
        return 2;
    } catch (const std::exception& e) {
        std::fprintf(stderr, "vcnav: internal error: %s\n", e.what());
        return 1;
    }
}
