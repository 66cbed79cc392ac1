#pragma once
// Segmentation of one tooth from a CT/CBCT volume (stage 3 "reconstruct"): connected component at
// a seed, taken at two thresholds (a separation threshold between bone and dentin for the tooth's
// core, the iso value for its partial-volume rim) so that bone touching the tooth through a
// ligament thinner than a voxel stays out, morphological opening against bridges to neighbours,
// optional pulp fill, then the iso-surface of the ORIGINAL grey values inside the mask, so the
// surface keeps sub-voxel accuracy instead of following voxel faces.

#include <Eigen/Core>

#include <cstddef>

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/volume/volume.h"

namespace crownprep::geo {

struct SegmentationOptions {
    /// Threshold and iso-value (HU) of the surface: dentin/enamel above, PDL, soft tissue and pulp
    /// below; cortical bone reaches it, hence separation_hu. 1000 sits near the partial-volume
    /// midpoint between dentin (~1700) and the ligament (~50): on the sample phantom the surface
    /// is within ~0.03 mm of the true one (volume -1.3 %); 1200 puts it ~0.07 mm inside (-5 %).
    double iso_hu = 1000.0;
    int connectivity = 6;  ///< 6 (faces) or 26 (faces, edges, corners) for the tooth component
    /// Radius (voxels) of the ball of the morphological opening (after the separation) that cuts
    /// thin bridges to neighbouring teeth or to bone brighter than separation_hu; 0: none.
    /// Features thinner than about 2·r+1 voxels are removed too.
    int opening_radius_vox = 1;
    /// Separation threshold (HU), between cortical bone (~1400) and dentin (~1700). Bone touches
    /// the tooth above iso_hu where the ligament is thinner than a voxel but stays below this, so
    /// the tooth's core is taken at this threshold and only its partial-volume rim at iso_hu.
    /// <= iso_hu: one threshold (the old behaviour: only the opening cuts bone off).
    double separation_hu = 1500.0;
    /// Face-neighbour steps by which the rim (voxels >= iso_hu) grows back from the core, never
    /// into a brighter voxel. 1 covers the sample phantom's rim (0.15 mm blur) for iso values of
    /// 900-1200 HU; more steps can reach bone through the ligament, 0 loses the rim.
    int regrow_vox = 1;
    bool fill_pulp =
        true;  ///< fill enclosed cavities (the pulp); false keeps them as inner surfaces
    double seed_search_mm =
        3.0;  ///< a seed below the threshold moves to the nearest voxel above within this
    int smooth_iterations = 0;     ///< Taubin λ|μ iterations after extraction; 0: none
    std::size_t target_faces = 0;  ///< decimate to this many faces; 0: keep all
    int threads = 0;               ///< iso-surface threads (0: all cores)
};

/// Segments the tooth under `seed_patient_mm` and returns its closed surface in patient mm,
/// outward normals. Steps: voxels >= iso_hu; the connected component containing the seed (a seed
/// voxel below the threshold moves to the nearest voxel above within seed_search_mm, reported);
/// its core: the voxels >= separation_hu connected to the seed (or to the nearest such voxel
/// within seed_search_mm; none: the whole component, reported); the rim: regrow_vox face steps
/// from the core into the component, never uphill, never into bright voxels of other structures;
/// opening by a ball of opening_radius_vox, keeping the component nearest the seed; enclosed
/// background filled (fill_pulp) or kept; crop to the component's box + 2 voxels; grey values kept
/// in the mask, clamped below iso_hu in the one-voxel shell around it (so other bright structures
/// cut off by the opening stay out but the boundary keeps its sub-voxel position), air elsewhere;
/// extract_iso_surface at iso_hu; the largest closed component (plus, when the pulp is kept, the
/// inner cavity surfaces inside it); optional Taubin smoothing and decimation.
/// \param volume  validated CT volume (HU).
/// \param seed_patient_mm  a point inside the tooth (mm, patient frame).
/// Errors: InvalidInput (invalid volume or options, seed outside the volume, "seed (x, y, z) is
/// not on a tooth: nearest voxel above 1200 HU is N mm away", nothing left after the opening),
/// SolverFailed (no closed surface came out), Cancelled.
[[nodiscard]] Result<TriMesh> segment_tooth(const Volume& volume,
                                            const Eigen::Vector3d& seed_patient_mm,
                                            const SegmentationOptions& options,
                                            const Progress& progress = {},
                                            Report* report = nullptr);

/// A seed for segment_tooth when the user gave none: the voxel nearest to the centroid of the
/// largest connected component of voxels >= iso_hu (that lies in the component), in patient mm.
/// \param connectivity  6 or 26.
/// Errors: InvalidInput (invalid volume, connectivity), NotFound (no voxel >= iso_hu), Cancelled.
[[nodiscard]] Result<Eigen::Vector3d> largest_component_seed(const Volume& volume, double iso_hu,
                                                             int connectivity = 6,
                                                             const Progress& progress = {});

/// Where automatic_tooth_seed looks for the tooth.
struct AutoSeedOptions {
    /// Enamel threshold (HU). CBCT enamel is ~2500-3000 HU, dentin ~1700, cortical bone
    /// ~1000-1500: only enamel (and metal) reaches it, so its largest component is a crown, not the
    /// bone, which is the largest component at the iso value when the jaw is in the field of view.
    double enamel_hu = 2000.0;
    /// A largest enamel component smaller than this (mm³) is noise or a speck, not a crown: the
    /// seed falls back to the largest component above the iso value. A molar crown holds
    /// ~100-200 mm³ of enamel.
    double min_enamel_mm3 = 2.0;
    int connectivity = 6;  ///< 6 or 26, for both components
};

/// An automatically chosen seed and how it was found.
struct AutoSeed {
    Eigen::Vector3d position_mm =
        Eigen::Vector3d::Zero();  ///< patient mm, a voxel of the component
    bool from_enamel = false;   ///< false: no enamel component, the largest one above the iso value
    double threshold_hu = 0.0;  ///< the threshold of the component it came from
    double component_mm3 = 0.0;  ///< that component's volume
};

/// A seed for segment_tooth when the user gave none that lands in a tooth rather than in the bone:
/// the voxel nearest to the centroid of the largest connected component of voxels >= enamel_hu
/// (raised to iso_hu if lower) that lies in the component; when that component is missing or
/// smaller than min_enamel_mm3 (an uncalibrated scan, a tooth without enamel in the field of
/// view), the same for the largest component >= iso_hu (from_enamel false: the caller should say
/// so, it may be bone).
/// Errors: InvalidInput (invalid volume or options), NotFound (no voxel >= iso_hu), Cancelled.
[[nodiscard]] Result<AutoSeed> automatic_tooth_seed(const Volume& volume, double iso_hu,
                                                    const AutoSeedOptions& options = {},
                                                    const Progress& progress = {});

}  // namespace crownprep::geo
