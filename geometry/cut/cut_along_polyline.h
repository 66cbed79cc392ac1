#pragma once
// Cutting a mesh along a closed polyline on its surface: the polyline is inserted as mesh edges
// (faces and edges it crosses are split, with snapping to nearby vertices to avoid slivers), and
// the mesh is split along those edges into two parts whose boundary loops coincide vertex for
// vertex. Used for the scan crown (stage 4) and the clinical crown / root (stage 8) of the paper.

#include <Eigen/Core>

#include <optional>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

struct CutOptions {
    /// A crossing (or a polyline point) closer to an existing vertex than this fraction of the edge
    /// length (or of the triangle's extent) snaps to that vertex; within it of an edge, onto the
    /// edge. 0.2 keeps every new piece at least a fifth of an edge long (0.05 left splinters: 3.1
    /// times the boundary edges and 6 times the collinear faces on the sample scan) while the cut
    /// stays within ~0.02 mm of the polyline on a 0.12 mm scan.
    double snap_fraction = 0.2;
    /// Which part is the crown: the part containing the surface point nearest to `crown_point`.
    /// Without it: the part that does not touch the mesh boundary (a scan is open at its base), and
    /// if both or neither do (a closed tooth), the part with the smaller area.
    std::optional<Eigen::Vector3d> crown_point;
    /// Polyline points farther than this from the surface are an error.
    double max_distance_from_surface_mm = 0.5;
    /// The implicit closing segment (last → first) may be at most this many times the median
    /// segment length (and at least 0.5 mm); longer means the loop does not close.
    double max_closing_gap_factor = 4.0;
};

struct CutResult {
    TriMesh crown;  ///< the inside part (occlusal side): a disc for a cut across a scan crown
    TriMesh rest;   ///< everything else (gingiva, root); parts of the mesh the loop does not touch
                    ///< go here
    std::vector<Eigen::Vector3d>
        cut_loop;  ///< the inserted loop's vertices in order (mm), on both parts' boundaries
    int inserted_vertices = 0;  ///< vertices added by splitting faces and edges
};

/// Inserts `closed_loop_on_surface` (#P by 3, mm; the last point joins the first, which may also be
/// repeated at the end) into a copy of `mesh` and splits it along the loop.
/// \pre the points lie on the surface (within max_distance_from_surface_mm) and consecutive points
///      are close compared to the surface's curvature (a traced margin, sampled every 0.1-0.2 mm).
/// Each point is first moved to its closest point on the surface: a margin traced on the scan lies
/// up to ~0.08 mm off the fused tooth, and a walk aiming at a point inside the surface below a
/// convex vertex overshot it, leaving a spike that turns back along the loop (sample seed 3: 0.26
/// mm; the preparation refused the margin as not star-shaped about the axis). A walk that fails
/// anyway is finished along mesh edges from its vertex nearest the point, not from its end.
/// Errors: InvalidInput (empty mesh, fewer than 3 points, a point off the surface, a loop that does
/// not close, touches itself, or does not separate the mesh), Internal (the walk between two
/// consecutive points failed: resample the loop more densely).
[[nodiscard]] Result<CutResult> cut_along_polyline(
    const TriMesh& mesh, const std::vector<Eigen::Vector3d>& closed_loop_on_surface,
    const CutOptions& options = {});

}  // namespace crownprep::geo
