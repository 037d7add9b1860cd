#pragma once
// The CPU ray caster (DESIGN.md sec. 3, 4, 7): PRC, DFB, LEAP and ORACLE share one code path.
// One Renderer per view stream: LEAP keeps the previous frame's cell buffer between calls.
// The render loop never throws; configuration errors are reported when a Scene is built.
#include "vcnav/engine/path.hpp"
#include "vcnav/engine/progress.hpp"
#include "vcnav/engine/transfer_function.hpp"
#include "vcnav/engine/volume.hpp"

#include <atomic>
#include <cstdint>
#include <memory>
#include <string>
#include <vector>

namespace vcnav {

enum class RenderMode { PRC, DFB, LEAP, ORACLE };
[[nodiscard]] const char* toString(RenderMode mode);
// "prc", "dfb", "leap", "oracle" (throws InputError otherwise).
[[nodiscard]] RenderMode parseRenderMode(const std::string& name);

struct ViewParams {
    CameraPose pose;
    double fovDeg = 90.0; // vertical
    int width = 256;
    int height = 256;
};

// Options of the LEAP scheme; every approximation of the paper can be switched (issue 5).
struct LeapOptions {
    // Defaults: measured (tests/engine/test_renderer_leap.cpp, Leap.JerkyFlights...): the
    // paper's depth misses first hits on 25-degree swings, the conservative depth with a
    // one-pixel margin does not; the cost is about two samples per ray.
    bool paperDepth = false;        // l = d - r/2 (paper eq. 3); false: conservative l = |box - E| - step (>= d - r - step)
    // The conservative depth's margin: the larger of one step and this many times the cell's
    // largest gap (0: one step). One step stands for how much earlier a neighbouring ray meets
    // the surface; at a grazing angle an unrecorded neighbouring cell can be a whole voxel
    // nearer, which shows as first hits one step late (counted as wrong pixels only where the
    // colour moves by more than 1/255; never as missed first hits in any measured flight).
    // Off by default, measured (README "Renderer", docs/bench/experiments.md sec. 17): 1 makes
    // every flight of the stress campaign that had a first hit one step late identical to PRC,
    // for 0.8-11 samples per ray more (1 mm voxels to 3 mm slices at a 0.25 mm step) and LEAP
    // 2-3% slower on the colon phantom.
    double marginVoxels = 0.0;
    bool useEpsilon = true;         // eq. 2 with epsilon where d >= (r^2 + eps^2) / (2 eps)
    double epsilonVoxels = 1.0;     // epsilon in voxel widths
    // Artificial-hole order check (sec. 3.3); a cell it rejects has its footprint cast from the
    // volume entry (renderer_leap.cpp). Off by default, measured: with or without it no flight
    // missed a first hit (phantoms smooth and jerky, floating objects, the chest CT's flights
    // both ways with 0-20 degree turns, 256x256 and 512x512), and with it LEAP took 3-8% longer
    // on the phantoms (DFB/LEAP 1.10-1.12 -> 1.02-1.06 pipe, 1.04-1.05 -> 0.97 colon). The
    // paper's version (the rejected cell simply dropped) missed first hits on the chest CT's
    // jerky flights (README).
    bool holeCheck = false;
    bool newObjectDetection = true; // sec. 5
    // Beyond the paper: the periphery that new-object detection probes also holds every covered
    // pixel with a hole among its four neighbours, not only the first and last covered pixel of
    // each row and column (the paper's scans, which "may not find out all the pixels at the
    // actual periphery"). A hole is where no previous cell reaches: a surface that enters the
    // view there (over the image border, or from behind a silhouette) runs on under the covered
    // pixels next to it, whose starts come from farther cells (measured: a retrograde flight on
    // a 1 x 1 x 3 mm colon missed 2 first hits beside a hole at the image border; README).
    bool holeBorders = true;
    // Beyond the paper's wording, after its definition (the cell buffer holds "the object cell
    // firstly encountered by the ray", sec. 2): a ray that goes through visible cells without a
    // hit and out again before its first hit, or that samples visible cells and hits nothing,
    // records for the next frame the first visible cell it sampled instead of its first-hit
    // cell or none (Frame::cells keeps the first-hit cell).
    // Under a transfer function whose opacity is a narrow HU band a surface's visible shell can
    // be thinner than a step: rays step over it and hit something farther, and the farther
    // cell started the next frame's rays beyond the shell where they sample inside the band.
    // Applies only where the transfer function has such a closed band (opacity 0 again above
    // it within the volume's HU range); under a ramp (the presets) nothing changes
    // (renderer_impl.hpp, historyCells; measured: README "Renderer"). With it the new-object
    // detection's flood also goes on from a probe that sampled a visible cell nearer than its
    // start (such a shell shows only as a speckle of pixels; renderer_leap.cpp, step 4), so
    // false turns off both.
    bool recordPassages = true;
    bool square = true;             // 4*s2 square (true) or the 2*s2 circle (false)
    // Widen every footprint by this many pixels (0: the paper). Far away a cell is smaller than
    // a pixel and the previous frame's rays sample a silhouette sparsely: a surface edge that
    // no previous ray hit can slide under a pixel covered only by a farther cell. A margin of
    // one pixel lets the nearer neighbouring cell cover it (measured in tests and bench).
    double footprintMarginPx = 1.0;
    // Beyond the paper: each covered pixel gets the distance at which its own ray enters the
    // cell's box (ray-box, minus one step unless paperDepth), and pixels whose ray misses the
    // cell are not covered. Exact, so never beyond the cell, and much tighter than one depth for
    // the whole footprint where the wall is seen at a grazing angle.
    bool exactCellDepth = false;
    // Beyond the paper: the conservative depth of a cell is taken to the box of its *visible
    // part* instead of the whole cell. Each axis of the cell is split into
    // min(subCellsMax, floor(gap / step)) parts; a part whose trilinear HU range (that of its
    // corners: trilinear interpolation is multilinear) has no opacity is left out of the box
    // (detail::visibleParts). Exact: every sample of the cell with opacity > 0 lies in the box.
    // It can only matter where a voxel spans two steps or more (thick slices, coarse volumes);
    // on voxels under two steps it does nothing and costs nothing. Off by default, measured
    // (256x256, 1 thread, 40 frames, alternating runs; docs/bench/experiments.md sec. 9): 1.0
    // sample per ray fewer before the first hit on the abdomen CT (3 mm voxels), 0.2 on the
    // colon phantom, none on the chest CT's first 40 frames, and no time saved anywhere: the
    // parts cost as much as the samples they remove (the colon's reprojection 1.1-1.4 -> 2.2-2.9 ms).
    bool subCellDepth = false;
    int subCellsMax = 4;
    // Beyond the paper: the footprint is the exact bounding box of the bounding sphere's image
    // (an ellipse; the tangent planes through the eye give its extent in closed form), widened
    // by footprintMarginPx. It holds every pixel whose ray meets the sphere, at any angle and
    // field of view, and is 2.7 to 4 times smaller in area than the paper's 4*s2 square (near
    // the axis the ellipse's half-width is s2, not 2*s2). false: the paper's footprint (the
    // 2*s2 bound, widened where the paper's argument does not hold; square or circle by
    // `square`). `square` has no effect when this is on. Off by default: measured on the colon
    // phantom's flight (256x256, frames 0-79), it saves about one sample per ray but misses 35
    // first hits where the paper's footprint misses none (the over-coverage of the 4*s2 square
    // is what lets a nearer neighbouring cell cover a pixel whose own cell was not recorded).
    bool tightFootprint = false;
    // Beyond the paper: the start depths come from the previous frame's first-hit *points* (its
    // depth map) instead of its cells. Each 2x2 block of neighbouring previous pixels is a
    // patch of the surface; its corners' hit points are moved into the new view, and the pixels
    // of the bounding box of their images (widened by meshMarginPx whole pixels) get the eye's
    // distance to the corners' 3D bounding box, less one step and meshMarginVoxels voxel widths
    // (renderer_leap.cpp, reprojectHitMesh). The cells are still recorded; new-object detection,
    // holes and the coherence fallback are unchanged; footprintMarginPx is the cells' only.
    // Off by default (measured: README).
    bool hitMesh = false;
    double meshMarginVoxels = 1.0;
    int meshMarginPx = 3;
    // Coherence rule: a frame whose view turned by more than this angle (forward vectors), or
    // whose eye moved by more than this distance, since the previous frame is rendered by DFB
    // alone (leapFellBack), as are the first frame and the frame after resetHistory(). The
    // angle is measured (scripts/fallback-rule.sh, README; 256x256, 1 thread, idle machine,
    // commit b92e975): with the fallback off, LEAP is 1.00x-1.08x DFB's speed at turns of up to
    // 20 degrees between frames, much slower at 30 on the colon (0.74x) and at 45 on the pipe
    // (0.56x), and misses first hits from 45 degrees on (none up to 30). So frames that turned
    // by more than 20 degrees go to DFB: it is faster there, and exact. So does a frame with a
    // larger focal length in pixels than the previous one (a grown window or a narrower field of
    // view: a finer sampling than the cell buffer's; renderer_leap.cpp).
    double fallbackAngleDeg = 20.0;
    double fallbackTranslationMm = 10.0;
    // ... and a frame whose eye moved by more than this fraction of its clearance (the render
    // field's lower bound on the distance from the new eye to the nearest sample that may be
    // visible; 0: off). Translation moves a surface across the image by about moved / distance
    // (parallax), so what a move does to the cell buffer depends on how near the nearest wall
    // is, not on millimetres. Measured (README "Coherence fallback": the colon and pipe
    // phantoms, the chest CT and the floating objects, their paths flown with every frame up to
    // every 10th, 256x256, 2 threads): per frame, LEAP is as fast as DFB or faster while the eye
    // moves less than 0.4-0.5 of its clearance and slower beyond 0.5 (colon 1.1-1.6x DFB's
    // time), and the missed first hits of those flights all fell on frames beyond 0.5.
    double fallbackClearance = 0.4;
    // ... and a frame whose centre pixel subtends more than this angle (atan(1 / f), f the focal
    // length in pixels): a coarse image (a small one, or a very wide field of view) samples the
    // scene too sparsely for the previous frame's cells to predict this one's. Measured by an
    // audit (2026-12-21, the floating objects, 3-degree turns and 1 mm steps, or --jerk 10): at
    // 32x32 and 24x24 with a 90-degree view (3.6 and 4.8 degrees per pixel) LEAP missed 18-25
    // first hits, with conservative options too (a whole object skipped); 40x40 (2.9 degrees)
    // and larger missed none; 32x32 at 150 degrees and 64x64 at 170 missed 1-2. Such frames
    // are cheap for DFB, and it is exact. 2.5 degrees: 48x48 at 90 degrees (2.4) is still
    // reprojected, and 256x256 up to a view of about 160 degrees (150: 1.7 degrees).
    double fallbackPixelDeg = 2.5;
};

struct RenderSettings {
    RenderMode mode = RenderMode::LEAP;
    double stepMm = 0.5;                 // sample spacing along rays
    double earlyTermination = 0.98;      // accumulated opacity that ends a ray
    int threads = 0;                     // 0: OpenMP default
    int tileSize = 16;                   // pixels per screen tile side
    double depthCueMm = 60.0;            // shading falls to 1/2 at this distance from the eye
    // DFB and LEAP: besides the distance jump, skip to the exit of the 3x3x3 block of cells
    // around a sample when no cell in it is visible (exact; gains near the wall, where the DFB
    // margin eats the distance). false: the paper's DFB alone.
    bool cellSkip = true;
    // DFB and LEAP: each ray's approach to its first possibly visible sample (field jumps,
    // invisible cells, zero-opacity samples) eight rays at a time with AVX2, where the CPU has
    // it and the grid is uniform with at least two voxels per axis; the same images
    // (tests/engine); and every mode's ray setup (direction, 1/d, clipping to the volume) four
    // rays at a time with AVX2, the same rays bit for bit. false: one ray at a time.
    bool simd = true;
    LeapOptions leap;
};

// Per-frame statistics (means are per ray).
struct FrameStats {
    double renderMs = 0.0;           // wall time of the render call (ORACLE: its timed pass only)
    std::uint64_t rays = 0;
    // Sample positions visited (t_k evaluated). DFB and LEAP know a sample in a cell with no
    // visible HU range to be 0 from a per-cell bit without interpolating; it still counts
    // (PRC interpolates every sample). ORACLE: only
    // the visible samples it visits. Empty samples = samples - shadedSamples.
    std::uint64_t samples = 0;
    std::uint64_t shadedSamples = 0; // samples with opacity > 0 (gradient + shading)
    std::uint64_t approachSamples = 0; // samples before each ray's first hit (all, if none)
    std::uint64_t jumps = 0;         // DFB jumps taken (jumps over >= 2 sample positions)
    // Rays that recorded a passage for the next frame (DFB and LEAP; LeapOptions::recordPassages):
    // they went through visible cells without a hit and out again before their first hit, or
    // sampled visible cells and hit nothing.
    std::uint64_t passageRays = 0;
    bool leapFellBack = false;       // LEAP rendered this frame with DFB only
    std::uint64_t reprojectedCells = 0; // unique cells reprojected (LEAP; LeapOptions::hitMesh: patches)
    std::uint64_t holePixels = 0;       // pixels with no reprojected depth (LEAP)
    std::uint64_t newObjectPixels = 0;  // pixels marked by new-object detection (LEAP)
    // LEAP's wall time by stage (parts of renderMs; 0 when the frame fell back to DFB):
    // unique cells, hole check and footprints; new-object detection (its DFB re-casts included).
    // The rest of renderMs is the final cast.
    double leapReprojectMs = 0.0;
    double leapDetectMs = 0.0;
    bool cancelled = false;
};

// Outputs of one frame. Buffers are reused between frames (no per-frame allocation once sized).
struct Frame {
    int width = 0, height = 0;
    std::vector<std::uint8_t> rgba;  // row-major, top row first
    std::vector<float> depth;        // first-hit t in mm, -1 where the ray hits nothing
    // First non-empty cell of each ray, -1 if none. A cell is named by its lowest corner voxel:
    // index i + nx * (j + ny * k), the same linear index as Image3::index(i, j, k).
    std::vector<std::int64_t> cells;
    FrameStats stats;
};

// What a renderer needs of a study. Volume is the HU volume used for rendering (cleansed if
// electronic cleansing ran); renderDistance is the render field (mm to the nearest voxel the
// renderer may not skip) on the same grid. Both are borrowed: they must outlive the Scene.
struct Scene {
    const Volume* volume = nullptr;
    const FloatField* renderDistance = nullptr; // required by DFB and LEAP (else they run as PRC)
    TransferFunction tf = TransferFunction::colonDefault();
};

class Renderer {
public:
    // Validates the scene (InputError) and builds per-volume tables: transfer-function LUTs,
    // two bits per cell (visible, deep-empty) and the render field quantised to uint16 (1/32 mm):
    // about 2.25 bytes per voxel besides the scene's own data.
    explicit Renderer(const Scene& scene);
    ~Renderer();
    Renderer(const Renderer&) = delete;
    Renderer& operator=(const Renderer&) = delete;

    // Renders one frame into out. cancel may be set from another thread; the call then returns
    // early with out.stats.cancelled = true. Never throws.
    void render(const ViewParams& view, const RenderSettings& settings, Frame& out,
                const std::atomic<bool>* cancel = nullptr) noexcept;
    // Forget the previous frame (the next LEAP frame falls back to DFB): a cut in the path.
    // Every completed frame (any mode) becomes the history of the next LEAP frame, so use one
    // Renderer per view stream and mode when comparing modes on the same path.
    void resetHistory() noexcept;

private:
    struct Impl;
    std::unique_ptr<Impl> impl_;
};

// The voxels the renderer may skip for a transfer function: a voxel is empty when every
// trilinear sample in the cells around it has opacity 0 (DESIGN.md sec. 3/4). 1 = empty.
[[nodiscard]] Mask computeEmptyMask(const Volume& volume, const TransferFunction& tf);
// The render field for a transfer function: distanceTransform(!computeEmptyMask(volume, tf)),
// mm from each voxel to the nearest voxel the renderer may not skip (rounded toward zero). The
// mask is built inside the field's own buffer, so it needs one float field of memory, no more.
[[nodiscard]] FloatField computeRenderDistance(const Volume& volume, const TransferFunction& tf,
                                               Progress* progress = nullptr);

} // namespace vcnav
