#include "geometry/axis/long_axis_iterative.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

struct IterativeLongAxis::Impl {
    MeshArrays mesh;
    std::optional<HeatGeodesics> heat;
    std::optional<TriangleBvh> bvh;
    IterativeAxisOptions options;
    double size = 0.0;  // bounding-box diagonal, mm
};

IterativeLongAxis::IterativeLongAxis() : impl_(std::make_unique<Impl>()) {}
IterativeLongAxis::IterativeLongAxis(IterativeLongAxis&&) noexcept = default;
IterativeLongAxis& IterativeLongAxis::operator=(IterativeLongAxis&&) noexcept = default;
IterativeLongAxis::~IterativeLongAxis() = default;

const HeatGeodesics& IterativeLongAxis::heat() const { return *impl_->heat; }

Result<IterativeLongAxis> IterativeLongAxis::create(const TriMesh& tooth,
                                                    const IterativeAxisOptions& options) {
    if (options.max_iterations < 0 || !(options.tolerance_rad > 0.0) ||
        !(options.tolerance_mm > 0.0) || options.axis.layers < 2)
        return make_error(ErrorCode::InvalidInput,
                          "iterative long axis: options out of range (need max_iterations >= 0, "
                          "positive tolerances, layers >= 2)");
    IterativeLongAxis r;
    Impl& im = *r.impl_;
    im.options = options;
    im.mesh = to_arrays(tooth);
    if (im.mesh.num_triangles() == 0)
        return make_error(ErrorCode::InvalidInput, "iterative long axis: the mesh is empty");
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
    return r;
}

Result<IterativeAxisResult> IterativeLongAxis::solve(const Eigen::Vector3d& pick) const {
    const Impl& im = *impl_;
    if (!pick.allFinite())
        return make_error(ErrorCode::InvalidInput, "iterative long axis: the pick is not finite");
    IterativeAxisResult out;
    Eigen::Vector3d origin = pick;
    for (int it = 0;; ++it) {
        auto fit = long_axis_from_geodesics(*im.heat, im.mesh, origin, im.options.axis);
        if (!fit) return fit.error();
        out.origins.push_back(origin);
        out.directions.push_back(fit->direction);
        const bool turned_little =
            it > 0 &&
            std::acos(std::clamp(fit->direction.dot(out.directions[out.directions.size() - 2]),
                                 -1.0, 1.0)) < im.options.tolerance_rad;
        out.axis = std::move(*fit);
        out.iterations = it;
        // The occlusal exit: from the line's origin (the mean of the layer centres, inside the
        // tooth) along the direction; the last hit is the outer surface even where the ray
        // crosses a fissure wall on its way.
        const Eigen::Vector3d from = out.axis.origin - im.size * out.axis.direction;
        std::optional<RayHit> exit;
        double t0 = 0.0;
        while (auto h = im.bvh->intersect(from + t0 * out.axis.direction, out.axis.direction)) {
            exit = *h;
            exit->t += t0;
            t0 = exit->t + 1e-6 * im.size;
            if (t0 > 3.0 * im.size) break;
        }
        if (!exit || (exit->point - out.axis.origin).dot(out.axis.direction) <= 0.0)
            return make_error(
                ErrorCode::NotFound,
                "iterative long axis: the fitted axis does not leave the surface on the "
                "occlusal side (is the mesh closed?)");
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
