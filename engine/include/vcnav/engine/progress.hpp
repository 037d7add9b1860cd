#pragma once
// Progress and cancellation for long operations (preprocessing stages, offscreen renders).
// The caller owns the Progress object and passes it down by pointer; nullptr means "no one is
// listening and nobody cancels". Implementations must be thread-safe: report() and cancelled()
// may be called from OpenMP worker threads.
#include <string_view>

namespace vcnav {

class Progress {
public:
    virtual ~Progress() = default;
    // stage: short name ("segmentation", "distance field"); fraction in [0, 1].
    virtual void report(std::string_view stage, double fraction) = 0;
    [[nodiscard]] virtual bool cancelled() const = 0;
};

// Helpers that accept a null Progress.
inline void reportProgress(Progress* p, std::string_view stage, double fraction) {
    if (p) p->report(stage, fraction);
}
[[nodiscard]] inline bool isCancelled(const Progress* p) { return p && p->cancelled(); }

} // namespace vcnav
