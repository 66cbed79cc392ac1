#include "geometry/axis/long_axis_iterative.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>

#include "geometry/evaluate/mesh_slicer.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

namespace {

/// The largest closed loop of the cut {x : d·x = h}: its area (mm²) and centroid, or area 0.
struct Section {
    double area_mm2 = 0.0;
    Eigen::Vector3d centroid = Eigen::Vector3d::Zero();
};

Section largest_section(const MeshSlicer& slicer, const Eigen::Vector3d& d, double h) {
    const Eigen::Vector3d u = d.unitOrthogonal(), v = d.cross(u);
    Section best;
    for (const SlicePolyline& loop : slicer.slice(d, h)) {
        if (!loop.closed || loop.points.size() < 3) continue;
        // Shoelace area and centroid in the plane's (u, v) coordinates.
        double twice_area = 0.0;
        Eigen::Vector2d moment = Eigen::Vector2d::Zero();
        const std::size_t n = loop.points.size();
        for (std::size_t i = 0; i < n; ++i) {
            const Eigen::Vector3d& p = loop.points[i].position;
            const Eigen::Vector3d& q = loop.points[(i + 1) % n].position;
            const Eigen::Vector2d a(p.dot(u), p.dot(v)), b(q.dot(u), q.dot(v));
            const double cross = a.x() * b.y() - b.x() * a.y();
            twice_area += cross;
            moment += (a + b) * cross;
        }
        const double area = 0.5 * std::abs(twice_area);
        if (!(area > best.area_mm2)) continue;
        const Eigen::Vector2d c = moment / (3.0 * twice_area);
        best = {area, c.x() * u + c.y() * v + h * d};
    }
    return best;
}

/// The crown's centre across direction d: the centroid of the widest cross-section in the
/// occlusal half of the tooth (a molar's crown at its height of contour; below it the trunk
/// narrows and the roots split). Scanned every 1/100 of the length, then refined to 1/1000.
std::optional<Eigen::Vector3d> crown_centre(const MeshSlicer& slicer, const MeshArrays& mesh,
                                            const Eigen::Vector3d& d) {
    double lo = 1e300, hi = -1e300;
    for (const auto& p : mesh.positions) {
        lo = std::min(lo, p.dot(d));
        hi = std::max(hi, p.dot(d));
    }
    const double length = hi - lo;
    if (!(length > 0.0)) return std::nullopt;
    Section best;
    double best_h = 0.0;
    const double coarse = length / 100.0;
    for (double h = hi - 0.5 * coarse; h > lo + 0.5 * length; h -= coarse) {
        const Section s = largest_section(slicer, d, h);
        if (s.area_mm2 > best.area_mm2) best = s, best_h = h;
    }
    if (!(best.area_mm2 > 0.0)) return std::nullopt;
    const double around = best_h;
    for (int k = -10; k <= 10; ++k) {
        const double h = around + 0.1 * coarse * k;
        const Section s = largest_section(slicer, d, h);
        if (s.area_mm2 > best.area_mm2) best = s;
    }
    return best.centroid;
}

}  // namespace

struct IterativeLongAxis::Impl {
    MeshArrays mesh;
    std::optional<HeatGeodesics> heat;
    std::optional<TriangleBvh> bvh;
    MeshSlicer slicer;
    IterativeAxisOptions options;
    double size = 0.0;  // bounding-box diagonal, mm
};

IterativeLongAxis::IterativeLongAxis() : impl_(std::make_unique<Impl>()) {}
IterativeLongAxis::IterativeLongAxis(IterativeLongAxis&&) noexcept = default;
IterativeLongAxis& IterativeLongAxis::operator=(IterativeLongAxis&&) noexcept = default;
IterativeLongAxis::~IterativeLongAxis() = default;

const HeatGeodesics& IterativeLongAxis::heat() const {
    return *impl_->heat;
}

Result<IterativeLongAxis> IterativeLongAxis::create(const TriMesh& tooth,
                                                    const IterativeAxisOptions& options) {
    if (options.max_iterations < 0 || !(options.tolerance_rad > 0.0) ||
        !(options.tolerance_mm > 0.0) || options.axis.layers < 2 ||
        !(options.fit_fraction > 0.0 && options.fit_fraction <= 1.0))
        return make_error(ErrorCode::InvalidInput,
                          "iterative long axis: options out of range (need max_iterations >= 0, "
                          "positive tolerances, layers >= 2, fit_fraction in (0, 1])");
    IterativeLongAxis r;
    Impl& im = *r.impl_;
    im.options = options;
    // The occlusal fit_fraction of the layers, at least two.
    const int layers = options.axis.layers;
    im.options.axis.first_layer = 0;
    im.options.axis.last_layer = std::clamp(
        static_cast<int>(std::ceil(options.fit_fraction * layers - 1e-9)) - 1, 1, layers - 1);
    im.mesh = to_arrays(tooth);
    if (im.mesh.num_triangles() == 0)
        return make_error(ErrorCode::InvalidInput, "iterative long axis: the mesh is empty");
    // Each geodesic layer needs a ring of faces; a handful of triangles (a test file, a single
    // facet) would give a "line" through two or three centroids and look like an answer.
    if (im.mesh.num_triangles() < 10 * std::size_t(layers))
        return make_error(ErrorCode::InvalidInput,
                          "iterative long axis: the mesh has " +
                              std::to_string(im.mesh.num_triangles()) + " triangles, too few for " +
                              std::to_string(layers) +
                              " geodesic layers (at least 10 per layer; a tooth surface has "
                              "thousands)");
    Eigen::Vector3d lo = Eigen::Vector3d::Constant(1e300), hi = -lo;
    for (std::size_t i = 0; i < im.mesh.num_vertices(); ++i) {
        if (!im.mesh.positions[i].allFinite())
            return make_error(ErrorCode::InvalidInput, "iterative long axis: vertex " +
                                                           std::to_string(i) + " is not finite");
        lo = lo.cwiseMin(im.mesh.positions[i]);
        hi = hi.cwiseMax(im.mesh.positions[i]);
    }
    im.size = (hi - lo).norm();
    auto heat = HeatGeodesics::create(im.mesh, options.axis.heat);
    if (!heat) return heat.error();
    im.heat.emplace(std::move(*heat));
    im.bvh.emplace(im.mesh);
    im.slicer = MeshSlicer(im.mesh);
    return r;
}

Result<IterativeAxisResult> IterativeLongAxis::solve(const Eigen::Vector3d& pick) const {
    const Impl& im = *impl_;
    if (!pick.allFinite())
        return make_error(ErrorCode::InvalidInput, "iterative long axis: the pick is not finite");
    IterativeAxisResult out;
    Eigen::Vector3d origin = pick;
    for (int it = 0;; ++it) {
        // The first fit, from wherever the user clicked, is the paper's (all layers): with the
        // origin far off the crown's centre (a cusp tip, a rim) the occlusal layers alone can
        // bunch on one side and give a line across the tooth; from the crown's centre on, the
        // occlusal fraction.
        AxisOptions axis_options = im.options.axis;
        if (it == 0) axis_options.last_layer = -1;
        auto fit = long_axis_from_geodesics(*im.heat, im.mesh, origin, axis_options);
        if (!fit) return fit.error();
        out.origins.push_back(origin);
        out.directions.push_back(fit->direction);
        const bool turned_little =
            it > 0 &&
            std::acos(std::clamp(fit->direction.dot(out.directions[out.directions.size() - 2]),
                                 -1.0, 1.0)) < im.options.tolerance_rad;
        out.axis = std::move(*fit);
        out.iterations = it;
        // The new origin: where the line through the crown's centre along the fitted direction
        // leaves the surface occlusally (the last hit, even where the ray crosses a fissure wall
        // on its way). Without a closed cross-section (an open mesh), the fitted line's own exit.
        const auto centre = crown_centre(im.slicer, im.mesh, out.axis.direction);
        const Eigen::Vector3d through = centre ? *centre : out.axis.origin;
        out.crown_centre =
            centre ? *centre : Eigen::Vector3d::Constant(std::numeric_limits<double>::quiet_NaN());
        const Eigen::Vector3d from = through - im.size * out.axis.direction;
        std::optional<RayHit> exit;
        double t0 = 0.0;
        while (auto h = im.bvh->intersect(from + t0 * out.axis.direction, out.axis.direction)) {
            exit = *h;
            exit->t += t0;
            t0 = exit->t + 1e-6 * im.size;
            if (t0 > 3.0 * im.size) break;
        }
        if (!exit || (exit->point - through).dot(out.axis.direction) <= 0.0) {
            // No occlusal exit (an open or holed mesh, a crown scan without its root): the
            // first fit is the paper's axis from the pick, and a later one improved on it from
            // the last exit; either way the origin stays where it was and the iteration stops.
            out.origin = origin;
            break;
        }
        const double moved = (exit->point - origin).norm();
        origin = exit->point;
        out.origin = origin;
        if (turned_little && moved < im.options.tolerance_mm) {
            out.converged = true;
            break;
        }
        if (it >= im.options.max_iterations) break;
    }
    return out;
}

Result<IterativeAxisResult> long_axis_iterative(const TriMesh& tooth, const Eigen::Vector3d& pick,
                                                const IterativeAxisOptions& options) {
    auto r = IterativeLongAxis::create(tooth, options);
    if (!r) return r.error();
    return r->solve(pick);
}

}  // namespace crownprep::geo
