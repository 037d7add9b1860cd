#include "test_backend.hpp"

#include "study.hpp"

#include "vcnav/engine/distance_transform.hpp"
#include "vcnav/engine/errors.hpp"

#include <QCoreApplication>
#include <QElapsedTimer>
#include <QOffscreenSurface>
#include <QOpenGLContext>
#include <QSurfaceFormat>
#include <QThread>

#include <algorithm>
#include <chrono>
#include <thread>

namespace vcnav::gui::test {

Volume tubeVolume(double neckRadius) {
    Volume v(Grid::uniform({40, 40, 80}, glm::dvec3(1.0), glm::dvec3(-20.0, -20.0, 0.0)), 40);
    for (int k = 0; k < 80; ++k)
        for (int j = 0; j < 40; ++j)
            for (int i = 0; i < 40; ++i) {
                const double x = i - 19.5, y = j - 19.5;
                const double r = std::sqrt(x * x + y * y);
                // A small bump on the wall at k = 50, so that images change along the flight.
                double radius = 10.0 - ((k > 45 && k < 55 && x > 0) ? 3.0 : 0.0);
                if (neckRadius > 0.0 && k > 36 && k < 44) radius = neckRadius;
                if (r < radius && k > 2 && k < 77) v.at(i, j, k) = -1000;
            }
    return v;
}

TestBackend::TestBackend() : real_(engineBackend()) {}

io::LoadedVolume TestBackend::load(const std::filesystem::path& path, const io::LoadOptions& options) {
    io::LoadedVolume l = real_->load(path, options);
    if (fakeSeries) {
        l.series = fakeSeries;
        if (options.seriesUid) l.series->uid = *options.seriesUid;
        l.otherSeries = fakeOtherSeries;
    }
    return l;
}

PreprocessResult TestBackend::preprocess(const Volume& ct, const PreprocessOptions& options, Progress* progress) {
    ++preprocessCalls;
    if (blockPreprocessUntilCancelled) {
        QElapsedTimer t;
        t.start();
        for (int i = 0; !isCancelled(progress); ++i) {
            reportProgress(progress, "segmentation", (i % 100) / 100.0);
            std::this_thread::sleep_for(std::chrono::milliseconds(10));
            if (t.elapsed() > 20000) throw InputError("test preprocessing was never cancelled");
        }
        throw Cancelled();
    }
    PreprocessResult r;
    r.lumen = Mask(ct.grid(), 0);
    Mask wall(ct.grid(), 0);
    for (std::size_t i = 0; i < ct.size(); ++i) {
        r.lumen.values()[i] = ct.values()[i] < -500 ? 1 : 0;
        wall.values()[i] = r.lumen.values()[i] ? 0 : 1;
    }
    reportProgress(progress, "distance field", 0.5);
    r.renderVolume = ct;
    r.empty = computeEmptyMask(ct, options.tf);
    r.renderDistance = renderDistanceFor(ct, options.tf, progress);
    r.navDistance = distanceTransform(wall, progress);
    // The tube's axis, 4 mm from each end of the air.
    for (int k = 8; k <= 72; k += 2)
        r.centerline.frames.push_back(
            {0.0, CameraPose{ct.grid().indexToWorld({19.5, 19.5, k}), {0, 0, 1}, {0, -1, 0}}});
    r.lumenComponents = std::find(r.lumen.values().begin(), r.lumen.values().end(), 1) != r.lumen.values().end() ? 1 : 0;
    return r;
}

FloatField TestBackend::renderDistanceFor(const Volume& v, const TransferFunction& tf, Progress* p) {
    return real_->renderDistanceFor(v, tf, p);
}

namespace {
class SlowRenderer final : public ViewRenderer {
public:
    SlowRenderer(std::unique_ptr<ViewRenderer> r, const std::atomic<int>& delay) : r_(std::move(r)), delay_(delay) {}
    void render(const ViewParams& v, const RenderSettings& s, Frame& out, const std::atomic<bool>* c) noexcept override {
        const int ms = delay_.load();
        if (ms > 0) std::this_thread::sleep_for(std::chrono::milliseconds(ms));
        r_->render(v, s, out, c);
    }
    void resetHistory() noexcept override { r_->resetHistory(); }

private:
    std::unique_ptr<ViewRenderer> r_;
    const std::atomic<int>& delay_;
};
} // namespace

std::unique_ptr<ViewRenderer> TestBackend::makeRenderer(const Volume& volume, const FloatField& d,
                                                        const TransferFunction& tf) {
    if (const int ms = makeRendererDelayMs.load(); ms > 0) QThread::msleep(static_cast<unsigned long>(ms));
    ++renderersMade;
    return std::make_unique<SlowRenderer>(real_->makeRenderer(volume, d, tf), renderDelayMs);
}

bool waitFor(const std::function<bool()>& pred, int timeoutMs) {
    QElapsedTimer t;
    t.start();
    while (!pred() && t.elapsed() < timeoutMs) {
        QCoreApplication::processEvents(QEventLoop::AllEvents, 20);
        QThread::msleep(2);
    }
    return pred();
}

void prepareEnvironment(QTemporaryDir& home) {
    const QByteArray h = home.path().toUtf8();
    qputenv("XDG_CONFIG_HOME", h + "/config");
    qputenv("XDG_CACHE_HOME", h + "/cache");
    qputenv("XDG_DATA_HOME", h + "/data");
    qputenv("XDG_RUNTIME_DIR", h);
    if (qEnvironmentVariableIsEmpty("DISPLAY") && qEnvironmentVariableIsEmpty("WAYLAND_DISPLAY"))
        qputenv("QT_QPA_PLATFORM", "offscreen");
}

bool openGlAvailable(QString* why) {
    if (QCoreApplication::instance()->property("platformName").toString() == "offscreen" ||
        qgetenv("QT_QPA_PLATFORM") == "offscreen") {
        *why = QStringLiteral("no display (offscreen platform): VTK's views need an OpenGL window");
        return false;
    }
    QOpenGLContext ctx;
    ctx.setFormat(QSurfaceFormat::defaultFormat());
    if (!ctx.create()) {
        *why = QStringLiteral("cannot create an OpenGL context");
        return false;
    }
    const QSurfaceFormat f = ctx.format();
    if (f.majorVersion() * 10 + f.minorVersion() < 32) {
        *why = QStringLiteral("OpenGL %1.%2 is below the 3.2 VTK needs").arg(f.majorVersion()).arg(f.minorVersion());
        return false;
    }
    return true;
}

} // namespace vcnav::gui::test
