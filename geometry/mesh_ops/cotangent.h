#pragma once
// The cotangent Laplacian's pieces, shared by the heat method and the Laplacian deformation: the
// weight a triangle gives an edge, and the four entries an edge adds to the matrix.

#include <Eigen/Geometry>
#include <Eigen/Sparse>

#include <vector>

namespace crownprep::geo {

/// ½·cot of the angle at `corner` in the triangle (corner, a, b): the weight the triangle gives to
/// its edge (a, b) (Pinkall & Polthier 1993). Unbounded for a degenerate triangle: callers skip
/// those. Negative for an obtuse angle.
inline double half_cotangent(const Eigen::Vector3d& corner, const Eigen::Vector3d& a,
                             const Eigen::Vector3d& b) {
    const Eigen::Vector3d e1 = a - corner, e2 = b - corner;
    return 0.5 * e1.dot(e2) / e1.cross(e2).norm();
}

/// Adds w·(e_i - e_j)(e_i - e_j)ᵀ to a Laplacian being assembled from triplets.
inline void add_edge_weight(std::vector<Eigen::Triplet<double>>& L, int i, int j, double w) {
    L.emplace_back(i, j, -w);
    L.emplace_back(j, i, -w);
    L.emplace_back(i, i, w);
    L.emplace_back(j, j, w);
}

}  // namespace crownprep::geo
