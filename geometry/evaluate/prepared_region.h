#pragma once
// The prepared region of a preparation: which part of the prepared mesh the preparation changed
// (farther than a tolerance from the original surface), and the border of the untouched part,
// which is the outer margin of the shoulder.

#include <Eigen/Core>

#include <vector>

#include "geometry/core/mesh.h"
#include "geometry/core/result.h"

namespace crownprep::geo {

class TriangleBvh;

struct PreparedRegion {
    std::vector<double> distance_mm;  ///< per vertex of `after`: distance to the original surface
    double tolerance_mm = 0.0;        ///< threshold used (given, or estimated from the noise)
    std::vector<char> changed;        ///< per vertex: distance_mm > tolerance_mm
    std::vector<char> prepared_face;  ///< per face: in the largest connected changed region
    /// Border loops of the prepared faces (vertex indices of `after`, in order; the prepared side
    /// on the left of the walk), longest first. The first is the outer margin.
    std::vector<std::vector<int>> border_loops;
    std::vector<double> border_lengths_mm;  ///< same order
    double prepared_area_mm2 = 0.0;
    double unchanged_area_mm2 = 0.0;  ///< faces whose three corners are unchanged
    Eigen::Vector3d prepared_centroid =
        Eigen::Vector3d::Zero();  ///< area centroid of the prepared faces
};

/// Estimated unchanged-surface tolerance from the distances of the prepared mesh's vertices to the
/// original: 5 σ of the noise, σ ≈ median(d | d < 0.1 mm) / 0.6745 (a half-normal's median),
/// clamped to [0.01, 0.1] mm. An exact copy of the root gives 0.01 mm; a scan with 10 µm noise 0.05
/// mm.
double estimate_unchanged_tolerance(const std::vector<double>& distance_mm);

/// Distances of every vertex of `after` to the surface in `original` (closest point), on
/// `threads` threads. #V of to_arrays(after).
std::vector<double> distances_to_surface(const MeshArrays& after, const TriangleBvh& original,
                                         int threads = 1);

/// Classifies `after` against the original surface (distances precomputed by
/// distances_to_surface) and finds the border of the largest connected changed region.
/// `tolerance_mm` ≤ 0 estimates it (estimate_unchanged_tolerance).
/// Errors: InvalidInput (sizes differ; nothing changed: after equals before; nothing unchanged or
/// under 1 % of the area: the meshes are not the same tooth in the same frame; the changed region
/// has no border).
[[nodiscard]] Result<PreparedRegion> find_prepared_region(const TriMesh& after,
                                                          std::vector<double> distance_mm,
                                                          double tolerance_mm = 0.0);

}  // namespace crownprep::geo
