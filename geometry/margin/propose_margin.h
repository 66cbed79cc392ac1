#pragma once
// An automatic first guess of the gingival margin from curvature alone, for the user to accept or edit.

#include <Eigen/Core>

#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"
#include "geometry/margin/margin_tracer.h"

namespace crownprep::geo {

/// Proposes a closed margin loop around the crown containing `tooth_point_hint` (a point on the
/// crown, e.g. the occlusal centre, within 2 mm of the surface): grows a region from the hint over
/// vertices that are not strongly concave (k_min ≥ -proposal_concavity·k_ref) and within
/// proposal_max_radius_mm of it, fills the region's holes (fissures, noise), takes the longest
/// boundary loop, places `proposal_picks` picks along it and traces them with MarginTracer (which
/// pulls the loop into the concave crease). #P by 3 points, mm, closed, on the surface.
/// Errors: InvalidInput (empty mesh, hint far from the surface), NotFound (the region has no
/// boundary: no concave crease around the hint; lower proposal_concavity or place picks by hand).
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> propose_margin(const TriMesh& scan,
                                                                  const Eigen::Vector3d& tooth_point_hint,
                                                                  const MarginOptions& options = {});

/// The same with an existing tracer (reuses its curvature and BVH).
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> propose_margin(MarginTracer& tracer, const MeshArrays& scan,
                                                                  const Eigen::Vector3d& tooth_point_hint);

}  // namespace crownprep::geo
