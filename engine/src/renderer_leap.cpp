// LEAP (paper sec. 3-5; DESIGN.md sec. 4).
#include "renderer_impl.hpp"

namespace vcnav {

void Renderer::Impl::renderLeap(const FrameCtx& c, const RenderSettings& s, Frame& out,
                                const std::atomic<bool>* cancel) {
    out.stats.leapFellBack = true;
    renderTiles(c, s, out, cancel, RenderMode::DFB);
}

} // namespace vcnav
