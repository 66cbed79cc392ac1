#pragma once
// Area-weighted vertex normals from flat arrays (used where a const mesh must not be touched, or
// where positions change per iteration: ICP, fusion).

#include <Eigen/Core>
#include <Eigen/Geometry>

#include <array>
#include <cstdint>
#include <vector>

#include "geometry/core/mesh.h"

namespace crownprep::geo {

/// Unit normal per vertex: the sum of the incident faces' (un-normalised, i.e. area-weighted) cross
/// products, normalised. Isolated vertices and vertices whose faces cancel get (0, 0, 0).
/// \param positions #V by 3, mm   \param triangles #F index triples into positions (in range)
std::vector<Eigen::Vector3d> area_weighted_vertex_normals(
    const std::vector<Eigen::Vector3d>& positions, const std::vector<std::array<std::uint32_t, 3>>& triangles);

/// Unit normal per triangle ((0, 0, 0) for a degenerate triangle).
std::vector<Eigen::Vector3d> triangle_normals(const std::vector<Eigen::Vector3d>& positions,
                                              const std::vector<std::array<std::uint32_t, 3>>& triangles);

/// Vertex positions and faces of `mesh` indexed by OpenMesh handle index (deleted faces skipped,
/// deleted vertices kept in place so that handle indices stay valid).
MeshArrays handle_indexed_arrays(const TriMesh& mesh);

}  // namespace crownprep::geo
