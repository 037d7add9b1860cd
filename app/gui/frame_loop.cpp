#include "frame_loop.hpp"

namespace vcnav::gui {

FrameLoop::FrameLoop(QObject* parent) : QObject(parent) {
    qRegisterMetaType<FrameResult>();
    worker_ = std::thread([this] { workerMain(); });
}

FrameLoop::~FrameLoop() {
    {
        std::lock_guard lock(mutex_);
        stop_ = true;
        if (cancelInFlight_) cancelInFlight_->store(true);
    }
    wake_.notify_all();
    worker_.join();
}

void FrameLoop::setRenderer(std::shared_ptr<ViewRenderer> renderer, std::shared_ptr<const void> keepAlive) {
    std::lock_guard lock(mutex_);
    if (cancelInFlight_) cancelInFlight_->store(true);
    renderer_ = std::move(renderer);
    keepAlive_ = std::move(keepAlive);
    ++rendererGeneration_;
    pending_.reset();
    answered_ = serial_; // nothing asked of the old renderer will be answered
}

bool FrameLoop::hasRenderer() const {
    std::lock_guard lock(mutex_);
    return renderer_ != nullptr;
}

std::uint64_t FrameLoop::request(const ViewParams& view, const RenderSettings& settings) {
    std::uint64_t serial = 0;
    {
        std::lock_guard lock(mutex_);
        serial = ++serial_;
        pending_ = Request{view, settings, serial};
    }
    wake_.notify_one();
    return serial;
}

bool FrameLoop::busy() const {
    std::lock_guard lock(mutex_);
    return answered_ < serial_;
}

std::uint64_t FrameLoop::lastSerial() const {
    std::lock_guard lock(mutex_);
    return serial_;
}

void FrameLoop::workerMain() {
    Frame frame; // buffers reused between frames
    for (;;) {
        Request req;
        std::shared_ptr<ViewRenderer> renderer;
        std::shared_ptr<const void> keepAlive;
        std::shared_ptr<std::atomic<bool>> cancel;
        std::uint64_t generation = 0;
        {
            std::unique_lock lock(mutex_);
            wake_.wait(lock, [&] { return stop_ || (pending_ && renderer_); });
            if (stop_) return;
            req = *pending_;
            pending_.reset();
            renderer = renderer_;
            keepAlive = keepAlive_;
            generation = rendererGeneration_;
            cancel = cancelInFlight_ = std::make_shared<std::atomic<bool>>(false);
            rendering_ = true;
        }
        renderer->render(req.view, req.settings, frame, cancel.get());
        FrameResult result;
        const bool usable = !frame.stats.cancelled && frame.width > 0 && frame.height > 0 &&
                            frame.rgba.size() >= static_cast<std::size_t>(frame.width) * frame.height * 4;
        if (usable) {
            result.image = QImage(frame.rgba.data(), frame.width, frame.height, frame.width * 4,
                                  QImage::Format_RGBA8888)
                               .copy();
            result.stats = frame.stats;
            result.view = req.view;
            result.settings = req.settings;
            result.serial = req.serial;
        }
        {
            std::lock_guard lock(mutex_);
            rendering_ = false;
            if (generation != rendererGeneration_ || stop_) continue; // renderer replaced: drop it
        }
        // Queued into the GUI thread (dropped by Qt if this object is gone by then). The
        // request counts as answered only there, once the frame is delivered, so that busy()
        // stays true while a finished frame waits in the event queue.
        QMetaObject::invokeMethod(
            this,
            [this, usable, generation, serial = req.serial, result = std::move(result)] {
                {
                    std::lock_guard lock(mutex_);
                    if (generation != rendererGeneration_) return;
                    answered_ = std::max(answered_, serial);
                }
                if (usable) emit frameReady(result);
            },
            Qt::QueuedConnection);
    }
}

} // namespace vcnav::gui
