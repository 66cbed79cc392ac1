#pragma once
// Internal to geometry/prep: the root part below the margin and the margin outline the design
// stands on. The tooth is cut along the margin (geo::cut_along_polyline); the root part's
// boundary vertices are the margin points the prepared crown re-uses, and their projection on the
// plane perpendicular to the axis is the margin outline, with a smoothed outward normal per point.

#include <Eigen/Core>

#include <cstdint>
#include <string>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"
#include "geometry/prep/detail/axis_frame.h"

namespace crownprep::geo {
class TriangleBvh;
}

namespace crownprep::geo::prep_detail {

struct MarginOutline {
    MeshArrays root;                     ///< the tooth below the margin (world, mm, unchanged)
    std::vector<std::uint32_t> loop;     ///< root boundary vertices, counter-clockwise seen from +z
    std::vector<Eigen::Vector3d> local;  ///< the loop's points in the axis frame
    std::vector<Eigen::Vector2d> normal;  ///< outward unit outline normal per loop point (smoothed)
    double min_z = 0.0, max_z = 0.0;      ///< height range of the loop (axis frame)
};

/// Outward normals of a closed counter-clockwise outline (#P points in the plane): the normal of
/// the least-squares line through the outline within ±`half_window_mm` of arc length (the
/// outline as a curve, each piece weighted by its length), which averages out the cut's snapping
/// wiggles and varies smoothly from point to point. On a circle or a straight piece it is exact.
std::vector<Eigen::Vector2d> outline_normals(const std::vector<Eigen::Vector2d>& outline,
                                             double half_window_mm);

/// Removes the swallowtails of a closed row of points (axis frame; counter-clockwise about the
/// axis): where an inward offset folds over at an outline corner sharper than the offset, the row
/// runs back and crosses itself; the points of the loop collapse onto the crossing (z: the mean
/// of the two segments' heights there), which is the true offset's corner. Only loops within
/// `max_span` points and `max_angle_rad` of polar angle around a backward step count (a
/// swallowtail is local). Returns how many were removed.
std::size_t remove_swallowtails(std::vector<Eigen::Vector3d>& row, std::size_t max_span = 200,
                                double max_angle_rad = 0.35);

/// Checks that `outline` (closed, in the plane) winds once counter-clockwise around the origin
/// with strictly increasing polar angle (star-shaped about the axis), or, with allow_back_mm > 0,
/// never stepping back by more than that (tangentially). Returns the winding in turns (+1 when
/// fine, -1 when clockwise, 0 when the origin is outside) and sets `bad_index` to the first point
/// where the angle goes back (or -1). Repeated points (zero steps) are allowed.
int outline_winding(const std::vector<Eigen::Vector2d>& outline, int& bad_index,
                    double allow_back_mm = 0.0);

/// Makes a closed counter-clockwise row of points strictly star-shaped about the origin (each
/// polar angle at least `min_step_rad` past the previous one) by moving points along their
/// tangents (unit, counter-clockwise), i.e. perpendicular to the section plane of their generator.
/// Points equal to their predecessor (collapsed swallowtails) stay where they are. The sweep
/// starts after the largest forward step, so the result does not depend on which point is first
/// (a rotated row gives the rotated answer).
/// Returns the largest move (mm); 1e300 when it cannot (the row folds back on itself). With
/// `worst_index`, sets it to the point moved most, or to where it failed.
double make_star_shaped(std::vector<Eigen::Vector2d>& xy,
                        const std::vector<Eigen::Vector2d>& tangents, double min_step_rad,
                        std::size_t* worst_index = nullptr);

/// Whether the triangles of `root` with a corner on `loop` (its boundary) cross or touch each other
/// away from shared corners and edges (within 1 nm): the sign of a cut that folded the surface.
/// Only that ring is checked (a cut changes nothing farther away): a few thousand triangles.
bool root_folds_at_boundary(const MeshArrays& root, const std::vector<std::uint32_t>& loop);

/// Cuts `tooth` along `margin` (world) and builds the outline. The cut snaps finely (at most
/// 0.005 mm); where that folds the root at the margin (root_folds_at_boundary: a coarse mesh
/// with slivers), it is redone with coarser snapping (0.05, then 0.2 of an edge).
/// Errors: InvalidInput (the cut's messages: margin off the surface, not closed, self-touching;
/// the axis not through the margin loop; the outline not star-shaped about the axis; the tooth
/// inside out), Internal.
[[nodiscard]] Result<MarginOutline> make_margin_outline(const TriMesh& tooth,
                                                        const std::vector<Eigen::Vector3d>& margin,
                                                        const AxisFrame& frame, double top_z,
                                                        double normal_half_window_mm);

/// The closed loop without its crowded points: each kept point lies at least `min_spacing_mm`
/// from the previous kept one (and the last from the first). The points themselves stay where
/// they are (on the surface); only near-duplicates go (a level set's edge crossings can be µm
/// apart, and after a move along the axis such neighbours may swap order).
std::vector<Eigen::Vector3d> thin_loop(const std::vector<Eigen::Vector3d>& loop,
                                       double min_spacing_mm);

/// The margin moved by `dh_mm` along the axis on the tooth surface: each point goes to where the
/// horizontal line through p + dh·axis, along the outline normal, meets the surface (the nearer
/// crossing). Errors: InvalidInput (no surface there, naming the point).
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> shift_margin(
    const TriangleBvh& tooth_bvh, const AxisFrame& frame,
    const std::vector<Eigen::Vector3d>& margin, double dh_mm);

/// A readable place on the tooth for messages: "mesio-buccal" etc. when the anatomical
/// directions are known (axis frame, unit, perpendicular to the axis), else "at azimuth 123°".
std::string describe_azimuth(const Eigen::Vector2d& direction, const Eigen::Vector2d* mesial,
                             const Eigen::Vector2d* lingual);

}  // namespace crownprep::geo::prep_detail
