#pragma once
// Internal to geometry/sample: watertight polygonisation of an implicit function and the
// level-set cut of a triangle soup, used by make_molar and make_scan.

#include <Eigen/Geometry>

#include <cstdint>
#include <functional>
#include <vector>

#include "geometry/core/mesh.h"

namespace crownprep::geo::detail {

using ImplicitFn = std::function<double(const Eigen::Vector3d&)>;

/// Zero set of `f` (< 0 inside) inside `box`, by marching tetrahedra on a grid of `cell_mm`
/// (Kuhn subdivision: conforming, so the surface is closed and 2-manifold when f > 0 on the box
/// faces), welded, outward oriented, then `relax_iterations` rounds of tangential smoothing with
/// Newton projection back onto f = 0 (better triangles, vertices on the exact surface).
/// Returns an empty soup when `cancel()` (polled between phases and slabs) says stop.
MeshArrays polygonize(const ImplicitFn& f, const Eigen::AlignedBox3d& box, double cell_mm,
                      int relax_iterations, const std::function<bool()>& cancel = {});

/// Moves p onto f = 0 by Newton steps along the numerical gradient.
Eigen::Vector3d project_to_zero_set(const ImplicitFn& f, Eigen::Vector3d p, int steps = 3);

/// The part of `mesh` where g > 0, triangles cut exactly along the linear zero crossing of the
/// per-vertex values g (cut points are welded per edge, so the result stays manifold).
MeshArrays cut_positive(const MeshArrays& mesh, const std::vector<double>& g);

/// Boundary loops of an open soup as vertex-index cycles, directed as the faces use their
/// boundary edges, longest first.
std::vector<std::vector<std::uint32_t>> boundary_loops(const MeshArrays& mesh);

}  // namespace crownprep::geo::detail
