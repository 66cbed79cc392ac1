#pragma once
// MeshInfo: the summary `crownprep info` prints and the import dialog shows (counts, topology,
// size, area, volume).

#include <cstddef>
#include <optional>

#include "geometry/core/mesh.h"

namespace crownprep::geo {

struct MeshInfo {
    std::size_t vertices = 0;  ///< non-deleted vertices (isolated ones included)
    std::size_t faces = 0;
    std::size_t edges = 0;
    BoundingBox box;      ///< mm
    bool closed = false;  ///< at least one face and no boundary edge
    std::size_t boundary_edges = 0;
    std::size_t boundary_loops =
        0;  ///< closed boundary walks (a figure-eight through a bowtie vertex is one)
    std::size_t components = 0;  ///< face sets connected through shared edges
    std::size_t nonmanifold_edges =
        0;  ///< always 0 in an OpenMesh TriMesh: build_trimesh drops them (see its Report)
    std::size_t nonmanifold_vertices = 0;  ///< vertices whose faces form more than one fan (bowtie)
    std::size_t degenerate_faces = 0;  ///< area ≤ 1e-12 · (longest edge)², or a repeated vertex
    int euler_characteristic = 0;      ///< V − E + F
    double area_mm2 = 0.0;
    std::optional<double> volume_mm3;  ///< signed (positive when outward), only when closed
    double mean_edge_mm = 0.0;
};

/// Counts, topology and measures of a mesh in one pass over its elements; O(V + E + F).
/// Deleted elements (before garbage_collection) are skipped. An empty mesh gives zeros.
MeshInfo analyze_mesh(const TriMesh& mesh);

}  // namespace crownprep::geo
