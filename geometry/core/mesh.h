#pragma once
// The editing mesh (OpenMesh TriMesh, double precision, millimetres) and the flat arrays that hot
// loops and GPU upload use, with checked conversions between them.

#include <OpenMesh/Core/Mesh/TriMesh_ArrayKernelT.hh>

#include <Eigen/Core>

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/core/report.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

struct MeshTraits : public OpenMesh::DefaultTraits {
    using Point = OpenMesh::Vec3d;
    using Normal = OpenMesh::Vec3d;
    VertexAttributes(OpenMesh::Attributes::Normal | OpenMesh::Attributes::Status);
    FaceAttributes(OpenMesh::Attributes::Normal | OpenMesh::Attributes::Status);
    EdgeAttributes(OpenMesh::Attributes::Status);
    HalfedgeAttributes(OpenMesh::Attributes::PrevHalfedge);
};

/// Triangle mesh in millimetres. Vertex and face normals are allocated; call
/// `mesh.update_normals()` after moving vertices.
using TriMesh = OpenMesh::TriMesh_ArrayKernelT<MeshTraits>;

/// Indexed triangle soup: #V positions (mm) and #F index triples into them.
struct MeshArrays {
    std::vector<Eigen::Vector3d> positions;
    std::vector<std::array<std::uint32_t, 3>> triangles;

    std::size_t num_vertices() const { return positions.size(); }
    std::size_t num_triangles() const { return triangles.size(); }
};

/// What happened while turning a soup into a TriMesh.
struct MeshBuildStats {
    std::size_t degenerate_faces_dropped = 0;  ///< faces with a repeated vertex index
    std::size_t nonmanifold_faces_dropped =
        0;  ///< faces OpenMesh's add_face refused (complex edge/vertex)
};

/// Builds a TriMesh from a soup, counting what OpenMesh refuses instead of losing it silently.
/// Faces that repeat a vertex are dropped; faces that would create a non-manifold edge or vertex
/// are dropped. Both are counted in `stats` and reported in `report` when non-zero.
/// \pre every index < positions.size() (checked: InvalidInput otherwise, naming the face).
/// Errors: InvalidInput (index out of range, non-finite coordinate).
[[nodiscard]] Result<TriMesh> build_trimesh(const MeshArrays& soup, Report* report = nullptr,
                                            MeshBuildStats* stats = nullptr);

/// Flattens a TriMesh (skipping deleted elements) into a soup with compact indices.
MeshArrays to_arrays(const TriMesh& mesh);

/// Appends `from`'s vertices and triangles to `to` (its indices shifted past `to`'s vertices): one
/// soup of several parts, nothing welded.
void append(MeshArrays& to, const MeshArrays& from);

inline Eigen::Vector3d to_eigen(const OpenMesh::Vec3d& p) {
    return {p[0], p[1], p[2]};
}
inline OpenMesh::Vec3d to_point(const Eigen::Vector3d& p) {
    return {p.x(), p.y(), p.z()};
}

/// Axis-aligned bounding box in mm; `empty()` when no point was added.
struct BoundingBox {
    Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
    void extend(const Eigen::Vector3d& p) {
        min = min.cwiseMin(p);
        max = max.cwiseMax(p);
    }
    void extend(const BoundingBox& b) {
        min = min.cwiseMin(b.min);
        max = max.cwiseMax(b.max);
    }
    bool empty() const { return !(min.x() <= max.x()); }
    Eigen::Vector3d size() const {
        return empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(max - min);
    }
    Eigen::Vector3d center() const {
        return empty() ? Eigen::Vector3d::Zero() : Eigen::Vector3d(0.5 * (min + max));
    }
};

BoundingBox bounding_box(const TriMesh& mesh);

}  // namespace crownprep::geo
