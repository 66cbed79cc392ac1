#pragma once
// Procedural shapes with known geometry: markers in the renderer, fixtures in tests, benchmarks.

#include "geometry/core/mesh.h"

namespace crownprep::geo {

/// Icosphere of `radius_mm` centred at the origin: the icosahedron subdivided `level` times, every
/// vertex on the sphere. 20·4^level triangles, outward-oriented, closed. \pre 0 <= level <= 10.
MeshArrays make_icosphere(int level, double radius_mm = 1.0);

}  // namespace crownprep::geo
