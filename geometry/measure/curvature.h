#pragma once
// Per-vertex curvature of a triangle mesh: mean curvature from the cotangent Laplacian, Gaussian
// curvature from the angle defect, and the principal curvatures derived from both.

#include <Eigen/Core>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

struct CurvatureOptions {
    /// Rounds of one-ring averaging applied to the curvatures afterwards (scanner noise at 0.1 mm
    /// edges makes raw discrete curvature noisy; 1-3 rounds keep a crease sharp enough).
    int smoothing_iterations = 2;
};

/// Curvatures per vertex, in 1/mm, all #V long (index = vertex index of `to_arrays(mesh)`, which
/// equals the TriMesh vertex index when the mesh has no deleted vertices).
/// Sign convention (outward, counter-clockwise faces): convex is positive (a sphere of radius r
/// gives mean = k_min = k_max = 1/r); a concave crease, such as where a crown meets the gingiva,
/// has a strongly negative k_min.
struct VertexCurvature {
    Eigen::VectorXd mean;      ///< H = (k_min + k_max) / 2
    Eigen::VectorXd gaussian;  ///< K = k_min · k_max
    Eigen::VectorXd k_min;     ///< minimum principal curvature  H - sqrt(max(H² - K, 0))
    Eigen::VectorXd k_max;     ///< maximum principal curvature  H + sqrt(max(H² - K, 0))
};

/// Discrete curvatures (Meyer, Desbrun, Schröder, Barr 2003, "Discrete differential-geometry
/// operators for triangulated 2-manifolds"), with the barycentric vertex area as the local area.
/// Boundary vertices get the curvature of their interior neighbours (averaged) since the angle
/// defect is meaningless there.
/// Errors: InvalidInput (empty mesh, non-finite coordinates).
[[nodiscard]] Result<VertexCurvature> vertex_curvature(const TriMesh& mesh,
                                                       const CurvatureOptions& options = {});

/// The same on flat arrays (#V positions, #F triangles). Errors: InvalidInput.
[[nodiscard]] Result<VertexCurvature> vertex_curvature(const MeshArrays& mesh,
                                                       const CurvatureOptions& options = {});

}  // namespace crownprep::geo
