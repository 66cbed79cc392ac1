#include "geometry/axis/long_axis.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <string>

namespace crownprep::geo {

Result<Axis> fit_line(const std::vector<Eigen::Vector3d>& points, const std::vector<double>& weights) {
    if (points.size() < 2) return make_error(ErrorCode::InvalidInput, "fit_line: fewer than 2 points");
    Eigen::Vector3d mean = Eigen::Vector3d::Zero();
    double wsum = 0.0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const double w = weights.empty() ? 1.0 : weights[i];
        mean += w * points[i];
        wsum += w;
    }
    if (!(wsum > 0.0)) return make_error(ErrorCode::InvalidInput, "fit_line: the weights sum to zero");
    mean /= wsum;
    Eigen::Matrix3d cov = Eigen::Matrix3d::Zero();
    for (std::size_t i = 0; i < points.size(); ++i) {
        const double w = weights.empty() ? 1.0 : weights[i];
        const Eigen::Vector3d d = points[i] - mean;
        cov += w * d * d.transpose();
    }
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(cov);
    if (!(es.eigenvalues()[2] > 0.0)) return make_error(ErrorCode::InvalidInput, "fit_line: the points coincide");
    Axis a;
    a.origin = mean;
    a.direction = es.eigenvectors().col(2).normalized();
    return a;
}

Result<AxisResult> long_axis_from_geodesics(const TriMesh& tooth, const Eigen::Vector3d& origin,
                                            const AxisOptions& options) {
    const MeshArrays arrays = to_arrays(tooth);
    if (arrays.num_triangles() == 0) return make_error(ErrorCode::InvalidInput, "long axis: the mesh is empty");
    auto heat = HeatGeodesics::create(arrays, options.heat);
    if (!heat) return heat.error();
    return long_axis_from_geodesics(*heat, arrays, origin, options);
}

Result<AxisResult> long_axis_from_geodesics(const HeatGeodesics& heat, const MeshArrays& m,
                                            const Eigen::Vector3d& origin, const AxisOptions& options) {
    if (options.layers < 2) return make_error(ErrorCode::InvalidInput, "long axis: layers must be >= 2");
    if (static_cast<std::size_t>(heat.num_vertices()) != m.num_vertices())
        return make_error(ErrorCode::InvalidInput, "long axis: the heat operator was built for another mesh");
    auto dist = heat.distance_from_point(origin);
    if (!dist) return make_error(dist.error().code, "long axis: " + dist.error().message);
    const Eigen::VectorXd& d = *dist;
    double dmax = 0.0;
    for (Eigen::Index i = 0; i < d.size(); ++i)
        if (std::isfinite(d[i])) dmax = std::max(dmax, d[i]);
    if (!(dmax > 0.0)) return make_error(ErrorCode::InvalidInput, "long axis: all geodesic distances are zero");
    const int nl = options.layers;
    std::vector<Eigen::Vector3d> sum(static_cast<std::size_t>(nl), Eigen::Vector3d::Zero());
    std::vector<double> area(static_cast<std::size_t>(nl), 0.0);
    const Eigen::VectorXd& mass = heat.vertex_areas();
    for (Eigen::Index i = 0; i < d.size(); ++i) {
        if (!std::isfinite(d[i])) continue;  // other components
        const int layer = std::min(nl - 1, static_cast<int>(d[i] / dmax * nl));
        sum[static_cast<std::size_t>(layer)] += mass[i] * m.positions[static_cast<std::size_t>(i)];
        area[static_cast<std::size_t>(layer)] += mass[i];
    }
    AxisResult r;
    const int first = std::clamp(options.first_layer, 0, nl - 1);
    const int last = std::clamp(options.last_layer < 0 ? nl - 1 : options.last_layer, first, nl - 1);
    std::vector<Eigen::Vector3d> fit_points;
    for (int l = 0; l < nl; ++l) {
        if (!(area[static_cast<std::size_t>(l)] > 0.0)) continue;
        const Eigen::Vector3d c = sum[static_cast<std::size_t>(l)] / area[static_cast<std::size_t>(l)];
        r.layer_centres.push_back(c);
        r.layer_areas_mm2.push_back(area[static_cast<std::size_t>(l)]);
        if (l >= first && l <= last) fit_points.push_back(c);
    }
    if (fit_points.size() < 2)
        return make_error(ErrorCode::InvalidInput, "long axis: fewer than 2 non-empty layers to fit a line through");
    auto line = fit_line(fit_points);
    if (!line) return make_error(line.error().code, "long axis: " + line.error().message);
    r.origin = line->origin;
    r.direction = line->direction;
    if ((origin - r.origin).dot(r.direction) < 0.0) r.direction = -r.direction;
    double ss = 0.0;
    for (const auto& c : fit_points) {
        const Eigen::Vector3d v = c - r.origin;
        ss += (v - v.dot(r.direction) * r.direction).squaredNorm();
    }
    r.rms_mm = std::sqrt(ss / static_cast<double>(fit_points.size()));
    return r;
}

Result<Axis> axis_from_shoulder_margin(const std::vector<Eigen::Vector3d>& loop,
                                       const std::optional<Eigen::Vector3d>& hint, bool hint_is_direction) {
    if (loop.size() < 3)
        return make_error(ErrorCode::InvalidInput, "shoulder axis: the margin loop has fewer than 3 points");
    Eigen::Vector3d c = Eigen::Vector3d::Zero();
    for (std::size_t i = 0; i < loop.size(); ++i) {
        if (!loop[i].allFinite())
            return make_error(ErrorCode::InvalidInput, "shoulder axis: loop point " + std::to_string(i) + " is not finite");
        c += loop[i];
    }
    c /= static_cast<double>(loop.size());
    Eigen::Vector3d a = Eigen::Vector3d::Zero();
    double len = 0.0;
    for (std::size_t i = 0; i < loop.size(); ++i) {
        const Eigen::Vector3d& p = loop[i];
        const Eigen::Vector3d& q = loop[(i + 1) % loop.size()];
        a += 0.5 * (p - c).cross(q - c);
        len += (q - p).norm();
    }
    if (!(a.norm() > 1e-12 * len * len))
        return make_error(ErrorCode::InvalidInput, "shoulder axis: the loop encloses no area (degenerate or folded)");
    Axis axis;
    axis.origin = c;
    axis.direction = a.normalized();
    if (hint) {
        const Eigen::Vector3d toward = hint_is_direction ? *hint : Eigen::Vector3d(*hint - c);
        if (toward.dot(axis.direction) < 0.0) axis.direction = -axis.direction;
    }
    return axis;
}

}  // namespace crownprep::geo
