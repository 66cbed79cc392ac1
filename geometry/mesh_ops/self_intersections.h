#pragma once
// Self-intersections of a triangle mesh: pairs of triangles whose closed point sets meet other
// than where the mesh connects them (a shared vertex, or a shared edge). A BVH over the
// triangles' bounding boxes finds the candidate pairs; exact-in-double predicates decide.
// Used to check a prepared tooth, and any mesh an algorithm builds, before it leaves the app.

#include <array>
#include <cstdint>
#include <utility>
#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

struct SelfIntersectionOptions {
    /// Stop collecting pairs after this many (counting goes on).
    std::size_t max_pairs = 100;
    /// Triangles that may not meet but come closer than this (mm) count as intersecting (a
    /// conservative check: a vertex touching a face counts); 0 counts exact contacts only.
    double tolerance_mm = 1e-9;
};

struct SelfIntersectionReport {
    std::size_t intersecting_pairs = 0;                          ///< all pairs found
    std::vector<std::pair<std::uint32_t, std::uint32_t>> pairs;  ///< the first max_pairs (i < j)
    std::size_t degenerate_triangles = 0;  ///< zero-area triangles (skipped: they cannot be judged)
    bool empty() const { return intersecting_pairs == 0; }
};

/// All pairs of triangles of `mesh` (#F index triples into #V positions, mm) that intersect.
/// Triangles that share one vertex may meet only at it; triangles that share an edge may meet
/// only along it (coplanar ones folded onto each other across the edge do intersect); triangles
/// that share no vertex may not meet at all (so duplicate vertices at one position count).
/// O(F log F) for a mesh without intersections.
/// Errors: InvalidInput (an index out of range, a non-finite coordinate).
[[nodiscard]] Result<SelfIntersectionReport> find_self_intersections(
    const MeshArrays& mesh, const SelfIntersectionOptions& options = {});

/// Whether two triangles intersect (same rules as above, with shared vertices found by index).
/// `a` and `b` are index triples into `positions`.
bool triangles_intersect(const std::vector<Eigen::Vector3d>& positions,
                         const std::array<std::uint32_t, 3>& a,
                         const std::array<std::uint32_t, 3>& b, double tolerance_mm = 1e-9);

}  // namespace crownprep::geo
