#pragma once
// Lumen segmentation and electronic cleansing (issue 3). Written without ITK (the engine may
// not link it, DESIGN.md sec. 1): connected components run on runs of voxels along x, which
// needs far less memory than ITK's per-voxel label images and is faster on CT-sized masks.
#include "vcnav/engine/progress.hpp"
#include "vcnav/engine/volume.hpp"

#include <array>
#include <string>
#include <vector>

namespace vcnav {

struct SegmentationOptions {
    std::vector<glm::dvec3> seedsWorld; // if non-empty: keep the components at these points
    bool cleansing = true;              // add tagged fluid to the lumen, cleanse the volume
    // Up (against gravity) in world (LPS) coordinates, for the cleansing: tagged fluid pools
    // below the air. (0,-1,0), anterior, for a supine patient (DICOM Patient Position HFS,
    // FFS); (0,1,0) prone (HFP, FFP), the second scan of every CT colonography; (1,0,0), the
    // patient's left, lying on the right side (HFDR, FFDR); (-1,0,0) lying on the left (HFDL,
    // FFDL). upFromPatientPosition (patient_position.hpp) maps the codes.
    glm::dvec3 upWorld{0.0, -1.0, 0.0};
    // Air: below this HU (half way between air, -1000, and soft tissue, about +40, where the
    // partial-volume edge of the wall lies).
    double airHu = -500.0;
    // Tagged fluid: above this HU (contrast-tagged stool and fluid is +300..+1000 HU).
    double fluidHu = 200.0;
    // Smallest component kept by the automatic rule (ml): smaller air pockets are noise, bubbles.
    double minComponentMl = 1.0;
    // Lungs: a component whose mean HU over its air voxels is above lungMeanHu (parenchyma with
    // vessels and septa averages -770..-870 HU; large gas-filled bowel -900..-990 HU, the partial-
    // volume edge weighing more on coarse grids) and that is large (> lungMinMl) or touches the
    // superior end of the volume (lung bases cut by a CT colonography's field of view). Small
    // pockets of bowel gas have a high mean too (mostly edge) and are kept.
    double lungMeanHu = -885.0;
    double lungMinMl = 50.0;
    // Air beside the body: the automatic rule leaves out a component with more than
    // besideBodyMaxFraction of its voxels within besideBodyMm of the air outside the body in
    // their axial slice (a shape close to that disc: segmentation.cpp, fractionBesideTheBody). Air between the patient's back and the table, or in a skin fold, is
    // closed off in every slice (so it counts as inside the body) but lies along the outside;
    // bowel gas lies behind the abdominal wall, and where the colon runs close under it only a
    // small part of the component does. Measured on the abdomen CT in ../shared/data (3 mm
    // voxels): six pockets under the back (1.1 to 13.1 ml, 87-100% of their voxels that near)
    // against no voxel of any bowel component (1.2 to 221 ml); none on the chest CT's trachea, the
    // 20-slice JPEG 2000 series and the colon phantoms (tests/preprocess). 0.75, not a half: a
    // narrow loop right under a thin abdominal wall (10 mm across, 4 mm under the skin) has 60-70%
    // of its voxels that near and is kept (tests/engine/test_segmentation.cpp). Seeds keep any
    // component.
    double besideBodyMm = 10.0;
    double besideBodyMaxFraction = 0.75;
    // Airway rule (used when no bowel-like air exists, e.g. a chest CT, or when a seed falls in
    // the lungs): the airways are air below this HU, darker than the parenchyma around them.
    double airwayHu = -950.0;
    // Enclosed islands of non-lumen voxels of at most this many mm^3 inside the lumen are noise
    // and are filled; polyps and folds are attached to the wall and are never enclosed.
    double maxSpeckMm3 = 8.0;
};

struct LumenComponent {
    std::size_t voxels = 0;
    double volumeMl = 0.0;
    double meanAirHu = 0.0;        // mean HU of its air voxels
    glm::dvec3 centroidWorld{0.0};
    std::array<int, 3> lo{0, 0, 0}, hi{0, 0, 0}; // index bounding box (inclusive)
    std::array<int, 3> voxel{0, 0, 0};           // one voxel of the component (index)
    std::string reason;            // why it was kept: "seed 1", "bowel gas", "airway"
};

struct Segmentation {
    Mask lumen;                            // 1 = lumen (air, plus tagged fluid when cleansing)
    std::vector<LumenComponent> components; // kept, in order (seeds: seed order; else colon course)
    std::size_t fluidVoxels = 0;           // tagged fluid voxels added to the lumen
    std::vector<std::string> notes;        // e.g. "no bowel-like air: airway rule used"
};

// Segments the lumen of ct. When options.cleansing is set, also cleanses *cleanse (which may
// be ct itself or a copy; it must be on ct's grid): tagged fluid in the lumen becomes air, the
// fluid-tissue partial-volume edge is mapped to a smooth tissue-air edge so that the wall under
// the fluid renders like the wall under air. cleanse may be null. Throws Cancelled.
[[nodiscard]] Segmentation segmentLumen(const Volume& ct, const SegmentationOptions& options, Volume* cleanse = nullptr,
                                        Progress* progress = nullptr);

} // namespace vcnav
