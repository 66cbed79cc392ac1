#include "geometry/registration/register_ct_to_scan.h"

#include <Eigen/Eigenvalues>

#include <algorithm>
#include <cmath>
#include <cstdio>
#include <optional>

#include "geometry/orient/cusp_tips.h"
#include "geometry/orient/occlusal_direction.h"
#include "geometry/registration/align_icp.h"
#include "geometry/registration/rigid_fit.h"
#include "geometry/registration/vertex_normals.h"
#include "geometry/spatial/bvh.h"
#include "geometry/spatial/kd_tree.h"

// [SECTION] precomputed meshes
// [SECTION] fine registration: crop + ICP rounds
// [SECTION] automatic: axes, tip patterns, coarse ICP, scores
// [SECTION] one-off functions

namespace crownprep::geo {

using Vec3 = Eigen::Vector3d;
using Iso = Eigen::Isometry3d;

// ---- [SECTION] precomputed meshes ---------------------------------------------------------------

namespace {

// The CT tooth's long axis (largest principal axis of the surface), directed to the crown: the end
// whose surface lies farther from the axis (a crown is wider than its roots).
struct ToothAxis {
    Vec3 direction = Vec3::UnitZ();
    Vec3 centre = Vec3::Zero();
    double top = 0.0, bottom = 0.0;  // heights along direction
    double elongation = 1.0;         // largest / middle eigenvalue
};

ToothAxis tooth_axis(const MeshArrays& m) {
    ToothAxis a;
    double area = 0.0;
    std::vector<double> fa(m.num_triangles());
    std::vector<Vec3> fc(m.num_triangles());
    for (std::size_t f = 0; f < m.num_triangles(); ++f) {
        const auto& t = m.triangles[f];
        const Vec3 &p = m.positions[t[0]], &q = m.positions[t[1]], &r = m.positions[t[2]];
        fa[f] = 0.5 * (q - p).cross(r - p).norm();
        fc[f] = (p + q + r) / 3.0;
        area += fa[f];
        a.centre += fa[f] * fc[f];
    }
    a.centre /= area;
    Eigen::Matrix3d C = Eigen::Matrix3d::Zero();
    for (std::size_t f = 0; f < fa.size(); ++f)
        C.noalias() += fa[f] * (fc[f] - a.centre) * (fc[f] - a.centre).transpose();
    Eigen::SelfAdjointEigenSolver<Eigen::Matrix3d> es(C / area);
    a.direction = es.eigenvectors().col(2).normalized();
    a.elongation = es.eigenvalues()[1] > 0.0 ? es.eigenvalues()[2] / es.eigenvalues()[1] : 1.0;
    double lo = std::numeric_limits<double>::infinity(), hi = -lo;
    for (const auto& p : m.positions) {
        lo = std::min(lo, (p - a.centre).dot(a.direction));
        hi = std::max(hi, (p - a.centre).dot(a.direction));
    }
    double r_top = 0.0, a_top = 0.0, r_bottom = 0.0, a_bottom = 0.0;
    for (std::size_t f = 0; f < fa.size(); ++f) {
        const Vec3 w = fc[f] - a.centre;
        const double h = w.dot(a.direction);
        const double radial = (w - h * a.direction).norm();
        if (h > hi - 0.25 * (hi - lo)) {
            r_top += fa[f] * radial;
            a_top += fa[f];
        } else if (h < lo + 0.25 * (hi - lo)) {
            r_bottom += fa[f] * radial;
            a_bottom += fa[f];
        }
    }
    if (a_top > 0.0 && a_bottom > 0.0 && r_bottom / a_bottom > r_top / a_top) {
        a.direction = -a.direction;
        std::swap(lo, hi);
        lo = -lo;
        hi = -hi;
    }
    a.top = hi + a.centre.dot(a.direction);
    a.bottom = lo + a.centre.dot(a.direction);
    return a;
}

// A start: rotation about the scan's occlusal direction and the in-plane + height translation.
struct Start {
    Iso ct_to_scan = Iso::Identity();
    double theta = 0.0;
    int matches = 0;
    double residual = 0.0;
};

// The rotation taking unit a onto unit b (the shortest arc).
Eigen::Matrix3d rotation_onto(const Vec3& a, const Vec3& b) {
    return Eigen::Quaterniond::FromTwoVectors(a, b).toRotationMatrix();
}

}  // namespace

struct CtToScanRegistrar::Impl {
    MeshArrays ct, scan;
    std::vector<Vec3> ct_normals, scan_normals;  // area-weighted, per vertex
    std::vector<Vec3> ct_face_normals;
    BoundingBox ct_box;
    std::optional<TriangleBvh> ct_bvh;
    std::optional<IcpTarget> ct_target;    // exact closest points on the CT tooth (fine ICP)
    std::optional<IcpTarget> scan_target;  // nearest scan vertices (coarse ICP)
    std::optional<KdTree> scan_tree;
    ToothAxis axis;                          // the CT tooth's principal axis, towards the crown
    std::vector<Vec3> crown_pts, crown_nrm;  // CT crown samples for the coarse ICP (CT frame)
    std::size_t crown_samples = 0;           // how many were asked for

    void sample_crown(std::size_t n);
    // Fraction of the crown samples within dist_tol of a scan vertex and plane_tol of its
    // tangent plane once placed by T.
    double score(const Iso& T, double plane_tol, double dist_tol) const;
    // Trimmed point-to-plane ICP of the crown samples onto the scan vertices from `start`.
    Result<IcpResult> coarse(const Iso& start, int iterations, double max_pair_mm,
                             int threads) const;
};

CtToScanRegistrar::CtToScanRegistrar() : impl_(std::make_unique<Impl>()) {}
CtToScanRegistrar::CtToScanRegistrar(CtToScanRegistrar&&) noexcept = default;
CtToScanRegistrar& CtToScanRegistrar::operator=(CtToScanRegistrar&&) noexcept = default;
CtToScanRegistrar::~CtToScanRegistrar() = default;

namespace {

std::string fmt(const char* f, double a, double b = 0.0, double c = 0.0) {
    char buf[256];
    std::snprintf(buf, sizeof buf, f, a, b, c);
    return buf;
}

Result<void> check_mesh(const MeshArrays& m, const char* what) {
    if (m.num_triangles() == 0)
        return make_error(ErrorCode::InvalidInput,
                          std::string("registration: the ") + what + " has no faces");
    for (std::size_t i = 0; i < m.num_vertices(); ++i)
        if (!m.positions[i].allFinite())
            return make_error(ErrorCode::InvalidInput, std::string("registration: the ") + what +
                                                           " vertex " + std::to_string(i) +
                                                           " is not finite");
    return {};
}

double rotation_deg(const Iso& a, const Iso& b) {
    return rotation_angle_between(a, b) * 180.0 / M_PI;
}

}  // namespace

Result<CtToScanRegistrar> CtToScanRegistrar::create(const TriMesh& ct_tooth, const TriMesh& scan) {
    CtToScanRegistrar r;
    Impl& im = *r.impl_;
    // Handle-indexed arrays: the same vertex numbering as IcpTarget's.
    im.ct = handle_indexed_arrays(ct_tooth);
    im.scan = handle_indexed_arrays(scan);
    if (auto ok = check_mesh(im.ct, "CT tooth"); !ok) return ok.error();
    if (auto ok = check_mesh(im.scan, "scan"); !ok) return ok.error();
    im.ct_normals = area_weighted_vertex_normals(im.ct.positions, im.ct.triangles);
    im.scan_normals = area_weighted_vertex_normals(im.scan.positions, im.scan.triangles);
    im.ct_face_normals = triangle_normals(im.ct.positions, im.ct.triangles);
    for (const auto& t : im.ct.triangles)
        for (auto v : t) im.ct_box.extend(im.ct.positions[v]);
    im.ct_bvh.emplace(im.ct);
    auto ct_target = IcpTarget::create(ct_tooth, /*exact_closest_point=*/true);
    if (!ct_target) return ct_target.error();
    im.ct_target.emplace(std::move(*ct_target));
    auto scan_target = IcpTarget::create(scan, /*exact_closest_point=*/false);
    if (!scan_target) return scan_target.error();
    im.scan_target.emplace(std::move(*scan_target));
    im.scan_tree.emplace(im.scan.positions);
    im.axis = tooth_axis(im.ct);
    im.sample_crown(1500);
    return r;
}

void CtToScanRegistrar::Impl::sample_crown(std::size_t n) {
    // The CT crown: the top 40 % of the tooth along its axis, evenly subsampled.
    crown_samples = n;
    crown_pts.clear();
    crown_nrm.clear();
    const double length = axis.top - axis.bottom;
    std::vector<std::uint32_t> crown;
    for (std::size_t v = 0; v < ct.num_vertices(); ++v)
        if (ct.positions[v].dot(axis.direction) > axis.top - 0.4 * length)
            crown.push_back(static_cast<std::uint32_t>(v));
    const std::size_t stride = std::max<std::size_t>(1, crown.size() / std::max<std::size_t>(1, n));
    for (std::size_t i = 0; i < crown.size(); i += stride) {
        crown_pts.push_back(ct.positions[crown[i]]);
        crown_nrm.push_back(ct_normals[crown[i]]);
    }
}

double CtToScanRegistrar::Impl::score(const Iso& T, double plane_tol, double dist_tol) const {
    if (crown_pts.empty()) return 0.0;
    std::size_t in = 0;
    for (const Vec3& c : crown_pts) {
        const Vec3 p = T * c;
        const KdNeighbor nb = scan_tree->nearest(p);
        const Vec3& q = scan.positions[nb.index];
        if (nb.distance_sq <= dist_tol * dist_tol &&
            std::abs(scan_normals[nb.index].dot(p - q)) <= plane_tol)
            ++in;
    }
    return static_cast<double>(in) / static_cast<double>(crown_pts.size());
}

Result<IcpResult> CtToScanRegistrar::Impl::coarse(const Iso& start, int iterations,
                                                  double max_pair_mm, int threads) const {
    IcpOptions o;
    o.metric = IcpMetric::PointToPlane;
    o.max_iterations = iterations;
    o.max_pair_distance_mm = max_pair_mm;
    o.trim_fraction = 0.8;  // the crown's lowest band lies under the gingiva
    o.record_history = false;
    o.threads = threads;
    o.tolerance_rotation_rad = 1e-5;
    o.tolerance_translation_mm = 1e-4;
    return scan_target->align(crown_pts, crown_nrm, start, o);
}

// ---- [SECTION] fine registration: crop + ICP rounds ---------------------------------------------

Result<CtScanRegistration> CtToScanRegistrar::refine(const Iso& initial,
                                                     const CtScanRefineOptions& opt,
                                                     const Progress& progress) const {
    const Impl& im = *impl_;
    if (!initial.matrix().allFinite())
        return make_error(ErrorCode::InvalidInput,
                          "registration: the initial placement is not finite");
    if (opt.crop_radii_mm.empty() || opt.max_iterations_per_round < 1 ||
        !(opt.max_normal_angle_rad > 0.0 && opt.max_normal_angle_rad <= M_PI))
        return make_error(ErrorCode::InvalidInput,
                          "registration: options out of range (need crop radii, "
                          "max_iterations_per_round >= 1, 0 < max_normal_angle_rad <= pi)");
    for (double r : opt.crop_radii_mm)
        if (!(r > 0.0 && r < 1e3))
            return make_error(ErrorCode::InvalidInput,
                              "registration: crop radii must be positive mm, got " + fmt("%g", r));

    CtScanRegistration out;
    out.initial = initial;
    Iso T = initial;
    if (opt.record_history) out.history.push_back(initial);
    const double cos_max = std::cos(opt.max_normal_angle_rad);
    // Candidates shrink with the radii: a vertex farther than the current radius (+ 0.5 mm for the
    // motion of the next round) cannot enter a later, smaller crop.
    std::vector<std::uint32_t> candidates(im.scan.num_vertices());
    for (std::size_t i = 0; i < candidates.size(); ++i)
        candidates[i] = static_cast<std::uint32_t>(i);
    double normal_sign = 0.0;  // +1 / -1 once decided: scans may come inside out
    const std::size_t rounds = opt.crop_radii_mm.size();
    for (std::size_t k = 0; k < rounds; ++k) {
        if (progress.cancelled()) return make_error(ErrorCode::Cancelled, "registration cancelled");
        const double radius = opt.crop_radii_mm[k];
        const Iso to_ct = T.inverse();
        std::vector<std::uint32_t> next;
        std::vector<std::uint32_t> crop_plus, crop_minus;
        BoundingBox box = im.ct_box;
        box.min -= Vec3::Constant(radius + 0.5);
        box.max += Vec3::Constant(radius + 0.5);
        for (auto v : candidates) {
            const Vec3 q = to_ct * im.scan.positions[v];
            if ((q.array() < box.min.array()).any() || (q.array() > box.max.array()).any())
                continue;
            const auto cp = im.ct_bvh->closest_point(q);
            if (!cp || cp->distance > radius + 0.5) continue;
            next.push_back(v);
            if (cp->distance > radius) continue;
            const double c =
                (to_ct.linear() * im.scan_normals[v]).dot(im.ct_face_normals[cp->triangle]);
            if (c >= cos_max) crop_plus.push_back(v);
            if (-c >= cos_max) crop_minus.push_back(v);
        }
        if (normal_sign == 0.0) normal_sign = crop_plus.size() >= crop_minus.size() ? 1.0 : -1.0;
        const std::vector<std::uint32_t>& crop = normal_sign > 0.0 ? crop_plus : crop_minus;
        if (crop.size() < opt.min_crop_vertices)
            return make_error(ErrorCode::NotFound,
                              "registration: only " + std::to_string(crop.size()) +
                                  " scan vertices lie within " + fmt("%.2f", radius) +
                                  " mm of the CT tooth as placed; the start is too far off "
                                  "(check the picks, or place the tooth closer)");
        candidates = std::move(next);
        std::vector<Vec3> pts, nrm;
        pts.reserve(crop.size());
        nrm.reserve(crop.size());
        for (auto v : crop) {
            pts.push_back(im.scan.positions[v]);
            nrm.push_back(normal_sign * im.scan_normals[v]);
        }
        // The cropped scan (partial) onto the CT tooth (complete): every scan point has its
        // counterpart on the tooth, so nothing needs trimming; then invert.
        IcpOptions icp;
        icp.metric = IcpMetric::PointToPlane;
        icp.exact_closest_point = true;
        icp.max_iterations = opt.max_iterations_per_round;
        icp.max_pair_distance_mm = std::max(radius, 0.05);
        icp.max_normal_angle_rad = std::max(opt.max_normal_angle_rad, 1.0471975511965976);
        icp.estimate_normal_offset = opt.estimate_normal_offset;
        icp.record_history = opt.record_history;
        icp.threads = opt.threads;
        // Early rounds only bring the placement closer: a subsample and looser tolerances do.
        const bool last = k + 1 == rounds;
        const std::size_t budget = last ? opt.final_round_points : opt.round_points;
        if (budget > 0 && crop.size() > budget)
            icp.sample_stride = static_cast<int>((crop.size() + budget - 1) / budget);
        if (!last) {
            icp.tolerance_rotation_rad = 1e-6;
            icp.tolerance_translation_mm = 1e-5;
        }
        Progress round_progress;
        round_progress.cancel = progress.cancel;
        auto r = im.ct_target->align(pts, nrm, to_ct, icp, round_progress);
        if (!r) return r.error();
        T = r->moving_to_fixed.inverse();
        // ICP's history starts with its initial placement, already recorded.
        for (std::size_t h = 1; h < r->history.size(); ++h)
            out.history.push_back(r->history[h].inverse());
        out.iterations += r->iterations;
        out.rms_mm = r->rms_mm;
        out.overlap = r->overlap;
        out.normal_offset_mm = r->normal_offset_mm;
        out.converged = r->converged;
        out.cropped_vertices = crop.size();
        out.rounds.push_back({radius, crop.size(), r->iterations, r->rms_mm, r->pairs});
        progress.report(static_cast<double>(k + 1) / static_cast<double>(rounds), "crop + ICP");
    }
    out.ct_to_scan = T;
    out.score = out.overlap * std::max(0.0, 1.0 - out.rms_mm / 0.1);
    if (!out.converged)
        out.warnings.push_back("ICP stopped after " + std::to_string(opt.max_iterations_per_round) +
                               " iterations in the last round without converging");
    return out;
}

Result<CtScanRegistration> CtToScanRegistrar::from_picks(const std::vector<Vec3>& ct_picks,
                                                         const std::vector<Vec3>& scan_picks,
                                                         const CtScanRefineOptions& options,
                                                         const Progress& progress) const {
    const Impl& im = *impl_;
    LandmarkReport lm;
    auto initial = align_landmarks(ct_picks, scan_picks, &lm);
    if (!initial) return make_error(initial.error().code, "landmarks: " + initial.error().message);
    // Picks 1.5 mm off on a crown ~8 mm across leave up to ~30 degrees: beyond the crop + ICP
    // basin. A coarse ICP of the CT crown onto the scan from the landmark placement and from
    // rotations of it by 15 and 30 degrees about six directions through the picks' centre
    // (13 starts, ~1500 points each: cheap), best by the fraction of crown samples on the scan,
    // gives the fine stage a start good to a few tenths of a mm.
    Iso start = *initial;
    if (options.pick_starts && !im.crown_pts.empty()) {
        Vec3 centre = Vec3::Zero();
        for (const Vec3& p : scan_picks) centre += p;
        centre /= static_cast<double>(scan_picks.size());
        const Vec3 a = initial->linear() * im.axis.direction;  // the tooth axis, scan frame
        const Vec3 b = a.unitOrthogonal(), c = a.cross(b);
        std::vector<Iso> starts = {*initial};
        for (double deg : {15.0, 30.0})
            for (const Vec3& dir : {a, b, c})
                for (double sgn : {1.0, -1.0}) {
                    Iso R = Iso::Identity();
                    R.linear() =
                        Eigen::AngleAxisd(sgn * deg * M_PI / 180.0, dir).toRotationMatrix();
                    Iso moved =
                        Eigen::Translation3d(centre) * R * Eigen::Translation3d(-centre) * *initial;
                    starts.push_back(moved);
                }
        double best = -1.0;
        for (const Iso& s0 : starts) {
            if (progress.cancelled())
                return make_error(ErrorCode::Cancelled, "registration cancelled");
            auto r = im.coarse(s0, 40, 2.5, options.threads);
            if (!r) continue;
            const double sc = im.score(r->moving_to_fixed, 0.1, 0.3);
            if (sc > best) {
                best = sc;
                start = r->moving_to_fixed;
            }
        }
    }
    Progress fine;
    fine.cancel = progress.cancel;
    fine.on_progress = progress.on_progress;
    auto r = refine(start, options, fine);
    if (!r) return r.error();
    r->initial = *initial;
    if (options.record_history && !r->history.empty())
        r->history.insert(r->history.begin(), *initial);
    r->landmarks = lm;
    r->warnings.insert(r->warnings.begin(), lm.warnings.begin(), lm.warnings.end());
    return r;
}

// ---- [SECTION] automatic: axes, tip patterns, coarse ICP, scores --------------------------------

Result<CtScanRegistration> CtToScanRegistrar::automatic(const CtScanAutoOptions& search,
                                                        const CtScanRefineOptions& options,
                                                        const Progress& progress) const {
    const Impl& im = *impl_;
    if (search.max_starts < 1 || search.coarse_samples < 10 || search.coarse_iterations < 1 ||
        !(search.min_score_ratio >= 1.0) || !(search.tip_match_mm > 0.0))
        return make_error(ErrorCode::InvalidInput,
                          "automatic registration: options out of range (need max_starts >= 1, "
                          "coarse_samples >= 10, coarse_iterations >= 1, min_score_ratio >= 1, "
                          "tip_match_mm > 0)");
    CtScanAutoReport rep;
    // The scan's occlusal direction and the CT tooth's axis fix two of the three rotations.
    auto occ = estimate_occlusal_direction(im.scan);
    if (!occ)
        return make_error(ErrorCode::NotFound,
                          "automatic registration: " + occ.error().message + "; pick point pairs");
    const Vec3 d = occ->direction;
    rep.scan_occlusal = d;
    const ToothAxis& axis = im.axis;
    rep.ct_axis = axis.direction;
    const double length = axis.top - axis.bottom;
    const Eigen::Matrix3d tilt = rotation_onto(axis.direction, d);

    // The CT crown: the top 40 % of the tooth along its axis, evenly subsampled.
    std::vector<std::uint32_t> crown;
    for (std::size_t v = 0; v < im.ct.num_vertices(); ++v)
        if (im.ct.positions[v].dot(axis.direction) > axis.top - 0.4 * length)
            crown.push_back(static_cast<std::uint32_t>(v));
    std::vector<Vec3> crown_pts, crown_nrm;
    const std::size_t stride =
        std::max<std::size_t>(1, crown.size() / static_cast<std::size_t>(search.coarse_samples));
    for (std::size_t i = 0; i < crown.size(); i += stride) {
        crown_pts.push_back(im.ct.positions[crown[i]]);
        crown_nrm.push_back(im.ct_normals[crown[i]]);
    }
    if (crown_pts.size() < 10)
        return make_error(
            ErrorCode::InvalidInput,
            "automatic registration: the CT tooth's crown has fewer than 10 vertices");

    // Tip patterns: the CT crown's tips seen along its axis, the scan's along its occlusal
    // direction. A start pairs one CT tip with one scan tip at one rotation; it is as good as the
    // number of the other CT tips that then land within 1.2 mm of a scan tip.
    auto ct_tips = find_cusp_tips(im.ct, axis.direction);
    auto scan_tips = find_cusp_tips(im.scan, d);
    if (!ct_tips || !scan_tips || ct_tips->empty() || scan_tips->empty())
        return make_error(ErrorCode::NotFound,
                          "automatic registration: no cusp tips to place the tooth by; pick point "
                          "pairs");
    const double tol = search.tip_match_mm;
    std::vector<Start> starts;
    for (int k = 0; k < 36; ++k) {
        const double theta = 2.0 * M_PI * k / 36.0;
        const Eigen::Matrix3d R = Eigen::AngleAxisd(theta, d).toRotationMatrix() * tilt;
        std::vector<Vec3> moved;
        for (const auto& t : *ct_tips) moved.push_back(R * t);
        for (const auto& c : moved)
            for (const auto& s : *scan_tips) {
                const Vec3 shift = s - c;
                int matches = 0;
                double residual = 0.0;
                for (const auto& m : moved) {
                    double best = std::numeric_limits<double>::infinity();
                    for (const auto& q : *scan_tips) best = std::min(best, (m + shift - q).norm());
                    if (best <= tol) {
                        ++matches;
                        residual += best;
                    }
                }
                Start st;
                st.ct_to_scan.linear() = R;
                st.ct_to_scan.translation() = shift;
                st.theta = theta;
                st.matches = matches;
                st.residual = matches ? residual / matches : 0.0;
                starts.push_back(st);
            }
    }
    std::sort(starts.begin(), starts.end(), [](const Start& a, const Start& b) {
        return a.matches != b.matches ? a.matches > b.matches : a.residual < b.residual;
    });
    // Keep distinct starts (> 15 degrees or > 2 mm apart), best first.
    std::vector<Start> picked;
    const auto budget = static_cast<std::size_t>(search.max_starts);
    for (const Start& s : starts) {
        bool distinct = true;
        for (const Start& p : picked)
            if (rotation_deg(s.ct_to_scan, p.ct_to_scan) < 15.0 &&
                (s.ct_to_scan.translation() - p.ct_to_scan.translation()).norm() < 2.0)
                distinct = false;
        if (distinct) picked.push_back(s);
        if (picked.size() >= budget) break;
    }

    // Coarse ICP of each start: the CT crown onto the scan, trimmed (its lowest part is under
    // the gingiva), scored by the fraction of crown samples that land on the scan.
    auto score = [&](const Iso& T, double plane_tol, double dist_tol) {
        std::size_t in = 0;
        for (std::size_t i = 0; i < crown_pts.size(); ++i) {
            const Vec3 p = T * crown_pts[i];
            const KdNeighbor nb = im.scan_tree->nearest(p);
            const Vec3& q = im.scan.positions[nb.index];
            if (nb.distance_sq <= dist_tol * dist_tol &&
                std::abs(im.scan_normals[nb.index].dot(p - q)) <= plane_tol)
                ++in;
        }
        return static_cast<double>(in) / static_cast<double>(crown_pts.size());
    };
    IcpOptions coarse;
    coarse.metric = IcpMetric::PointToPlane;
    coarse.max_iterations = search.coarse_iterations;
    coarse.max_pair_distance_mm = 1.5;
    coarse.trim_fraction = 0.8;
    coarse.record_history = false;
    coarse.threads = options.threads;
    struct Tried {
        Iso T;
        double score;
    };
    std::vector<Tried> tried;
    for (std::size_t i = 0; i < picked.size(); ++i) {
        if (progress.cancelled()) return make_error(ErrorCode::Cancelled, "registration cancelled");
        auto r = im.scan_target->align(crown_pts, crown_nrm, picked[i].ct_to_scan, coarse);
        progress.report(0.6 * static_cast<double>(i + 1) / static_cast<double>(picked.size()),
                        "automatic placement");
        if (!r) continue;  // too few pairs: this start lies off the scan
        tried.push_back({r->moving_to_fixed, score(r->moving_to_fixed, 0.1, 0.3)});
    }
    rep.candidates = static_cast<int>(picked.size());
    if (tried.empty())
        return make_error(ErrorCode::NotFound,
                          "automatic registration: no start reached the scan; pick point pairs");
    std::sort(tried.begin(), tried.end(),
              [](const Tried& a, const Tried& b) { return a.score > b.score; });
    rep.best_score = tried.front().score;
    for (const Tried& t : tried)
        if (rotation_deg(t.T, tried.front().T) > 20.0 ||
            (t.T.translation() - tried.front().T.translation()).norm() > 2.0) {
            rep.runner_up_score = t.score;
            break;
        }

    Progress fine;
    fine.cancel = progress.cancel;
    if (progress.on_progress)
        fine.on_progress = [&progress](double f, std::string_view phase) {
            progress.report(0.6 + 0.4 * f, phase);
        };
    auto out = refine(tried.front().T, options, fine);
    if (!out) return out.error();
    rep.inliers = score(out->ct_to_scan, 0.05, 0.15);
    rep.confident = rep.inliers >= search.min_inliers &&
                    rep.best_score >= search.min_score_ratio * rep.runner_up_score;
    if (!rep.confident)
        out->warnings.push_back(
            "automatic registration is not sure" +
            fmt(" (crown on the scan %.0f %%, best start %.2f", 100.0 * rep.inliers,
                rep.best_score) +
            fmt(" against %.2f for another orientation); check it or pick point pairs",
                rep.runner_up_score));
    if (!rep.confident) out->score = 0.0;
    out->search = rep;
    return out;
}

// ---- [SECTION] one-off functions ----------------------------------------------------------------

Result<CtScanRegistration> register_ct_to_scan(const TriMesh& ct_tooth, const TriMesh& scan,
                                               const std::vector<Vec3>& ct_picks,
                                               const std::vector<Vec3>& scan_picks,
                                               const CtScanRefineOptions& options,
                                               const Progress& progress) {
    auto reg = CtToScanRegistrar::create(ct_tooth, scan);
    if (!reg) return reg.error();
    return reg->from_picks(ct_picks, scan_picks, options, progress);
}

Result<CtScanRegistration> register_ct_to_scan_auto(const TriMesh& ct_tooth, const TriMesh& scan,
                                                    const CtScanAutoOptions& search,
                                                    const CtScanRefineOptions& options,
                                                    const Progress& progress) {
    auto reg = CtToScanRegistrar::create(ct_tooth, scan);
    if (!reg) return reg.error();
    return reg->automatic(search, options, progress);
}

}  // namespace crownprep::geo
