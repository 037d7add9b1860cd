#pragma once
// Test doubles for the GUI tests: the real io, renderer and camera, with a small procedural
// study (a straight air-filled tube) instead of the phantom module, a simple preprocessing
// that can be told to wait for cancellation, and a renderer that can be slowed down.
#include "app_controller.hpp"
#include "backend.hpp"

#include <QTemporaryDir>
#include <QThread>
#include <atomic>
#include <memory>
#include <optional>
#include <vector>

namespace vcnav::gui::test {

// A tube of air (radius 10 mm) along z in soft tissue, 1 mm voxels, 40 x 40 x 80.
// neckRadius > 0: the lumen narrows to that radius for z in (36, 44) mm, a part too narrow for
// the camera's clearance (a collapsed segment) when below about 2 mm.
[[nodiscard]] Volume tubeVolume(double neckRadius = 0.0);

class TestBackend final : public Backend {
public:
    TestBackend();
    std::atomic<bool> blockPreprocessUntilCancelled{false};
    std::atomic<int> renderDelayMs{0};
    std::atomic<int> makeRendererDelayMs{0}; // makeRenderer sleeps this long first
    std::atomic<int> renderersMade{0};
    std::atomic<int> preprocessCalls{0};
    // When set, every load() reports this series (its UID the one asked for, if any) and these
    // others beside it: a folder of several series, whatever the file.
    std::optional<io::SeriesInfo> fakeSeries;
    std::vector<io::SeriesInfo> fakeOtherSeries;

    io::LoadedVolume load(const std::filesystem::path& path, const io::LoadOptions& options) override;
    Volume builtInPhantom() override { return tubeVolume(); }
    PreprocessResult preprocess(const Volume& ct, const PreprocessOptions& options, Progress* progress) override;
    FloatField renderDistanceFor(const Volume& v, const TransferFunction& tf, Progress* p) override;
    std::unique_ptr<ViewRenderer> makeRenderer(const Volume& volume, const FloatField& renderDistance,
                                               const TransferFunction& tf) override;
    std::unique_ptr<FlightCamera> makeCamera(const Study& study) override { return real_->makeCamera(study); }
    // readPath and writePath sleep this long first (a path file of an hour's flight); readPath
    // also waits while holdPathReads is set.
    std::atomic<int> pathFileDelayMs{0};
    std::atomic<bool> holdPathReads{false};
    Path readPath(const std::filesystem::path& file) override {
        QThread::msleep(static_cast<unsigned long>(pathFileDelayMs.load()));
        while (holdPathReads.load()) QThread::msleep(2);
        return real_->readPath(file);
    }
    void writePath(const std::filesystem::path& file, const Path& path) override {
        QThread::msleep(static_cast<unsigned long>(pathFileDelayMs.load()));
        real_->writePath(file, path);
    }
    TransferFunction parseTransferFunction(const std::string& json) override {
        return real_->parseTransferFunction(json);
    }
    void writePng(const std::filesystem::path& f, const std::vector<std::uint8_t>& rgba, int w, int h) override {
        real_->writePng(f, rgba, w, h);
    }

private:
    std::unique_ptr<Backend> real_;
};

// Spins the event loop until pred() or timeoutMs; returns pred().
bool waitFor(const std::function<bool()>& pred, int timeoutMs = 20000);

// Sets XDG folders to a temporary folder (settings, cache, recovery files of the tests never
// touch the user's) and picks the offscreen platform when there is no display. Call before
// QApplication.
void prepareEnvironment(QTemporaryDir& home);

// True when an OpenGL context for VTK's views can be created; else *why says why.
bool openGlAvailable(QString* why);

} // namespace vcnav::gui::test
