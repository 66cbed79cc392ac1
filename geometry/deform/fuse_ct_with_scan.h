#pragma once
// Fusion of the CT tooth with the scan crown by iterative Laplacian deformation (stage 6; paper:
// "Computed tomography data based on iterative deformation and fusion with dental model scan data").
// The CT tooth's crown is pulled onto the (more accurate) scan crown, its roots stay the CT's, and
// the band in between follows smoothly.

#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/progress.h"
#include "geometry/core/report.h"
#include "geometry/core/result.h"
#include "geometry/deform/laplacian_deformer.h"

namespace crownprep::geo {

struct FusionOptions {
    /// CT vertices closer than this to the scan crown get a correspondence (mm).
    double max_correspondence_mm = 1.0;
    /// ... if the CT vertex normal and the scan face normal agree within this angle (radians).
    double max_normal_angle_rad = 0.7853981633974483;  // 45 degrees
    /// ... and the closest scan point is at least this far from the scan crown's open boundary
    /// (the cut along the gingival margin, where closest points pile up) (mm).
    double boundary_margin_mm = 0.3;
    /// CT vertices farther than this from the scan crown are anchored (roots: kept exactly); the
    /// vertices between the constrained crown and the anchors form the smooth transition (mm).
    double transition_band_mm = 2.0;
    /// Correspondences are recomputed from the deformed shape this many times (>= 1).
    int iterations = 4;
    LaplacianOptions laplacian{LaplacianWeights::Cotangent, 30.0};
};

struct FusionResult {
    TriMesh mesh;                      ///< the fused tooth (same connectivity as the CT tooth), scan frame, mm
    std::size_t constrained = 0;       ///< crown vertices pulled onto the scan (last iteration)
    std::size_t anchored = 0;          ///< root vertices kept
    std::size_t free = 0;              ///< transition vertices
    double crown_mean_distance_mm = 0; ///< constrained vertices to the scan crown after fusion
    double crown_max_distance_mm = 0;
    double max_displacement_mm = 0;    ///< largest vertex motion from the CT tooth
    std::size_t flipped_faces = 0;     ///< faces whose normal turned > 90° from the input's (folds)
    int iterations = 0;
    int factorizations = 0;            ///< Laplacian factorisations (one per change of the constrained set)
    Report report;
};

/// Deforms the CT tooth (already registered into the scan frame) so that its crown lies on the
/// scan crown: crown vertices are soft-constrained to their closest scan points (filtered by
/// distance, normal agreement and the scan boundary), roots farther than transition_band_mm are
/// fixed, and the Laplacian coordinates of the CT surface are kept in a least-squares sense.
/// Iterated: closest points are recomputed from the deformed shape.
/// \param ct_tooth_in_scan_frame closed CT tooth (crown + roots), mm
/// \param scan_crown the scan's crown surface (open at the margin), mm, same frame
/// Errors: InvalidInput (empty meshes, no faces, bad options), NotFound (no CT vertex near the
///         scan crown: is the transform right?), SolverFailed, Cancelled.
[[nodiscard]] Result<FusionResult> fuse_ct_with_scan(const TriMesh& ct_tooth_in_scan_frame, const TriMesh& scan_crown,
                                                     const FusionOptions& options = {},
                                                     const Progress& progress = {});

}  // namespace crownprep::geo
