#pragma once
// Cusp tips: the local height maxima of a tooth surface seen from its occlusal side (cusps of the
// back teeth, points of the incisal ridges). The plane through them is the occlusal plane; their
// pattern places one tooth on another (automatic registration).

#include <Eigen/Core>

#include <cstdint>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

struct CuspTipOptions {
    /// A tip is the highest point within this distance in occlusal view (mm); molar cusps are
    /// 4-5 mm apart.
    double radius_mm = 2.0;
    /// ... and at most this fraction of its group's bounding-box diagonal (small teeth).
    double relative_radius = 0.15;
    /// Only points in the upper part of each group's height range take part: above
    /// lowest + min_height_fraction · (highest - lowest). Keeps gingival bumps out.
    double min_height_fraction = 0.6;
};

/// Local height maxima along `occlusal` of each group of points, in occlusal view: on a grid of
/// cells R/2 wide in the plane perpendicular to `occlusal`, a cell's highest point is a tip when
/// no other cell's highest point within R (in the plane) is higher. O(#points).
/// \param points   #P positions, mm
/// \param groups   index lists into points, one per tooth or surface piece (indices in range)
/// \param occlusal unit direction towards the chewing surface
/// \return the tips, mm, sorted lexicographically (deterministic)
std::vector<Eigen::Vector3d> find_cusp_tips(const std::vector<Eigen::Vector3d>& points,
                                            const std::vector<std::vector<std::uint32_t>>& groups,
                                            const Eigen::Vector3d& occlusal,
                                            const CuspTipOptions& options = {});

/// The same for a mesh, one group per connected component holding at least 2 % of its area.
/// Errors: InvalidInput (no faces, index out of range, non-finite vertex, zero `occlusal`, bad
/// options).
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> find_cusp_tips(
    const MeshArrays& mesh, const Eigen::Vector3d& occlusal, const CuspTipOptions& options = {});

}  // namespace crownprep::geo
