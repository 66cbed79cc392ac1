#include "geometry/margin/margin_tracer.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <queue>
#include <string>

#include "geometry/margin/polyline_on_surface.h"
#include "geometry/measure/curvature.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

MarginTracer::MarginTracer() = default;
MarginTracer::MarginTracer(MarginTracer&&) noexcept = default;
MarginTracer& MarginTracer::operator=(MarginTracer&&) noexcept = default;
MarginTracer::~MarginTracer() = default;

namespace {

// The concavity reward saturates only at the very sharpest creases (0.2 % of the vertices), so that
// along a crease the most concave line of vertices stays cheaper than its smoothed-out neighbours.
constexpr double kReferencePercentile = 0.002;

double point_segment_distance(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b) {
    const Eigen::Vector3d ab = b - a;
    const double l2 = ab.squaredNorm();
    const double t = l2 > 0.0 ? std::clamp((p - a).dot(ab) / l2, 0.0, 1.0) : 0.0;
    return (a + t * ab - p).norm();
}

}  // namespace

Result<MarginTracer> MarginTracer::create(const TriMesh& mesh, const MarginOptions& options) {
    if (!(options.weight_distance > 0.0) || options.weight_goal_direction < 0.0 || options.weight_continuity < 0.0 ||
        options.weight_curvature < 0.0 || !(options.sample_spacing_mm > 0.0) || options.smoothing_iterations < 0 ||
        !(options.max_pick_distance_mm > 0.0) || options.corridor_min_mm < 0.0 || options.corridor_factor < 0.0)
        return make_error(ErrorCode::InvalidInput,
                          "MarginTracer: invalid options (weight_distance must be > 0, the other weights >= 0, "
                          "spacing and pick distance > 0)");
    MeshArrays m = to_arrays(mesh);
    if (m.num_vertices() == 0 || m.num_triangles() == 0)
        return make_error(ErrorCode::InvalidInput, "MarginTracer: the mesh is empty");
    CurvatureOptions co;
    co.smoothing_iterations = options.curvature_smoothing_iterations;
    auto curv = vertex_curvature(m, co);
    if (!curv) return curv.error();

    MarginTracer t;
    t.options_ = options;
    const std::size_t nv = m.num_vertices();
    t.k_min_ = std::move(curv->k_min);
    // CSR adjacency (unique neighbours).
    std::vector<std::vector<int>> nbr(nv);
    for (const auto& f : m.triangles)
        for (int k = 0; k < 3; ++k) {
            nbr[f[k]].push_back(static_cast<int>(f[(k + 1) % 3]));
            nbr[f[k]].push_back(static_cast<int>(f[(k + 2) % 3]));
        }
    t.adj_offset_.resize(nv + 1, 0);
    for (std::size_t i = 0; i < nv; ++i) {
        auto& l = nbr[i];
        std::sort(l.begin(), l.end());
        l.erase(std::unique(l.begin(), l.end()), l.end());
        t.adj_offset_[i + 1] = t.adj_offset_[i] + static_cast<int>(l.size());
    }
    t.adj_.reserve(static_cast<std::size_t>(t.adj_offset_[nv]));
    for (auto& l : nbr) t.adj_.insert(t.adj_.end(), l.begin(), l.end());
    // Components by BFS.
    t.component_.assign(nv, -1);
    int ncomp = 0;
    std::vector<int> stack;
    for (std::size_t s = 0; s < nv; ++s) {
        if (t.component_[s] >= 0) continue;
        t.component_[s] = ncomp;
        stack.push_back(static_cast<int>(s));
        while (!stack.empty()) {
            const int v = stack.back();
            stack.pop_back();
            for (int k = t.adj_offset_[static_cast<std::size_t>(v)]; k < t.adj_offset_[static_cast<std::size_t>(v) + 1]; ++k) {
                const int w = t.adj_[static_cast<std::size_t>(k)];
                if (t.component_[static_cast<std::size_t>(w)] < 0) {
                    t.component_[static_cast<std::size_t>(w)] = ncomp;
                    stack.push_back(w);
                }
            }
        }
        ++ncomp;
    }
    // Curvature reference: the sharpest creases present (2nd percentile of k_min), unless given.
    t.k_ref_ = options.curvature_reference_per_mm;
    if (!(t.k_ref_ > 0.0)) {
        std::vector<double> k(t.k_min_.data(), t.k_min_.data() + t.k_min_.size());
        const auto idx = static_cast<std::ptrdiff_t>(kReferencePercentile * static_cast<double>(k.size()));
        std::nth_element(k.begin(), k.begin() + idx, k.end());
        t.k_ref_ = std::max(-k[static_cast<std::size_t>(idx)], 1e-3);
    }
    t.concavity_cost_.resize(nv);
    for (std::size_t i = 0; i < nv; ++i)
        t.concavity_cost_[i] = 1.0 - std::clamp(-t.k_min_[static_cast<Eigen::Index>(i)] / t.k_ref_, 0.0, 1.0);
    t.positions_ = std::move(m.positions);
    t.triangles_ = std::move(m.triangles);
    t.bvh_ = std::make_unique<TriangleBvh>(MeshArrays{t.positions_, t.triangles_});
    t.g_.assign(nv, 0.0);
    t.parent_.assign(nv, -1);
    t.seen_.assign(nv, 0);
    t.closed_.assign(nv, 0);
    t.snap_seen_.assign(nv, 0);
    return t;
}

Result<int> MarginTracer::nearest_vertex(const Eigen::Vector3d& p) const {
    if (!p.allFinite()) return make_error(ErrorCode::InvalidInput, "margin: a pick is not a finite point");
    auto cp = bvh_->closest_point(p);
    if (!cp) return make_error(ErrorCode::InvalidInput, "margin: the mesh has no triangles");
    if (cp->distance > options_.max_pick_distance_mm)
        return make_error(ErrorCode::InvalidInput, "margin: the point is " + std::to_string(cp->distance) +
                                                       " mm from the mesh (at most " +
                                                       std::to_string(options_.max_pick_distance_mm) +
                                                       " mm); pick on the surface");
    const auto& f = triangles_[cp->triangle];
    int best = static_cast<int>(f[0]);
    double bd = std::numeric_limits<double>::infinity();
    for (int k = 0; k < 3; ++k) {
        const double d = (positions_[f[k]] - cp->point).squaredNorm();
        if (d < bd) {
            bd = d;
            best = static_cast<int>(f[k]);
        }
    }
    return best;
}

int MarginTracer::snap_pick(int vertex) {
    if (!(options_.pick_snap_mm > 0.0)) return vertex;
    if (++snap_stamp_ == 0) {
        std::fill(snap_seen_.begin(), snap_seen_.end(), 0);
        snap_stamp_ = 1;
    }
    const Eigen::Vector3d c = positions_[static_cast<std::size_t>(vertex)];
    const double r2 = options_.pick_snap_mm * options_.pick_snap_mm;
    int best = vertex;
    double best_cost = concavity_cost_[static_cast<std::size_t>(vertex)], best_d = 0.0;
    std::vector<int> stack{vertex};
    snap_seen_[static_cast<std::size_t>(vertex)] = snap_stamp_;
    while (!stack.empty()) {
        const int v = stack.back();
        stack.pop_back();
        const auto sv = static_cast<std::size_t>(v);
        const double d = (positions_[sv] - c).squaredNorm();
        if (concavity_cost_[sv] < best_cost - 1e-12 || (concavity_cost_[sv] <= best_cost + 1e-12 && d < best_d)) {
            best = v;
            best_cost = concavity_cost_[sv];
            best_d = d;
        }
        for (int k = adj_offset_[sv]; k < adj_offset_[sv + 1]; ++k) {
            const int w = adj_[static_cast<std::size_t>(k)];
            const auto sw = static_cast<std::size_t>(w);
            if (snap_seen_[sw] == snap_stamp_ || (positions_[sw] - c).squaredNorm() > r2) continue;
            snap_seen_[sw] = snap_stamp_;
            stack.push_back(w);
        }
    }
    return best;
}

Result<std::vector<int>> MarginTracer::search_in(int source, int goal, double radius) {
    const Eigen::Vector3d& pa = positions_[static_cast<std::size_t>(source)];
    const Eigen::Vector3d& pb = positions_[static_cast<std::size_t>(goal)];
    const double wa = options_.weight_goal_direction, wb = options_.weight_distance;
    const double wc = options_.weight_continuity, wd = options_.weight_curvature;
    if (++stamp_ == 0) {  // wrapped: clear once every 2^32 queries
        std::fill(seen_.begin(), seen_.end(), 0);
        std::fill(closed_.begin(), closed_.end(), 0);
        stamp_ = 1;
    }
    using Item = std::pair<double, int>;
    std::priority_queue<Item, std::vector<Item>, std::greater<>> open;
    g_[static_cast<std::size_t>(source)] = 0.0;
    parent_[static_cast<std::size_t>(source)] = -1;
    seen_[static_cast<std::size_t>(source)] = stamp_;
    open.emplace(wb * (pb - pa).norm(), source);
    last_expanded_ = 0;
    while (!open.empty()) {
        const auto [f, u] = open.top();
        open.pop();
        const auto su = static_cast<std::size_t>(u);
        if (closed_[su] == stamp_) continue;
        closed_[su] = stamp_;
        ++last_expanded_;
        if (u == goal) {
            std::vector<int> path;
            for (int v = goal; v >= 0; v = parent_[static_cast<std::size_t>(v)]) path.push_back(v);
            std::reverse(path.begin(), path.end());
            return path;
        }
        const Eigen::Vector3d& xu = positions_[su];
        Eigen::Vector3d to_goal = pb - xu;
        const double dg = to_goal.norm();
        if (dg > 0.0) to_goal /= dg;
        Eigen::Vector3d prev = Eigen::Vector3d::Zero();
        if (parent_[su] >= 0) prev = (xu - positions_[static_cast<std::size_t>(parent_[su])]).normalized();
        for (int k = adj_offset_[su]; k < adj_offset_[su + 1]; ++k) {
            const int v = adj_[static_cast<std::size_t>(k)];
            const auto sv = static_cast<std::size_t>(v);
            if (closed_[sv] == stamp_) continue;
            const Eigen::Vector3d& xv = positions_[sv];
            if (v != goal && point_segment_distance(xv, pa, pb) > radius) continue;
            const Eigen::Vector3d step = xv - xu;
            const double len = step.norm();
            if (!(len > 0.0)) continue;
            const Eigen::Vector3d d = step / len;
            const double f_dir1 = 0.5 * (1.0 - d.dot(to_goal));
            const double f_dir2 = parent_[su] >= 0 ? 0.5 * (1.0 - d.dot(prev)) : 0.0;
            const double cost = len * (wb + wa * f_dir1 + wc * f_dir2 + wd * concavity_cost_[sv]);
            const double gv = g_[su] + cost;
            if (seen_[sv] != stamp_ || gv < g_[sv]) {
                seen_[sv] = stamp_;
                g_[sv] = gv;
                parent_[sv] = u;
                open.emplace(gv + wb * (pb - xv).norm(), v);
            }
        }
    }
    return make_error(ErrorCode::NotFound, "margin: no path within the corridor");
}

Result<std::vector<int>> MarginTracer::search(int source, int goal) {
    if (component_[static_cast<std::size_t>(source)] != component_[static_cast<std::size_t>(goal)])
        return make_error(ErrorCode::InvalidInput, "the two points are on different parts of the mesh");
    if (source == goal) return std::vector<int>{source};
    const double seg = (positions_[static_cast<std::size_t>(goal)] - positions_[static_cast<std::size_t>(source)]).norm();
    const double r = std::max(options_.corridor_min_mm, options_.corridor_factor * seg);
    for (double radius : {r, 4.0 * r, std::numeric_limits<double>::infinity()}) {
        auto p = search_in(source, goal, radius);
        if (p) return p;
    }
    return make_error(ErrorCode::NotFound, "no path was found between the two points");
}

Result<std::vector<Eigen::Vector3d>> MarginTracer::path(const Eigen::Vector3d& from, const Eigen::Vector3d& to) {
    auto a = nearest_vertex(from);
    if (!a) return a.error();
    auto b = nearest_vertex(to);
    if (!b) return b.error();
    auto p = search(snap_pick(*a), snap_pick(*b));
    if (!p) return make_error(p.error().code, "margin: " + p.error().message);
    std::vector<Eigen::Vector3d> out;
    out.reserve(p->size());
    for (int v : *p) out.push_back(positions_[static_cast<std::size_t>(v)]);
    return out;
}

Result<MarginLine> MarginTracer::trace_closed(const std::vector<Eigen::Vector3d>& picks) {
    const std::size_t n = picks.size();
    if (n < 3)
        return make_error(ErrorCode::InvalidInput, "margin: " + std::to_string(n) +
                                                       " picks given; place at least 3 points around the tooth");
    std::vector<int> verts(n);
    for (std::size_t i = 0; i < n; ++i) {
        auto v = nearest_vertex(picks[i]);
        if (!v) return make_error(v.error().code, "pick " + std::to_string(i + 1) + ": " + v.error().message);
        verts[i] = snap_pick(*v);
    }
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t j = (i + 1) % n;
        if (component_[static_cast<std::size_t>(verts[i])] != component_[static_cast<std::size_t>(verts[j])])
            return make_error(ErrorCode::InvalidInput, "the margin cannot close: pick " + std::to_string(i + 1) +
                                                           " and pick " + std::to_string(j + 1) +
                                                           " are on different parts of the mesh");
    }
    if (cache_.size() > 4 * n + 64) cache_.clear();
    std::vector<Eigen::Vector3d> loop;
    for (std::size_t i = 0; i < n; ++i) {
        const std::size_t j = (i + 1) % n;
        const auto key = std::make_pair(verts[i], verts[j]);
        auto it = cache_.find(key);
        if (it == cache_.end()) {
            auto p = search(verts[i], verts[j]);
            if (!p)
                return make_error(p.error().code, "the margin cannot close between pick " + std::to_string(i + 1) +
                                                      " and pick " + std::to_string(j + 1) + ": " + p.error().message);
            it = cache_.emplace(key, std::move(*p)).first;
        }
        // Each sub-path without its last vertex (the next sub-path starts there).
        for (std::size_t k = 0; k + 1 < it->second.size(); ++k)
            loop.push_back(positions_[static_cast<std::size_t>(it->second[k])]);
    }
    if (loop.size() < 3)
        return make_error(ErrorCode::InvalidInput, "margin: the picks are too close together to enclose anything");
    MarginLine line;
    line.points = resample_closed(loop, options_.sample_spacing_mm);
    project_on_surface(line.points, *bvh_);
    smooth_on_surface(line.points, *bvh_, options_.smoothing_iterations);
    int a = -1, b = -1;
    if (closed_polyline_self_crosses(line.points, &a, &b))
        return make_error(ErrorCode::InvalidInput,
                          "margin: the loop crosses itself (near " + std::to_string(a) + " and " + std::to_string(b) +
                              " of " + std::to_string(line.points.size()) +
                              " points); place the picks in order around the tooth");
    line.length_mm = closed_polyline_length(line.points);
    line.pick_points.resize(n);
    for (std::size_t i = 0; i < n; ++i) {
        double best = std::numeric_limits<double>::infinity();
        for (std::size_t k = 0; k < line.points.size(); ++k) {
            const double d = (line.points[k] - picks[i]).squaredNorm();
            if (d < best) {
                best = d;
                line.pick_points[i] = static_cast<int>(k);
            }
        }
    }
    return line;
}

Result<MarginLine> trace_margin(const TriMesh& mesh, const std::vector<Eigen::Vector3d>& picks,
                                const MarginOptions& options) {
    auto t = MarginTracer::create(mesh, options);
    if (!t) return t.error();
    return t->trace_closed(picks);
}

}  // namespace crownprep::geo
