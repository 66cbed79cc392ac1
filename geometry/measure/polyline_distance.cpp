#include "geometry/measure/polyline_distance.h"

#include <algorithm>
#include <limits>

namespace crownprep::geo {

double distance_to_closed_polyline(const Eigen::Vector3d& p,
                                   const std::vector<Eigen::Vector3d>& loop) {
    double best = std::numeric_limits<double>::infinity();
    for (std::size_t i = 0; i < loop.size(); ++i) {
        const Eigen::Vector3d& a = loop[i];
        const Eigen::Vector3d ab = loop[(i + 1) % loop.size()] - a;
        const double t = std::clamp((p - a).dot(ab) / std::max(ab.squaredNorm(), 1e-30), 0.0, 1.0);
        best = std::min(best, (a + t * ab - p).norm());
    }
    return best;
}

PolylineDeviation deviation_from_closed_polyline(const std::vector<Eigen::Vector3d>& points,
                                                 const std::vector<Eigen::Vector3d>& loop) {
    PolylineDeviation d;
    if (points.empty()) return d;
    double sum = 0;
    for (const auto& p : points) {
        const double e = distance_to_closed_polyline(p, loop);
        sum += e;
        d.max_mm = std::max(d.max_mm, e);
    }
    d.mean_mm = sum / static_cast<double>(points.size());
    return d;
}

}  // namespace crownprep::geo
