#pragma once
// Closed polylines that lie on a surface: uniform resampling, Laplacian smoothing with re-projection
// onto the surface, and a self-crossing test. Shared by the margin tracer and the margin proposal.

#include <Eigen/Core>

#include <vector>

#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

/// Length (mm) of the closed polyline (last point joined to the first).
double closed_polyline_length(const std::vector<Eigen::Vector3d>& loop);

/// Resamples a closed polyline (#P points, mm) at uniform arc-length spacing close to `spacing_mm`
/// (the count is rounded so the spacing is exact along the polyline, at least 3 points).
std::vector<Eigen::Vector3d> resample_closed(const std::vector<Eigen::Vector3d>& loop, double spacing_mm);

/// `iterations` rounds of p_i += λ((p_{i-1} + p_{i+1})/2 - p_i) on a closed polyline, each followed
/// by projecting every point to its closest surface point, so that the result lies on the surface.
void smooth_on_surface(std::vector<Eigen::Vector3d>& loop, const TriangleBvh& surface, int iterations,
                       double lambda = 0.5);

/// Projects every point to its closest surface point.
void project_on_surface(std::vector<Eigen::Vector3d>& loop, const TriangleBvh& surface);

/// True when the closed polyline crosses itself, tested in the plane normal to its vector area
/// (the best-fit plane of a margin loop). Sets `first`/`second` to the indices of two crossing
/// segments (segment i joins point i to point i+1).
bool closed_polyline_self_crosses(const std::vector<Eigen::Vector3d>& loop, int* first = nullptr,
                                  int* second = nullptr);

/// Vector area ½ Σ (p_i - c) × (p_{i+1} - c) of the closed polyline about its centroid c (mm²);
/// its direction is the normal of the loop's best-fit plane (right-hand rule).
Eigen::Vector3d closed_polyline_vector_area(const std::vector<Eigen::Vector3d>& loop);

}  // namespace crownprep::geo
