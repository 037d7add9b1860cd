#pragma once
// Procedural test volumes (issue 2): deterministic for a seed, each with its true lumen mask and
// a flight path along the lumen, so tests and benchmarks need no data files.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/volume.hpp"

#include <cstdint>

namespace vcnav {

struct Phantom {
    Volume volume; // HU
    Mask lumen;    // the true lumen (1 = air inside the pipe/colon)
    Path path;     // a flight along the lumen, eye always >= 2 voxel widths from the wall
};

// The paper's phantom (sec. 6): a plastic pipe of 20 mm radius in a 512x512x107 cubic volume,
// small rounded objects (simulated polyps) attached to its inner wall.
[[nodiscard]] Phantom makePipePhantom(std::uint64_t seed = 1);

struct ColonPhantomOptions {
    std::uint64_t seed = 1;
    bool anisotropic = false; // 0.7 x 0.7 x 1.0 mm instead of cubic
    bool taggedFluid = false; // pools of tagged fluid (+400 HU) at the bottom of the lumen
    bool noise = true;        // CT noise
    double scale = 1.0;       // < 1 gives a smaller, coarser volume for fast tests
};
// A curved colon-like tube (a few hundred mm) with haustral folds, polyps, varying radius, a body
// of soft tissue and fat around it, air outside the body, partial-volume blur and CT noise.
[[nodiscard]] Phantom makeColonPhantom(const ColonPhantomOptions& options = {});

// Objects floating in a straight lumen and a path that steps back past them while looking
// forward, so that objects enter the view from the side and from behind (paper sec. 6; issue 5).
[[nodiscard]] Phantom makeFloatingObjectsPhantom(std::uint64_t seed = 1);

} // namespace vcnav
