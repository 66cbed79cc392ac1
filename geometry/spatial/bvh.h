#pragma once
// TriangleBvh: a bounding-volume hierarchy over a triangle soup for exact ray casts (picking,
// occlusal-depth rays) and closest-point queries (surface distances). Double precision, mm.

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <limits>
#include <optional>
#include <vector>

#include "geometry/core/mesh.h"

namespace crownprep::geo {

/// Where a ray first meets the surface.
struct RayHit {
    double t = 0.0;                 ///< distance along the unit direction, mm
    std::uint32_t triangle = 0;     ///< index into the soup's triangles (TriMesh face index)
    Eigen::Vector3d point;          ///< exact surface point, mm (barycentric combination of the corners)
    Eigen::Vector3d barycentric;    ///< weights of the triangle's corners 0, 1, 2 (sum 1)
};

/// The surface point nearest to a query point.
struct ClosestPoint {
    double distance = 0.0;          ///< mm
    std::uint32_t triangle = 0;
    Eigen::Vector3d point;
    Eigen::Vector3d barycentric;
};

/// Binned-SAH BVH over triangles, stored as a flat node array with the triangles reordered so
/// that each leaf owns a contiguous range. Immutable after construction; queries are thread-safe.
class TriangleBvh {
public:
    TriangleBvh() = default;
    /// Builds over #F triangles of `soup` (indices must be in range; degenerate triangles are kept
    /// but never hit). O(F log F).
    explicit TriangleBvh(const MeshArrays& soup);
    explicit TriangleBvh(const TriMesh& mesh);

    /// First hit along `origin + t·direction` for t in (0, t_max]. `direction` must be unit length
    /// (then t is in mm). Möller–Trumbore in double precision.
    std::optional<RayHit> intersect(const Eigen::Vector3d& origin, const Eigen::Vector3d& direction,
                                    double t_max = std::numeric_limits<double>::infinity()) const;

    /// The nearest surface point to `p`; nullopt only for an empty BVH.
    std::optional<ClosestPoint> closest_point(const Eigen::Vector3d& p) const;
    /// The nearest surface point if it lies within `max_distance` of `p` (then the same answer as
    /// closest_point), else nullopt: a caller that only needs "within r or not" skips every node
    /// beyond r.
    std::optional<ClosestPoint> closest_point_within(const Eigen::Vector3d& p,
                                                     double max_distance) const;

    std::size_t num_triangles() const { return triangles_.size(); }
    std::size_t num_nodes() const { return nodes_.size(); }
    bool empty() const { return triangles_.empty(); }
    BoundingBox bounds() const;

private:
    struct Node {
        Eigen::Vector3d min = Eigen::Vector3d::Zero(), max = Eigen::Vector3d::Zero();
        std::uint32_t first = 0;  ///< leaf: first slot in order_; inner: left child (right = first + 1)
        std::uint32_t count = 0;  ///< leaf: number of triangles; 0 for an inner node
    };
    void build();

    std::vector<Eigen::Vector3d> positions_;
    std::vector<std::array<std::uint32_t, 3>> triangles_;
    std::vector<std::uint32_t> order_;  ///< leaf ranges index this, values index triangles_
    std::vector<Node> nodes_;
};

}  // namespace crownprep::geo
