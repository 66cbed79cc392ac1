#pragma once
// SurfaceDistance: signed distances from many points to one closed surface (the original tooth),
// fast for the evaluator's two kinds of points: those on the untouched surface (a copied vertex is
// found exactly at once; a point on a face by an exact BVH query) and those millimetres inside it
// (the nearest vertex's fan of faces, which holds the closest point away from the surface).

#include <Eigen/Core>

#include <cstdint>
#include <memory>
#include <utility>
#include <vector>

#include "geometry/core/mesh.h"

namespace crownprep::geo {

class TriangleBvh;
class KdTree;

class SurfaceDistance {
  public:
    /// Precomputes over `surface` (#V, #F; closed, outward-oriented for the sign): a BVH, a kd-tree
    /// of the vertices, vertex→face fans and area-weighted vertex normals. O(F log F).
    explicit SurfaceDistance(MeshArrays surface);
    SurfaceDistance(SurfaceDistance&&) noexcept;
    SurfaceDistance& operator=(SurfaceDistance&&) noexcept;
    ~SurfaceDistance();

    /// Signed distance (mm) of `p` to the surface: negative inside. The magnitude is exact below
    /// `far_mm` (a BVH query); beyond it, the distance to the fan of faces around the nearest
    /// vertex, which for a point that far from a mesh of edge h differs from the exact one by
    /// O(h²/d) (below a micrometre for h = 0.1 mm at d > 0.2 mm). The sign comes from the vertex
    /// normals interpolated at the closest point.
    double signed_distance(const Eigen::Vector3d& p) const;

    /// The same for many points on `threads` threads.
    std::vector<double> signed_distances(const std::vector<Eigen::Vector3d>& points,
                                         int threads = 1) const;

    const MeshArrays& mesh() const { return mesh_; }
    const TriangleBvh& bvh() const { return *bvh_; }

    static constexpr double far_mm = 0.2;

  private:
    MeshArrays mesh_;
    std::unique_ptr<TriangleBvh> bvh_;
    std::unique_ptr<KdTree> vertices_;
    std::vector<std::uint32_t> fan_offset_, fan_;  ///< CSR: faces around each vertex
    std::vector<Eigen::Vector3d> normals_;
    /// Bit patterns of the vertex positions: a prepared mesh that kept the original's vertices on
    /// the untouched root is classified by one hash lookup per vertex.
    std::vector<std::pair<std::uint64_t, std::uint32_t>> vertex_keys_;  ///< sorted (hash, vertex)
};

/// Closest point on triangle (a, b, c) to p, with its barycentric weights (Ericson's regions).
Eigen::Vector3d closest_point_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                          const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                          Eigen::Vector3d& barycentric);

}  // namespace crownprep::geo
