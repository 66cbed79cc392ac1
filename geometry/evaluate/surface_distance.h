#pragma once
// SurfaceDistance: signed distances from many points to one closed surface (the original tooth),
// fast for the evaluator's two kinds of points: those on or near the untouched surface (a copied
// vertex is found exactly at once; any other by an exact BVH query) and those millimetres inside
// it (a voxel band around the surface says at once that they are far, and on which side; their
// distance, for the thickness map, comes from the nearest vertex's fan of faces).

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
    /// of the vertices, vertex→face fans, area-weighted vertex normals, and a voxel grid (≤ 8M
    /// cells of ≥ 0.15 mm) marking the band within far_mm of the surface and its inside and
    /// outside. O(F log F + cells).
    explicit SurfaceDistance(MeshArrays surface);
    SurfaceDistance(SurfaceDistance&&) noexcept;
    SurfaceDistance& operator=(SurfaceDistance&&) noexcept;
    ~SurfaceDistance();

    /// Signed distance (mm) of `p` to the surface: negative inside. The magnitude is exact below
    /// `far_mm` (a BVH query). Beyond it, with `exact_far`, the distance to the fan of faces around
    /// the nearest vertex: the exact one wherever the closest point lies in that fan (away from
    /// the medial axis; within 2 µm on the sample molar preparations), an overestimate by at most
    /// about the longest edge otherwise; without `exact_far`, just ±far_mm (far, and on which
    /// side: enough to classify). The sign near the surface comes from the vertex normals
    /// interpolated at the closest point, far from it from the voxel grid's inside/outside.
    double signed_distance(const Eigen::Vector3d& p, bool exact_far = true) const;

    /// The same for many points on `threads` threads.
    std::vector<double> signed_distances(const std::vector<Eigen::Vector3d>& points,
                                         int threads = 1, bool exact_far = true) const;

    const MeshArrays& mesh() const { return mesh_; }
    const TriangleBvh& bvh() const { return *bvh_; }

    static constexpr double far_mm = 0.2;

  private:
    enum Cell : std::uint8_t { kUnknown = 0, kBand = 1, kOutside = 2, kInside = 3 };
    void build_grid();
    Cell cell_of(const Eigen::Vector3d& p) const;

    MeshArrays mesh_;
    Eigen::Vector3d grid_origin_ = Eigen::Vector3d::Zero();
    double cell_ = 0.1;
    int nx_ = 0, ny_ = 0, nz_ = 0;
    std::vector<std::uint8_t> grid_;  ///< Cell per voxel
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
