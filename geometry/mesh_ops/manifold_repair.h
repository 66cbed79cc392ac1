#pragma once
// Repairs of a triangle soup that a lattice surface (marching cubes over a voxel or dexel model)
// needs before it is a closed mesh: sheets that touch at one vertex, and detached specks.

#include <cstddef>

#include "geometry/core/mesh.h"

namespace crownprep::geo {

/// Gives each fan of triangles around a vertex (triangles joined through edges at that vertex)
/// its own copy of the vertex. Marching cubes puts one vertex on a lattice edge for all four
/// cells around it; where two of them hold separate sheets (a saddle, two grooves that meet at a
/// corner) the vertex is shared by two fans, which OpenMesh refuses ("complex vertex") by
/// dropping faces and so opening holes. Split, each sheet is manifold there and nothing is
/// dropped. An edge of more than two faces (two sheets along one lattice edge) joins its faces
/// in pairs of opposite direction, so the sheets also come apart at its ends. Returns the
/// number of copies added (positions are appended). With `separation_mm` > 0 every copy (and
/// the vertex kept) moves that far into its own fan, so a format that welds vertices by position
/// (STL) does not join them again.
std::size_t split_nonmanifold_vertices(MeshArrays& soup, double separation_mm = 0.0);

/// What keep_large_components dropped.
struct ComponentDrop {
    std::size_t components = 0;       ///< components before
    std::size_t dropped = 0;          ///< components removed
    double dropped_volume_mm3 = 0.0;  ///< their |enclosed volume| together
};

/// Keeps the vertex-connected components whose |enclosed volume| is at least `min_fraction` of
/// the largest one's (every component when min_fraction <= 0); vertices left unused are removed.
/// Meant for a closed lattice surface, after split_nonmanifold_vertices (so components that
/// only touch at a point are apart).
ComponentDrop keep_large_components(MeshArrays& soup, double min_fraction);

}  // namespace crownprep::geo
