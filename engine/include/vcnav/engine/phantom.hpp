#pragma once
// Procedural test volumes (issue 2): deterministic for a seed, each with its true lumen mask and
// a flight path along the lumen, so tests and benchmarks need no data files.
//
// Determinism: every random number comes from std::mt19937_64 (whose output the standard fixes)
// through distributions implemented in phantom.cpp (uniform from the top 53 bits, Box-Muller
// normals), with one generator per slice seeded from (seed, slice). The voxels are therefore the
// same for every thread count. The exact geometry of each phantom is documented in phantom.cpp.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/volume.hpp"

#include <cstdint>
#include <string>
#include <vector>

namespace vcnav {

// One object placed in a phantom (a polyp, a rubber block, a floating sphere), for tests that
// need to know where things are (e.g. which frames see an object enter the view).
struct PhantomObject {
    std::string kind;       // "polyp", "sphere", "block"
    glm::dvec3 center{0.0}; // world mm
    double radius = 0.0;    // bounding radius (mm): the object lies inside this sphere
    bool floating = false;  // true when the object touches nothing (floating-objects phantom)
};

struct Phantom {
    Volume volume; // HU
    Mask lumen;    // the true lumen (1 = air inside the pipe/colon; colon: air or tagged fluid)
    Path path;     // a flight along the lumen, eye always >= 2 voxel widths from the wall
    std::vector<PhantomObject> objects;
    std::string description; // one paragraph: the geometry, for the CLI and the logs
    std::string patientPosition = "HFS"; // as DICOM's Patient Position: where gravity pulls (tagged fluid)
};

// The paper's phantom (sec. 6): a plastic pipe of 20 mm radius in a 512x512x107 cubic volume,
// small rounded objects (simulated polyps) attached to its inner wall.
[[nodiscard]] Phantom makePipePhantom(std::uint64_t seed = 1);

struct PipePhantomOptions {
    std::uint64_t seed = 1;
    bool noise = true;  // CT noise (Gaussian, sigma 12 HU)
    double scale = 1.0; // spacing 0.5/scale mm (same extent): < 1 is a smaller volume for tests
};
[[nodiscard]] Phantom makePipePhantom(const PipePhantomOptions& options);

struct ColonPhantomOptions {
    std::uint64_t seed = 1;
    bool anisotropic = false; // 0.7 x 0.7 x 1.0 mm instead of cubic
    bool taggedFluid = false; // pools of tagged fluid (+550 HU) at the bottom of the lumen
    bool prone = false;       // the patient lies prone (HFP): the pools lie anterior, gravity -y
    bool noise = true;        // CT noise
    double scale = 1.0;       // < 1 gives a smaller, coarser volume for fast tests (0.3 .. 2)
};
// A curved colon-like tube (a few hundred mm) with haustral folds, polyps, varying radius, a body
// of soft tissue and fat around it, air outside the body, partial-volume blur and CT noise.
[[nodiscard]] Phantom makeColonPhantom(const ColonPhantomOptions& options = {});

// Objects floating in a straight lumen and a path that steps back past them while looking
// forward, so that objects enter the view from the side and from behind (paper sec. 6; issue 5).
[[nodiscard]] Phantom makeFloatingObjectsPhantom(std::uint64_t seed = 1);

} // namespace vcnav
