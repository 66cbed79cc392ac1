#pragma once
// Signed distances from the vertices of one mesh to the surface of another: the deviation map of
// a registration (CT tooth vs scan) or a fusion (fused tooth vs scan crown).

#include <Eigen/Geometry>

#include <limits>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

/// Value for vertices without a correspondence (farther than the limit, or nearest to the
/// target's open rim, where the target surface simply ends).
inline constexpr float kNoDistance = 1e30f;

/// Per vertex of `mesh` (placed by `to_target`): the signed distance (mm) to the surface of
/// `target`, positive on the side its normals point to; kNoDistance where the nearest target
/// point is farther than `max_mm` or lies on a triangle touching the target's boundary.
/// \param target_bvh a BVH built over `target` (same triangle order)
std::vector<float> signed_distances(const TriMesh& mesh, const Eigen::Isometry3d& to_target,
                                    const TriMesh& target, const TriangleBvh& target_bvh,
                                    double max_mm);

}  // namespace crownprep::geo
