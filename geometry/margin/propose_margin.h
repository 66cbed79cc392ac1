#pragma once
// An automatic first guess of the gingival margin from curvature alone, for the user to accept or edit.

#include <Eigen/Core>

#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"
#include "geometry/margin/margin_tracer.h"

namespace crownprep::geo {

/// Proposes a closed margin loop around the crown containing `tooth_point_hint` (a point on the
/// crown, e.g. the occlusal centre, within 2 mm of the surface). About the occlusal direction (the
/// mean normal within 3 mm of the hint), the vertices below the hint and within
/// proposal_max_radius_mm are split into 48 angular sectors; each keeps its 10 most concave
/// vertices (k_min); a dynamic programme over the closed ring picks one per sector minimising
/// concavity cost + 0.35·ring length (mm), and about `proposal_picks` of them are traced with
/// MarginTracer. #P by 3 points, mm, closed, on the surface.
/// Errors: InvalidInput (empty mesh, hint far from the surface), NotFound (no concave crease in
/// more than a quarter of the directions: place picks by hand), and the tracer's errors.
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> propose_margin(const TriMesh& scan,
                                                                  const Eigen::Vector3d& tooth_point_hint,
                                                                  const MarginOptions& options = {});

/// The same with an existing tracer (reuses its curvature and BVH).
[[nodiscard]] Result<std::vector<Eigen::Vector3d>> propose_margin(MarginTracer& tracer, const MeshArrays& scan,
                                                                  const Eigen::Vector3d& tooth_point_hint);

}  // namespace crownprep::geo
