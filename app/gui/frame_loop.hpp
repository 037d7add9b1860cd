#pragma once
// The endoluminal frame loop: one render thread with a latest-request slot (DESIGN.md sec. 7).
// The GUI thread posts the view it wants; the worker renders the newest request (older ones
// that it had no time for are dropped, never queued) and posts the image back as a queued
// signal. The event loop never waits for a frame.
//
// Ownership: the renderer and whatever it borrows (the study) are held by shared_ptr; the
// worker keeps its own references for the frame in flight, so replacing them from the GUI
// thread is safe at any time (the frame in flight is cancelled and its result dropped).
#include "backend.hpp"

#include <QImage>
#include <QObject>

#include <condition_variable>
#include <memory>
#include <mutex>
#include <optional>
#include <thread>

namespace vcnav::gui {

struct FrameResult {
    QImage image; // RGBA8888, the rendered size
    FrameStats stats;
    ViewParams view;
    RenderSettings settings;
    std::uint64_t serial = 0; // of the request it answers
};

class FrameLoop : public QObject {
    Q_OBJECT
public:
    explicit FrameLoop(QObject* parent = nullptr);
    ~FrameLoop() override; // stops and joins the render thread

    // nullptr: nothing to render. keepAlive holds what the renderer borrows.
    void setRenderer(std::shared_ptr<ViewRenderer> renderer, std::shared_ptr<const void> keepAlive);
    [[nodiscard]] bool hasRenderer() const;
    // Latest wins. Returns the serial of this request.
    std::uint64_t request(const ViewParams& view, const RenderSettings& settings);
    // True while a request is pending, rendering, or its frame is not delivered yet.
    [[nodiscard]] bool busy() const;
    [[nodiscard]] std::uint64_t lastSerial() const;

signals:
    void frameReady(const vcnav::gui::FrameResult& result);

private:
    void workerMain();

    struct Request {
        ViewParams view;
        RenderSettings settings;
        std::uint64_t serial = 0;
    };
    mutable std::mutex mutex_;
    std::condition_variable wake_;
    std::optional<Request> pending_;
    bool rendering_ = false;
    bool stop_ = false;
    std::uint64_t serial_ = 0;
    std::uint64_t answered_ = 0; // newest request whose frame was delivered (or dropped)
    std::uint64_t rendererGeneration_ = 0;
    std::shared_ptr<ViewRenderer> renderer_;
    std::shared_ptr<const void> keepAlive_;
    std::shared_ptr<std::atomic<bool>> cancelInFlight_;
    std::thread worker_;
};

} // namespace vcnav::gui

Q_DECLARE_METATYPE(vcnav::gui::FrameResult)
