#include "geometry/registration/align_icp.h"

#include "geometry/core/parallel.h"

#include <Eigen/Cholesky>

#include <algorithm>
#include <cmath>
#include <limits>
#include <optional>
#include <string>
#include <thread>

#include "geometry/registration/rigid_fit.h"
#include "geometry/registration/vertex_normals.h"
#include "geometry/spatial/bvh.h"
#include "geometry/spatial/kd_tree.h"

namespace crownprep::geo {

struct IcpTarget::Impl {
    KdTree tree;
    std::vector<Eigen::Vector3d> normals;           // per fixed point (may be empty)
    std::optional<TriangleBvh> bvh;                 // when exact closest points were asked for
    std::vector<Eigen::Vector3d> triangle_normals;  // per BVH triangle
    std::vector<char> boundary_vertex;              // per fixed point (empty for a cloud)
    std::vector<char> boundary_triangle;            // per BVH triangle
};

IcpTarget::IcpTarget() : impl_(std::make_unique<Impl>()) {}
IcpTarget::IcpTarget(IcpTarget&&) noexcept = default;
IcpTarget& IcpTarget::operator=(IcpTarget&&) noexcept = default;
IcpTarget::~IcpTarget() = default;

namespace {

bool all_finite(const std::vector<Eigen::Vector3d>& v, std::size_t* bad) {
    for (std::size_t i = 0; i < v.size(); ++i)
        if (!v[i].allFinite()) {
            *bad = i;
            return false;
        }
    return true;
}

// The rigid motion x -> R(ω)(x - c) + c + t, with R(ω) the exact rotation by |ω| about ω/|ω|.
Eigen::Isometry3d step_transform(const Eigen::Vector3d& omega, const Eigen::Vector3d& t,
                                 const Eigen::Vector3d& c) {
    const double angle = omega.norm();
    const Eigen::Matrix3d R = angle > 0.0
                                  ? Eigen::AngleAxisd(angle, omega / angle).toRotationMatrix()
                                  : Eigen::Matrix3d::Identity();
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.linear() = R;
    T.translation() = c + t - R * c;
    return T;
}

// Removes accumulated round-off from a composed rotation (nearest rotation via polar
// decomposition).
void reorthonormalise(Eigen::Isometry3d& T) {
    Eigen::Quaterniond q(T.linear());
    q.normalize();
    T.linear() = q.toRotationMatrix();
}

}  // namespace

Result<IcpTarget> IcpTarget::create(const TriMesh& fixed, bool exact_closest_point) {
    if (fixed.n_vertices() == 0)
        return make_error(ErrorCode::InvalidInput,
                          "fixed mesh is empty; load the fixed surface first");
    MeshArrays a = handle_indexed_arrays(fixed);
    std::size_t bad = 0;
    if (!all_finite(a.positions, &bad))
        return make_error(ErrorCode::InvalidInput,
                          "fixed mesh vertex " + std::to_string(bad) + " is not finite");
    if (exact_closest_point && a.triangles.empty())
        return make_error(ErrorCode::InvalidInput,
                          "fixed mesh has no faces; exact closest points need triangles");
    IcpTarget target;
    target.impl_->normals = area_weighted_vertex_normals(a.positions, a.triangles);
    auto& bv = target.impl_->boundary_vertex;
    bv.assign(a.positions.size(), 0);
    for (auto v : fixed.vertices())
        if (fixed.is_boundary(v)) bv[static_cast<std::size_t>(v.idx())] = 1;
    if (exact_closest_point) {
        target.impl_->triangle_normals = triangle_normals(a.positions, a.triangles);
        for (const auto& t : a.triangles)
            target.impl_->boundary_triangle.push_back(bv[t[0]] || bv[t[1]] || bv[t[2]]);
        target.impl_->bvh.emplace(a);
    }
    target.impl_->tree = KdTree(std::move(a.positions));
    return target;
}

Result<IcpTarget> IcpTarget::create(std::vector<Eigen::Vector3d> points,
                                    std::vector<Eigen::Vector3d> normals) {
    if (points.empty()) return make_error(ErrorCode::InvalidInput, "fixed point cloud is empty");
    if (!normals.empty() && normals.size() != points.size())
        return make_error(ErrorCode::InvalidInput,
                          "fixed cloud has " + std::to_string(points.size()) + " points but " +
                              std::to_string(normals.size()) + " normals");
    std::size_t bad = 0;
    if (!all_finite(points, &bad) || !all_finite(normals, &bad))
        return make_error(ErrorCode::InvalidInput,
                          "fixed point or normal " + std::to_string(bad) + " is not finite");
    IcpTarget target;
    target.impl_->normals = std::move(normals);
    target.impl_->tree = KdTree(std::move(points));
    return target;
}

Result<IcpResult> IcpTarget::align(const std::vector<Eigen::Vector3d>& moving_points,
                                   const std::vector<Eigen::Vector3d>& moving_normals,
                                   const Eigen::Isometry3d& initial, const IcpOptions& opt,
                                   const Progress& progress) const {
    // ---- checks -----------------------------------------------------------------------------
    if (moving_points.empty())
        return make_error(ErrorCode::InvalidInput, "moving surface has no points");
    if (!moving_normals.empty() && moving_normals.size() != moving_points.size())
        return make_error(ErrorCode::InvalidInput,
                          "moving has " + std::to_string(moving_points.size()) + " points but " +
                              std::to_string(moving_normals.size()) + " normals");
    std::size_t bad = 0;
    if (!all_finite(moving_points, &bad))
        return make_error(ErrorCode::InvalidInput,
                          "moving point " + std::to_string(bad) + " is not finite");
    if (!initial.matrix().allFinite())
        return make_error(ErrorCode::InvalidInput, "initial transform is not finite");
    if (opt.max_iterations < 1 || opt.sample_stride < 1 || !(opt.max_pair_distance_mm > 0.0) ||
        !(opt.trim_fraction > 0.0 && opt.trim_fraction <= 1.0) || !(opt.adaptive_sigma >= 0.0))
        return make_error(ErrorCode::InvalidInput,
                          "ICP options out of range: need max_iterations >= 1, sample_stride >= 1, "
                          "max_pair_distance_mm > 0, 0 < trim_fraction <= 1, adaptive_sigma >= 0");
    const bool plane = opt.metric == IcpMetric::PointToPlane;
    if (opt.estimate_normal_offset && !plane)
        return make_error(ErrorCode::InvalidInput,
                          "estimate_normal_offset needs point-to-plane ICP");
    if (opt.exact_closest_point && !impl_->bvh)
        return make_error(ErrorCode::InvalidInput,
                          "exact_closest_point needs a target built from a mesh with it");
    if (plane && !opt.exact_closest_point && impl_->normals.empty())
        return make_error(ErrorCode::InvalidInput,
                          "point-to-plane ICP needs fixed normals; use point-to-point");

    // ---- deterministic subsample ----------------------------------------------------------------
    std::vector<Eigen::Vector3d> src, src_n;
    for (std::size_t i = 0; i < moving_points.size();
         i += static_cast<std::size_t>(opt.sample_stride)) {
        src.push_back(moving_points[i]);
        if (!moving_normals.empty()) src_n.push_back(moving_normals[i]);
    }
    const std::size_t m = src.size();
    const bool use_normals = !src_n.empty() && opt.max_normal_angle_rad < M_PI;
    const double cos_max = std::cos(std::min(opt.max_normal_angle_rad, M_PI));
    const double max_d2 = opt.max_pair_distance_mm * opt.max_pair_distance_mm;
    const bool reject_boundary = opt.reject_boundary && !impl_->boundary_vertex.empty();

    std::vector<Eigen::Vector3d> p(m), q(m), qn(m);
    std::vector<double> d2(m);
    std::vector<char> ok(m), ok_flipped(m);
    double normal_sign =
        1.0;  // -1 when the two meshes are oriented oppositely (decided at iteration 1)
    std::vector<std::uint32_t> accepted;
    accepted.reserve(m);
    std::vector<std::pair<double, std::uint32_t>> keyed;

    IcpResult res;
    res.samples = m;
    Eigen::Isometry3d T = initial;
    reorthonormalise(T);
    if (opt.record_history) res.history.push_back(T);
    double prev_rms = std::numeric_limits<double>::infinity();
    std::size_t prev_pairs = 0;

    for (int it = 1; it <= opt.max_iterations; ++it) {
        if (progress.cancelled()) return make_error(ErrorCode::Cancelled, "ICP cancelled");
        // ---- correspondences (parallel, one slot per sample) ----------------------------------
        const Eigen::Matrix3d R = T.linear();
        const Eigen::Vector3d tr = T.translation();
        parallel_for(m, opt.threads, [&](std::size_t b, std::size_t e) {
            for (std::size_t i = b; i < e; ++i) {
                bool on_boundary = false;
                ok_flipped[i] = 0;
                p[i] = R * src[i] + tr;
                if (opt.exact_closest_point) {
                    const auto cp = impl_->bvh->closest_point(p[i]);
                    q[i] = cp->point;
                    qn[i] = impl_->triangle_normals[cp->triangle];
                    d2[i] = cp->distance * cp->distance;
                    on_boundary = reject_boundary && impl_->boundary_triangle[cp->triangle];
                } else {
                    const KdNeighbor nb = impl_->tree.nearest(p[i]);
                    q[i] = impl_->tree.points()[nb.index];
                    qn[i] =
                        impl_->normals.empty() ? Eigen::Vector3d::Zero() : impl_->normals[nb.index];
                    d2[i] = nb.distance_sq;
                    on_boundary = reject_boundary && impl_->boundary_vertex[nb.index];
                }
                bool good = d2[i] <= max_d2 && !on_boundary;
                if (good && use_normals) {
                    const double c = normal_sign * (R * src_n[i]).dot(qn[i]);
                    if (it == 1 && c <= -cos_max) ok_flipped[i] = 1;
                    good = c >= cos_max;
                }
                if (good && plane) good = qn[i].squaredNorm() > 0.5;  // degenerate fixed normal
                ok[i] = good ? 1 : 0;
            }
        });
        if (it == 1 && use_normals) {
            // Opposite orientation (an inside-out open scan): most pairs then disagree by ~pi.
            const auto agree = std::count(ok.begin(), ok.end(), 1);
            const auto flipped = std::count(ok_flipped.begin(), ok_flipped.end(), 1);
            if (flipped > agree) {
                normal_sign = -1.0;
                ok.swap(ok_flipped);
            }
        }
        // ---- rejection: adaptive k·RMS, then trimming (sequential, deterministic) -------------
        accepted.clear();
        double ss = 0.0;
        for (std::size_t i = 0; i < m; ++i)
            if (ok[i]) {
                accepted.push_back(static_cast<std::uint32_t>(i));
                ss += d2[i];
            }
        if (opt.adaptive_sigma > 0.0 && !accepted.empty()) {
            const double rms = std::sqrt(ss / static_cast<double>(accepted.size()));
            const double lim2 = std::pow(opt.adaptive_sigma * rms, 2);
            std::size_t k = 0;
            for (auto i : accepted)
                if (d2[i] <= lim2) accepted[k++] = i;
            accepted.resize(k);
        }
        if (opt.trim_fraction < 1.0 && !accepted.empty()) {
            const auto keep = std::max<std::size_t>(
                1, static_cast<std::size_t>(
                       std::llround(opt.trim_fraction * static_cast<double>(accepted.size()))));
            if (keep < accepted.size()) {
                keyed.clear();
                for (auto i : accepted) keyed.emplace_back(d2[i], i);
                std::nth_element(keyed.begin(), keyed.begin() + static_cast<std::ptrdiff_t>(keep),
                                 keyed.end());
                keyed.resize(keep);
                std::sort(keyed.begin(), keyed.end(),
                          [](const auto& a, const auto& b) { return a.second < b.second; });
                accepted.clear();
                for (const auto& kv : keyed) accepted.push_back(kv.second);
            }
        }
        if (accepted.size() < 6)
            return make_error(
                ErrorCode::SolverFailed,
                "ICP found only " + std::to_string(accepted.size()) + " point pairs within " +
                    std::to_string(opt.max_pair_distance_mm) +
                    " mm; improve the initial alignment (landmarks) or raise max_pair_distance_mm");
        ss = 0.0;
        for (auto i : accepted) ss += d2[i];
        const double rms = std::sqrt(ss / static_cast<double>(accepted.size()));
        res.rms_mm = rms;
        res.pairs = accepted.size();
        res.overlap = static_cast<double>(accepted.size()) / static_cast<double>(m);

        // ---- step -----------------------------------------------------------------------------
        Eigen::Vector3d c = Eigen::Vector3d::Zero();
        for (auto i : accepted) c += p[i];
        c /= static_cast<double>(accepted.size());
        Eigen::Isometry3d step;
        if (plane) {
            // Unknowns: rotation (3), translation (3) and, with estimate_normal_offset, one offset
            // d of the whole fixed surface along its normals: residual n·(p - q) - d.
            using Mat7 = Eigen::Matrix<double, 7, 7>;
            using Vec7 = Eigen::Matrix<double, 7, 1>;
            const int n_unknowns = opt.estimate_normal_offset ? 7 : 6;
            Mat7 A = Mat7::Zero();
            Vec7 rhs = Vec7::Zero();
            for (auto i : accepted) {
                Vec7 J;
                J.head<3>() = (p[i] - c).cross(qn[i]);
                J.segment<3>(3) = qn[i];
                J[6] = opt.estimate_normal_offset ? -1.0 : 0.0;
                const double r = qn[i].dot(p[i] - q[i]);
                A.selfadjointView<Eigen::Lower>().rankUpdate(J);
                rhs -= r * J;
            }
            A.triangularView<Eigen::StrictlyUpper>() = A.transpose();
            if (!opt.estimate_normal_offset) A(6, 6) = 1.0;  // d fixed at 0
            // A whisper of Tikhonov keeps sliding directions (a plane on a plane) from blowing up.
            A.diagonal().head(n_unknowns).array() +=
                1e-12 * (A.topLeftCorner<6, 6>().trace() / 6.0 + 1e-30);
            Eigen::LDLT<Mat7> ldlt(A);
            const Vec7 x = ldlt.solve(rhs);
            if (ldlt.info() != Eigen::Success || !x.allFinite())
                return make_error(ErrorCode::SolverFailed,
                                  "ICP point-to-plane step failed (degenerate pairs)");
            step = step_transform(x.head<3>(), x.segment<3>(3), c);
            res.normal_offset_mm = opt.estimate_normal_offset ? x[6] : 0.0;
        } else {
            std::vector<Eigen::Vector3d> a, b;
            a.reserve(accepted.size());
            b.reserve(accepted.size());
            for (auto i : accepted) {
                a.push_back(p[i]);
                b.push_back(q[i]);
            }
            step = fit_rigid_transform(a, b);
        }
        T = step * T;
        reorthonormalise(T);
        res.iterations = it;
        if (opt.record_history) res.history.push_back(T);
        if (opt.on_iteration) opt.on_iteration(it, T, rms);
        progress.report(static_cast<double>(it) / opt.max_iterations, "ICP");

        const double step_rot = rotation_angle_between(Eigen::Isometry3d::Identity(), step);
        // translation of the step at the pairs' centroid: |step(c) - c|
        const double step_trans = (step * c - c).norm();
        const bool small_step =
            step_rot < opt.tolerance_rotation_rad && step_trans < opt.tolerance_translation_mm;
        const bool flat_rms =
            accepted.size() == prev_pairs &&
            std::abs(prev_rms - rms) <= opt.tolerance_relative_rms * std::max(rms, 1e-12);
        if (small_step || flat_rms) {
            res.converged = true;
            break;
        }
        prev_rms = rms;
        prev_pairs = accepted.size();
    }
    res.moving_to_fixed = T;
    return res;
}

Result<IcpResult> align_icp(const TriMesh& moving, const TriMesh& fixed,
                            const Eigen::Isometry3d& initial, const IcpOptions& options,
                            const Progress& progress) {
    if (moving.n_vertices() == 0)
        return make_error(ErrorCode::InvalidInput, "moving mesh is empty; load it first");
    auto target = IcpTarget::create(fixed, options.exact_closest_point);
    if (!target) return target.error();
    const MeshArrays a = handle_indexed_arrays(moving);
    std::vector<Eigen::Vector3d> normals = area_weighted_vertex_normals(a.positions, a.triangles);
    // Without faces there are no normals: skip the normal test rather than reject every pair.
    if (a.triangles.empty()) normals.clear();
    return target->align(a.positions, normals, initial, options, progress);
}

}  // namespace crownprep::geo
