#pragma once
// Connected components of a mesh as separate meshes (the outer surface of a segmented tooth and
// its pulp cavity, neighbouring teeth in an arch), and the signed volume of a closed surface.

#include <vector>

#include "geometry/core/mesh.h"

namespace crownprep::geo {

/// The face sets connected through shared edges, each as its own mesh (compact vertices),
/// largest |signed volume| first (open components: by face count, after the closed ones' order
/// by volume would not apply, they sort by area). Deleted faces are skipped.
std::vector<TriMesh> split_components(const TriMesh& mesh);

/// Σ over faces of (a · (b × c)) / 6, mm³: the enclosed volume of a closed, outward-oriented
/// surface (negative when it faces inward, e.g. the wall of a cavity seen from the solid).
double signed_volume(const TriMesh& mesh);

/// Reverses every face (the normals then point the other way).
TriMesh flipped(const TriMesh& mesh);

}  // namespace crownprep::geo
