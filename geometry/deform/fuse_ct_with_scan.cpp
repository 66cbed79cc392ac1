#include "geometry/deform/fuse_ct_with_scan.h"

#include <algorithm>
#include <cmath>
#include <optional>
#include <string>

#include "geometry/registration/vertex_normals.h"
#include "geometry/spatial/bvh.h"
#include "geometry/spatial/kd_tree.h"

namespace crownprep::geo {

namespace {

std::vector<Eigen::Vector3d> boundary_points(const TriMesh& mesh) {
    std::vector<Eigen::Vector3d> pts;
    for (auto v : mesh.vertices())
        if (mesh.is_boundary(v)) pts.push_back(to_eigen(mesh.point(v)));
    return pts;
}

}  // namespace

Result<FusionResult> fuse_ct_with_scan(const TriMesh& ct, const TriMesh& scan, const FusionOptions& opt,
                                       const Progress& progress) {
    if (ct.n_vertices() == 0 || ct.n_faces() == 0)
        return make_error(ErrorCode::InvalidInput, "CT tooth mesh is empty; reconstruct or load it first");
    if (scan.n_faces() == 0) return make_error(ErrorCode::InvalidInput, "scan crown mesh has no faces");
    if (opt.iterations < 1 || !(opt.max_correspondence_mm > 0.0) || !(opt.transition_band_mm > 0.0) ||
        !(opt.boundary_margin_mm >= 0.0))
        return make_error(ErrorCode::InvalidInput,
                          "fusion options out of range: need iterations >= 1, max_correspondence_mm > 0, "
                          "transition_band_mm > 0, boundary_margin_mm >= 0");

    const MeshArrays ca = handle_indexed_arrays(ct);
    const MeshArrays sa = handle_indexed_arrays(scan);
    for (std::size_t i = 0; i < ca.positions.size(); ++i)
        if (!ca.positions[i].allFinite())
            return make_error(ErrorCode::InvalidInput, "CT vertex " + std::to_string(i) + " is not finite");
    const TriangleBvh bvh(sa);
    const std::vector<Eigen::Vector3d> scan_fn = triangle_normals(sa.positions, sa.triangles);
    const KdTree boundary(boundary_points(scan));
    const std::vector<Eigen::Vector3d> rest_fn = triangle_normals(ca.positions, ca.triangles);
    const auto nv = ca.positions.size();
    const double cos_max = std::cos(std::min(opt.max_normal_angle_rad, M_PI));

    FusionResult res;
    // Anchors from the input shape, once: they must not move however the crown deforms.
    std::vector<int> anchors;
    std::vector<char> is_anchor(nv, 0);
    for (auto v : ct.vertices()) {
        const auto i = static_cast<std::size_t>(v.idx());
        const auto cp = bvh.closest_point(ca.positions[i]);
        if (cp->distance > opt.transition_band_mm) { anchors.push_back(v.idx()); is_anchor[i] = 1; }
    }

    std::vector<Eigen::Vector3d> X = ca.positions;
    std::vector<int> constrained, prev_constrained;
    std::optional<LaplacianDeformer> deformer;
    double normal_sign = 1.0;
    for (int it = 0; it < opt.iterations; ++it) {
        if (progress.cancelled()) return make_error(ErrorCode::Cancelled, "fusion cancelled");
        const std::vector<Eigen::Vector3d> N = area_weighted_vertex_normals(X, ca.triangles);
        constrained.clear();
        std::vector<Eigen::Vector3d> targets;
        std::vector<double> cosines;
        std::size_t agree = 0, opposed = 0;
        for (auto v : ct.vertices()) {
            const auto i = static_cast<std::size_t>(v.idx());
            if (is_anchor[i]) continue;
            const auto cp = bvh.closest_point(X[i]);
            if (cp->distance >= opt.max_correspondence_mm) continue;
            if (!boundary.empty() && boundary.nearest(cp->point).distance_sq < opt.boundary_margin_mm * opt.boundary_margin_mm)
                continue;
            const double cs = normal_sign * N[i].dot(scan_fn[cp->triangle]);
            agree += cs >= cos_max;
            opposed += cs <= -cos_max;
            constrained.push_back(v.idx());
            targets.push_back(cp->point);
            cosines.push_back(cs);
        }
        if (it == 0 && opposed > agree) {
            // The scan crown is oriented inside-out relative to the CT tooth: compare flipped normals.
            normal_sign = -1.0;
            for (auto& cs : cosines) cs = -cs;
            res.report.warn("scan crown normals point the other way than the CT tooth's; compared flipped");
        }
        std::size_t k = 0;
        for (std::size_t j = 0; j < constrained.size(); ++j)
            if (cosines[j] >= cos_max) { constrained[k] = constrained[j]; targets[k] = targets[j]; ++k; }
        constrained.resize(k);
        targets.resize(k);
        if (constrained.empty())
            return make_error(ErrorCode::NotFound,
                              "no CT vertex lies within " + std::to_string(opt.max_correspondence_mm) +
                                  " mm of the scan crown with agreeing normals; check the registration transform");
        if (!deformer || constrained != prev_constrained) {
            auto d = LaplacianDeformer::create(ct, constrained, opt.laplacian, anchors);
            if (!d) return d.error();
            deformer.emplace(std::move(*d));
            ++res.factorizations;
            prev_constrained = constrained;
        }
        Eigen::MatrixX3d C(static_cast<Eigen::Index>(targets.size()), 3);
        for (std::size_t j = 0; j < targets.size(); ++j) C.row(static_cast<Eigen::Index>(j)) = targets[j].transpose();
        auto sol = deformer->solve(C);
        if (!sol) return sol.error();
        for (std::size_t i = 0; i < nv; ++i) X[i] = sol->row(static_cast<Eigen::Index>(i)).transpose();
        res.iterations = it + 1;
        progress.report(static_cast<double>(it + 1) / opt.iterations, "fusion");
    }

    // ---- result and checks ------------------------------------------------------------------
    res.mesh = ct;
    for (auto v : res.mesh.vertices()) res.mesh.set_point(v, to_point(X[static_cast<std::size_t>(v.idx())]));
    res.mesh.update_normals();
    res.constrained = constrained.size();
    res.anchored = anchors.size();
    res.free = nv - res.constrained - res.anchored;
    double sum = 0.0;
    for (int v : constrained) {
        const double d = bvh.closest_point(X[static_cast<std::size_t>(v)])->distance;
        sum += d;
        res.crown_max_distance_mm = std::max(res.crown_max_distance_mm, d);
    }
    res.crown_mean_distance_mm = constrained.empty() ? 0.0 : sum / static_cast<double>(constrained.size());
    for (std::size_t i = 0; i < nv; ++i)
        res.max_displacement_mm = std::max(res.max_displacement_mm, (X[i] - ca.positions[i]).norm());
    const std::vector<Eigen::Vector3d> fn = triangle_normals(X, ca.triangles);
    for (std::size_t f = 0; f < fn.size(); ++f)
        if (fn[f].dot(rest_fn[f]) < 0.0) ++res.flipped_faces;
    if (res.flipped_faces)
        res.report.warn(std::to_string(res.flipped_faces) +
                        " faces flipped during fusion (folds); check the registration or lower max_correspondence_mm");
    return res;
}

}  // namespace crownprep::geo
