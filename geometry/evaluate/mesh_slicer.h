#pragma once
// MeshSlicer: the intersection of a triangle mesh with a plane as chained polylines, each point
// tagged with the mesh edge it lies on (so per-vertex data can be interpolated along the cut).

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/core/mesh.h"

namespace crownprep::geo {

/// A point where the plane crosses an edge: position = (1 − t)·V[a] + t·V[b].
struct SlicePoint {
    Eigen::Vector3d position = Eigen::Vector3d::Zero();
    std::uint32_t a = 0, b = 0;  ///< the edge's end vertices
    double t = 0.0;              ///< in [0, 1]
};

/// One connected piece of the cut, in order. `closed`: the last point joins the first.
struct SlicePolyline {
    std::vector<SlicePoint> points;
    bool closed = false;
};

/// Precomputed edge topology of a triangle soup; slicing is const and thread-safe.
/// A vertex exactly on the plane counts as lying on its positive side (symbolic perturbation), so
/// the cut of a closed manifold is always a set of closed polylines, never a branching graph.
class MeshSlicer {
  public:
    MeshSlicer() = default;
    /// \pre triangle indices in range (as built by to_arrays). O(F log F).
    explicit MeshSlicer(MeshArrays mesh);
    /// From a TriMesh with its own edge topology, O(F). Vertex and face indices are the handle
    /// indices (deleted faces are left out; deleted vertices keep their slot).
    explicit MeshSlicer(const TriMesh& mesh);

    /// The polylines where the plane {x : normal·x = offset} cuts the mesh. `normal` need not be
    /// unit. O(F) per call (plus the size of the cut).
    std::vector<SlicePolyline> slice(const Eigen::Vector3d& normal, double offset) const;

    /// The same, restricted to the faces listed in `faces` (all when null) that reach into the
    /// half-space {x : limit_direction·x ≤ limit} (unit direction): a cut of part of the mesh,
    /// whose polylines may end where the restriction cuts them off.
    std::vector<SlicePolyline> slice(const Eigen::Vector3d& normal, double offset,
                                     const std::vector<std::uint32_t>* faces,
                                     const Eigen::Vector3d& limit_direction, double limit) const;

    /// Interpolates a per-vertex scalar at a slice point.
    static double interpolate(const std::vector<double>& per_vertex, const SlicePoint& p) {
        return (1.0 - p.t) * per_vertex[p.a] + p.t * per_vertex[p.b];
    }

    const MeshArrays& mesh() const { return mesh_; }

  private:
    void build_bounds();

    MeshArrays mesh_;
    std::vector<std::array<double, 4>> bounds_;  ///< per face: bounding-sphere centre and radius
    std::vector<std::array<std::uint32_t, 3>> face_edges_;  ///< edge ids of (v0v1, v1v2, v2v0)
    std::vector<std::array<std::uint32_t, 2>> edges_;       ///< end vertices, a < b
};

}  // namespace crownprep::geo
