#pragma once
// Distances to polylines: how far a traced margin lies from a reference one.

#include <Eigen/Core>

#include <vector>

namespace crownprep::geo {

/// Distance (mm) from `p` to the closed polyline `loop` (the last point joins the first);
/// infinity for an empty loop.
double distance_to_closed_polyline(const Eigen::Vector3d& p,
                                   const std::vector<Eigen::Vector3d>& loop);

struct PolylineDeviation {
    double mean_mm = 0, max_mm = 0;
};
/// Mean and max over the points of `points` of their distance to the closed polyline `loop`.
PolylineDeviation deviation_from_closed_polyline(const std::vector<Eigen::Vector3d>& points,
                                                 const std::vector<Eigen::Vector3d>& loop);

}  // namespace crownprep::geo
