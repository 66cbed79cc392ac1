#include "geometry/cut/cut_along_polyline.h"

#include <algorithm>
#include <cmath>
#include <limits>
#include <map>
#include <queue>
#include <string>

#include "geometry/spatial/bvh.h"

namespace crownprep::geo {

namespace {

using VH = TriMesh::VertexHandle;
using FH = TriMesh::FaceHandle;

Eigen::Vector3d pos(const TriMesh& m, VH v) { return to_eigen(m.point(v)); }

/// The loop path being built (thread-local so that nested helpers can keep it consistent): when an
/// edge already on it is split, the new vertex joins the path between the edge's ends.
thread_local std::vector<VH>* t_path = nullptr;

VH split_edge(TriMesh& m, VH a, VH b, const Eigen::Vector3d& p) {
    const VH nv = m.add_vertex(to_point(p));
    m.split(m.edge_handle(m.find_halfedge(a, b)), nv);
    if (t_path) {
        auto& path = *t_path;
        for (std::size_t k = 0; k + 1 < path.size(); ++k)
            if ((path[k] == a && path[k + 1] == b) || (path[k] == b && path[k + 1] == a)) {
                path.insert(path.begin() + static_cast<std::ptrdiff_t>(k) + 1, nv);
                break;
            }
    }
    return nv;
}

/// Inserts a point given by barycentric weights in face `f` (corners c[0..2]); snaps to a corner
/// or onto an edge when close. Returns the vertex standing for the point.
VH insert_in_face(TriMesh& m, FH f, const std::array<VH, 3>& c, Eigen::Vector3d w, double snap, int& inserted) {
    w = w.cwiseMax(0.0);
    w /= w.sum();
    for (int k = 0; k < 3; ++k)
        if (w[k] > 1.0 - snap) return c[static_cast<std::size_t>(k)];
    int k_small = -1;
    for (int k = 0; k < 3; ++k)
        if (w[k] < snap && (k_small < 0 || w[k] < w[k_small])) k_small = k;
    if (k_small >= 0) {
        // On the edge opposite corner k_small.
        const VH a = c[static_cast<std::size_t>((k_small + 1) % 3)], b = c[static_cast<std::size_t>((k_small + 2) % 3)];
        const double wa = w[(k_small + 1) % 3], wb = w[(k_small + 2) % 3];
        const Eigen::Vector3d p = (wa * pos(m, a) + wb * pos(m, b)) / (wa + wb);
        const VH nv = split_edge(m, a, b, p);
        ++inserted;
        return nv;
    }
    const Eigen::Vector3d p = w[0] * pos(m, c[0]) + w[1] * pos(m, c[1]) + w[2] * pos(m, c[2]);
    const VH nv = m.add_vertex(to_point(p));
    m.split(f, nv);
    ++inserted;
    return nv;
}

std::array<VH, 3> corners(const TriMesh& m, FH f) {
    std::array<VH, 3> c;
    int k = 0;
    for (VH v : m.fv_range(f)) c[static_cast<std::size_t>(k++)] = v;
    return c;
}

/// Barycentric weights of the projection of p onto the plane of triangle (a, b, c).
Eigen::Vector3d barycentric(const Eigen::Vector3d& p, const Eigen::Vector3d& a, const Eigen::Vector3d& b,
                            const Eigen::Vector3d& c) {
    const Eigen::Vector3d v0 = b - a, v1 = c - a, v2 = p - a;
    const double d00 = v0.dot(v0), d01 = v0.dot(v1), d11 = v1.dot(v1), d20 = v2.dot(v0), d21 = v2.dot(v1);
    const double den = d00 * d11 - d01 * d01;
    if (!(std::abs(den) > 0.0)) return {-1, -1, -1};
    const double v = (d11 * d20 - d01 * d21) / den, w = (d00 * d21 - d01 * d20) / den;
    return {1.0 - v - w, v, w};
}

/// Walks from `v` over the surface to `target` (a point, or the vertex `target_vertex` when valid)
/// along the intersection with the plane through v spanned by the direction to the target and the
/// surface normal, splitting the edges it crosses. Appends the vertices it reaches to `path`.
Result<VH> plane_walk(TriMesh& m, VH v, const Eigen::Vector3d& target, VH target_vertex, double snap,
                      std::vector<VH>& path, int& inserted) {
    std::vector<VH> visited;  // this walk's vertices: coming back to one means we circle the target
    // The vertex this walk came from: v's faces that hold it are behind the walk and never give
    // the next step. At a crease the vertex normal swings so far from one step to the next that
    // the cutting plane crossed back into the face just crossed, and the walk zigzagged towards a
    // crease vertex in ever smaller splits (sample seed 3: 90 vertices, down to 1e-5 mm apart, for
    // one 0.13 mm step). With nothing ahead, the walk steps along the edge nearest the target.
    VH prev;
    const double start_distance = (target - pos(m, v)).norm();
    for (int step = 0; step < 200; ++step) {
        // Wandering off (a crease or a fold misleads the plane): let the graph walk take over.
        if ((target - pos(m, v)).norm() > 1.5 * start_distance + 1e-9)
            return make_error(ErrorCode::Internal, "cut: the walk along the loop wandered off");
        if (target_vertex.is_valid() && v == target_vertex) return v;
        const Eigen::Vector3d xv = pos(m, v);
        if (target_vertex.is_valid()) {
            for (VH w : m.vv_range(v))
                if (w == target_vertex) {
                    path.push_back(w);
                    return w;
                }
        }
        Eigen::Vector3d n = Eigen::Vector3d::Zero();
        for (FH f : m.vf_range(v)) {
            const auto c = corners(m, f);
            n += (pos(m, c[1]) - pos(m, c[0])).cross(pos(m, c[2]) - pos(m, c[0]));
        }
        if (!(n.norm() > 0.0)) return make_error(ErrorCode::Internal, "cut: a vertex on the loop has no area");
        n.normalize();
        const Eigen::Vector3d to = target - xv;
        if (!target_vertex.is_valid() && to.norm() < 1e-12) return v;
        // Is the target inside a face of v's one-ring?
        if (!target_vertex.is_valid()) {
            FH best_face;
            double best_score = -std::numeric_limits<double>::infinity();
            Eigen::Vector3d best_w;
            for (FH f : m.vf_range(v)) {
                const auto c = corners(m, f);
                const Eigen::Vector3d p0 = pos(m, c[0]), p1 = pos(m, c[1]), p2 = pos(m, c[2]);
                const Eigen::Vector3d w = barycentric(target, p0, p1, p2);
                // Only a face the target is close to (not one whose plane it merely projects into).
                const Eigen::Vector3d fn = (p1 - p0).cross(p2 - p0).normalized();
                const double extent = std::max({(p1 - p0).norm(), (p2 - p1).norm(), (p0 - p2).norm()});
                if (std::abs(fn.dot(target - p0)) > 0.5 * extent) continue;
                const double score = w.minCoeff();
                if (score > best_score) {
                    best_score = score;
                    best_face = f;
                    best_w = w;
                }
            }
            if (best_face.is_valid() && best_score >= -1e-9) {
                const auto c = corners(m, best_face);
                const VH nv = insert_in_face(m, best_face, c, best_w, snap, inserted);
                if (nv != v) path.push_back(nv);
                return nv;
            }
        }
        Eigen::Vector3d dir = to - to.dot(n) * n;
        if (!(dir.norm() > 0.0)) dir = to;
        dir.normalize();
        const Eigen::Vector3d plane = dir.cross(n);  // normal of the cutting plane through v
        // Candidates: a one-ring vertex on the plane, or a crossing of an opposite edge, ahead of v.
        double best_align = -2.0;
        VH go_to;
        VH split_a, split_b;
        double split_lambda = 0.0;
        for (auto h : m.voh_range(v)) {
            if (m.is_boundary(h)) continue;
            const VH a = m.to_vertex_handle(h);
            const VH b = m.to_vertex_handle(m.next_halfedge_handle(h));
            if (prev.is_valid() && (a == prev || b == prev)) continue;  // a face behind the walk
            const Eigen::Vector3d xa = pos(m, a), xb = pos(m, b);
            const double scale = std::max((xa - xv).norm(), (xb - xv).norm());
            const double sa = plane.dot(xa - xv), sb = plane.dot(xb - xv);
            const double tiny = 1e-12 * scale;
            for (auto [x, s, vh] : {std::tuple{xa, sa, a}, std::tuple{xb, sb, b}}) {
                if (std::abs(s) <= tiny && (x - xv).dot(dir) > 0.0) {
                    const double al = (x - xv).normalized().dot(dir);
                    if (al > best_align) {
                        best_align = al;
                        go_to = vh;
                        split_a.reset();
                    }
                }
            }
            if ((sa > tiny && sb < -tiny) || (sa < -tiny && sb > tiny)) {
                const double lam = sa / (sa - sb);
                const Eigen::Vector3d x = xa + lam * (xb - xa);
                if ((x - xv).dot(dir) <= 0.0) continue;
                const double al = (x - xv).normalized().dot(dir);
                if (al > best_align) {
                    best_align = al;
                    if (lam < snap) go_to = a, split_a.reset();
                    else if (lam > 1.0 - snap) go_to = b, split_a.reset();
                    else go_to.reset(), split_a = a, split_b = b, split_lambda = lam;
                }
            }
        }
        VH next;
        if (split_a.is_valid()) {
            const Eigen::Vector3d x = (1.0 - split_lambda) * pos(m, split_a) + split_lambda * pos(m, split_b);
            next = split_edge(m, split_a, split_b, x);
            ++inserted;
        } else if (go_to.is_valid()) {
            next = go_to;
        } else {
            // No forward crossing (a folded or very non-planar one-ring): step along the existing
            // edge that gets closest to the target, if it gets closer at all.
            double best_d = (target - xv).norm();
            for (VH w : m.vv_range(v)) {
                const double d = (target - pos(m, w)).norm();
                if (w != prev && d < best_d) best_d = d, next = w;
            }
            if (!next.is_valid()) {
                // v is the vertex nearest the target: when the target is within one ring edge, v stands for it.
                double ring = 0.0;
                for (VH w : m.vv_range(v)) ring = std::max(ring, (pos(m, w) - xv).norm());
                if (!target_vertex.is_valid() && (target - xv).norm() <= ring) return v;
                return make_error(ErrorCode::Internal, "cut: the walk along the loop found no way forward");
            }
        }
        if (std::find(visited.begin(), visited.end(), next) != visited.end()) {
            // Circling a target that lies in no face of the rings reached (snapping stepped over it):
            // the current vertex stands for it when the target is within its one ring. Anything
            // farther means the walk is lost (returning v anyway left every later walk starting off
            // the loop, each missing its target by more): let the graph walk take over.
            double ring = 0.0;
            for (VH w : m.vv_range(v)) ring = std::max(ring, (pos(m, w) - xv).norm());
            if (target_vertex.is_valid() || (target - xv).norm() > ring)
                return make_error(ErrorCode::Internal,
                                  "cut: the walk along the loop went in circles");
            return v;
        }
        visited.push_back(v);
        prev = v;
        path.push_back(next);
        v = next;
    }
    return make_error(ErrorCode::Internal, "cut: the walk along the loop did not arrive");
}

/// Fallback when the plane walk fails: insert the target into the nearest face within reach (found
/// by a local search from v) and join v to it along existing edges by a local Dijkstra.
Result<VH> graph_walk(TriMesh& m, VH v, const Eigen::Vector3d& target, VH target_vertex, double snap,
                      std::vector<VH>& path, int& inserted) {
    const Eigen::Vector3d xv = pos(m, v);
    const double reach = 3.0 * (target - xv).norm() + 1e-9;
    // Local vertex set within reach of v (graph-connected).
    std::map<int, double> dist{{v.idx(), 0.0}};
    std::map<int, int> parent;
    std::priority_queue<std::pair<double, int>, std::vector<std::pair<double, int>>, std::greater<>> q;
    q.emplace(0.0, v.idx());
    while (!q.empty()) {
        auto [d, u] = q.top();
        q.pop();
        if (d > dist[u]) continue;
        for (VH w : m.vv_range(VH(u))) {
            if ((pos(m, w) - xv).norm() > reach) continue;
            const double nd = d + (pos(m, w) - pos(m, VH(u))).norm();
            auto it = dist.find(w.idx());
            if (it == dist.end() || nd < it->second) {
                dist[w.idx()] = nd;
                parent[w.idx()] = u;
                q.emplace(nd, w.idx());
            }
        }
    }
    VH goal = target_vertex;
    if (!goal.is_valid()) {
        FH best;
        double best_d = std::numeric_limits<double>::infinity();
        Eigen::Vector3d best_w;
        for (const auto& [vi, d] : dist) {
            (void)d;
            for (FH f : m.vf_range(VH(vi))) {
                const auto c = corners(m, f);
                Eigen::Vector3d w = barycentric(target, pos(m, c[0]), pos(m, c[1]), pos(m, c[2])).cwiseMax(0.0);
                if (!(w.sum() > 0.0)) continue;
                w /= w.sum();
                const Eigen::Vector3d q2 = w[0] * pos(m, c[0]) + w[1] * pos(m, c[1]) + w[2] * pos(m, c[2]);
                const double dd = (q2 - target).norm();
                if (dd < best_d) best_d = dd, best = f, best_w = w;
            }
        }
        if (!best.is_valid()) return make_error(ErrorCode::Internal, "cut: the next loop point is out of reach");
        goal = insert_in_face(m, best, corners(m, best), best_w, snap, inserted);
        // The insertion may have added edges: redo the local Dijkstra through the new vertex.
        return graph_walk(m, v, pos(m, goal), goal, snap, path, inserted);
    }
    if (!dist.count(goal.idx())) return make_error(ErrorCode::Internal, "cut: the next loop point is out of reach");
    std::vector<VH> seg;
    for (int u = goal.idx(); u != v.idx(); u = parent[u]) seg.push_back(VH(u));
    path.insert(path.end(), seg.rbegin(), seg.rend());
    return goal;
}

Result<VH> walk(TriMesh& m, VH v, const Eigen::Vector3d& target, VH target_vertex, double snap,
                std::vector<VH>& path, int& inserted) {
    const std::size_t mark = path.size();
    auto r = plane_walk(m, v, target, target_vertex, snap, path, inserted);
    if (r) return r;
    // Keep what the plane walk inserted (it is valid mesh surgery), but finish from the vertex of
    // its path nearest the target, not from where it got to: a walk that wandered off has gone
    // past the target, and finishing from there left its overshoot on the loop as a spike out and
    // back (sample seed 3's fused tooth, with its points off the surface: 0.26 mm).
    std::size_t at = path.size() - 1;
    while (at >= mark && path[at] != v) --at;  // v, even if a split shifted it
    if (path[at] != v)
        return graph_walk(m, path.back(), target, target_vertex, snap, path, inserted);
    std::size_t nearest = at;
    for (std::size_t k = at + 1; k < path.size(); ++k)
        if ((pos(m, path[k]) - target).norm() < (pos(m, path[nearest]) - target).norm())
            nearest = k;
    path.resize(nearest + 1);
    return graph_walk(m, path.back(), target, target_vertex, snap, path, inserted);
}

MeshArrays part_arrays(const TriMesh& m, const std::vector<int>& label, int want, bool equal) {
    MeshArrays out;
    std::vector<int> remap(m.n_vertices(), -1);
    for (FH f : m.faces()) {
        const int l = label[static_cast<std::size_t>(f.idx())];
        if ((l == want) != equal) continue;
        std::array<std::uint32_t, 3> tri{};
        int k = 0;
        for (VH v : m.fv_range(f)) {
            int& r = remap[static_cast<std::size_t>(v.idx())];
            if (r < 0) {
                r = static_cast<int>(out.positions.size());
                out.positions.push_back(pos(m, v));
            }
            tri[static_cast<std::size_t>(k++)] = static_cast<std::uint32_t>(r);
        }
        out.triangles.push_back(tri);
    }
    return out;
}

double area_of(const MeshArrays& a) {
    double s = 0.0;
    for (const auto& t : a.triangles)
        s += 0.5 * (a.positions[t[1]] - a.positions[t[0]]).cross(a.positions[t[2]] - a.positions[t[0]]).norm();
    return s;
}

}  // namespace

Result<CutResult> cut_along_polyline(const TriMesh& mesh, const std::vector<Eigen::Vector3d>& loop_in,
                                     const CutOptions& options) {
    MeshArrays arrays = to_arrays(mesh);
    if (arrays.num_triangles() == 0) return make_error(ErrorCode::InvalidInput, "cut: the mesh is empty");
    if (!(options.snap_fraction >= 0.0 && options.snap_fraction < 0.34))
        return make_error(ErrorCode::InvalidInput, "cut: snap_fraction must be in [0, 0.34)");
    std::vector<Eigen::Vector3d> loop = loop_in;
    if (loop.size() >= 2 && (loop.front() - loop.back()).norm() < 1e-9) loop.pop_back();
    if (loop.size() < 3)
        return make_error(ErrorCode::InvalidInput, "cut: the loop has " + std::to_string(loop.size()) +
                                                       " points; a closed loop needs at least 3");
    for (std::size_t i = 0; i < loop.size(); ++i)
        if (!loop[i].allFinite())
            return make_error(ErrorCode::InvalidInput, "cut: loop point " + std::to_string(i) + " is not finite");
    {
        std::vector<double> seg;
        for (std::size_t i = 0; i + 1 < loop.size(); ++i) seg.push_back((loop[i + 1] - loop[i]).norm());
        std::nth_element(seg.begin(), seg.begin() + static_cast<std::ptrdiff_t>(seg.size() / 2), seg.end());
        const double median = seg[seg.size() / 2];
        const double gap = (loop.back() - loop.front()).norm();
        if (gap > std::max(options.max_closing_gap_factor * median, 0.5))
            return make_error(ErrorCode::InvalidInput,
                              "cut: the loop does not close: its last point is " + std::to_string(gap) +
                                  " mm from its first (segments are ~" + std::to_string(median) +
                                  " mm); pass a closed loop (e.g. a traced margin)");
    }
    auto built = build_trimesh(arrays);
    if (!built) return built.error();
    TriMesh m = std::move(*built);
    const TriangleBvh bvh(arrays);
    for (std::size_t i = 0; i < loop.size(); ++i) {
        auto cp = bvh.closest_point(loop[i]);
        if (!cp || cp->distance > options.max_distance_from_surface_mm)
            return make_error(ErrorCode::InvalidInput,
                              "cut: loop point " + std::to_string(i) + " is " +
                                  (cp ? std::to_string(cp->distance) : std::string("?")) +
                                  " mm from the surface; the loop must lie on the mesh");
        // Every point onto the surface, not only the first: the walks aim at the points, and one
        // below a convex vertex (a scan's margin on the fused tooth, up to 0.08 mm inside) lies in
        // no face of that vertex's ring, so the walk went on past it.
        loop[i] = cp->point;
    }

    CutResult result;
    std::vector<VH> path;
    t_path = &path;
    struct Reset {
        ~Reset() { t_path = nullptr; }
    } reset_path;
    {
        auto cp = bvh.closest_point(loop[0]);
        const FH f = m.face_handle(static_cast<int>(cp->triangle));
        const auto c = corners(m, f);
        const Eigen::Vector3d w = barycentric(cp->point, pos(m, c[0]), pos(m, c[1]), pos(m, c[2]));
        path.push_back(insert_in_face(m, f, c, w, options.snap_fraction, result.inserted_vertices));
    }
    const VH start = path.front();
    for (std::size_t i = 1; i <= loop.size(); ++i) {
        const bool closing = i == loop.size();
        auto r = walk(m, path.back(), closing ? pos(m, start) : loop[i], closing ? start : VH(),
                      options.snap_fraction, path, result.inserted_vertices);
        if (!r)
            return make_error(r.error().code, r.error().message + " (between loop points " + std::to_string(i - 1) +
                                                  " and " + std::to_string(i % loop.size()) +
                                                  "; resample the loop more densely)");
    }
    // Any consecutive pair that is not an edge (should not happen; guards against a split the
    // bookkeeping missed) is joined along existing edges.
    {
        t_path = nullptr;
        std::vector<VH> fixed;
        for (std::size_t k = 0; k < path.size(); ++k) {
            fixed.push_back(path[k]);
            if (k + 1 < path.size() && path[k] != path[k + 1] && !m.find_halfedge(path[k], path[k + 1]).is_valid()) {
                auto r = graph_walk(m, path[k], pos(m, path[k + 1]), path[k + 1], options.snap_fraction, fixed,
                                    result.inserted_vertices);
                if (!r) return make_error(ErrorCode::Internal, "cut: the loop could not be joined along mesh edges");
                fixed.pop_back();  // path[k + 1] is pushed by the next iteration
            }
        }
        path = std::move(fixed);
    }
    // path: start ... start. Drop the repeated end; check that no vertex repeats.
    if (path.size() >= 2 && path.back() == path.front()) path.pop_back();
    if (path.size() < 3) return make_error(ErrorCode::InvalidInput, "cut: the loop collapses to fewer than 3 vertices");
    {
        // Loop erasure: a walk that wandered and came back leaves a closed detour; drop it (the
        // remaining path still runs along mesh edges from point to point). The path is cyclic, and
        // erasing from a start that lies on a detour keeps the detour and drops the loop (a closing
        // walk that reaches the start through the first walk's second vertex leaves the spike
        // start-second-start): erase from three starts a third apart and keep the longest.
        auto erase_detours = [](const std::vector<VH>& walk, std::size_t first) {
            std::vector<VH> simple;
            std::map<int, std::size_t> at;
            for (std::size_t n = 0; n < walk.size(); ++n) {
                const VH v = walk[(first + n) % walk.size()];
                auto it = at.find(v.idx());
                if (it != at.end()) {
                    for (std::size_t k = it->second + 1; k < simple.size(); ++k)
                        at.erase(simple[k].idx());
                    simple.resize(it->second + 1);
                    continue;
                }
                at[v.idx()] = simple.size();
                simple.push_back(v);
            }
            return simple;
        };
        std::vector<VH> simple;
        for (std::size_t r = 0; r < 3; ++r) {
            auto s = erase_detours(path, r * path.size() / 3);
            if (s.size() > simple.size()) simple = std::move(s);
        }
        // A big erased detour means the loop itself touched: refuse rather than guess.
        if (simple.size() * 2 < path.size())
            return make_error(ErrorCode::InvalidInput,
                              "cut: the loop touches or crosses itself (" + std::to_string(path.size() - simple.size()) +
                                  " of " + std::to_string(path.size()) + " walk vertices in detours); pass a simple closed loop");
        path = std::move(simple);
        std::vector<int> ids;
        for (VH v : path) ids.push_back(v.idx());
        std::sort(ids.begin(), ids.end());
        if (std::adjacent_find(ids.begin(), ids.end()) != ids.end())
            return make_error(ErrorCode::InvalidInput,
                              "cut: the loop touches or crosses itself; pass a simple closed loop");
    }
    std::vector<char> cut(m.n_edges(), 0);
    for (std::size_t k = 0; k < path.size(); ++k) {
        const auto h = m.find_halfedge(path[k], path[(k + 1) % path.size()]);
        if (!h.is_valid()) return make_error(ErrorCode::Internal, "cut: an inserted loop edge is missing");
        cut[static_cast<std::size_t>(m.edge_handle(h).idx())] = 1;
    }
    // Label faces by flood fill across non-cut edges.
    std::vector<int> label(m.n_faces(), -1);
    int nlabels = 0;
    std::vector<FH> stack;
    for (FH s : m.faces()) {
        if (label[static_cast<std::size_t>(s.idx())] >= 0) continue;
        label[static_cast<std::size_t>(s.idx())] = nlabels;
        stack.push_back(s);
        while (!stack.empty()) {
            const FH f = stack.back();
            stack.pop_back();
            for (auto h : m.fh_range(f)) {
                if (cut[static_cast<std::size_t>(m.edge_handle(h).idx())]) continue;
                const FH g = m.opposite_face_handle(h);
                if (g.is_valid() && label[static_cast<std::size_t>(g.idx())] < 0) {
                    label[static_cast<std::size_t>(g.idx())] = nlabels;
                    stack.push_back(g);
                }
            }
        }
        ++nlabels;
    }
    const auto h0 = m.find_halfedge(path[0], path[1]);
    const FH left = m.face_handle(h0), right = m.opposite_face_handle(h0);
    if (!left.is_valid() || !right.is_valid())
        return make_error(ErrorCode::InvalidInput, "cut: the loop runs along the mesh boundary");
    const int la = label[static_cast<std::size_t>(left.idx())], lb = label[static_cast<std::size_t>(right.idx())];
    if (la == lb)
        return make_error(ErrorCode::InvalidInput,
                          "cut: the loop does not separate the mesh into two parts (is it on a handle, or "
                          "does it leave the surface through a hole?)");
    // Which side is the crown?
    int crown = -1;
    if (options.crown_point) {
        MeshArrays cur = part_arrays(m, label, -2, false);  // all faces, in face order
        const TriangleBvh b2(cur);
        auto cp = b2.closest_point(*options.crown_point);
        if (cp) crown = label[cp->triangle];
        if (crown != la && crown != lb)
            return make_error(ErrorCode::InvalidInput, "cut: crown_point is nearest a part the loop does not bound");
    } else {
        std::vector<char> touches(static_cast<std::size_t>(nlabels), 0);
        for (auto h : m.halfedges())
            if (m.is_boundary(h)) touches[static_cast<std::size_t>(label[static_cast<std::size_t>(m.opposite_face_handle(h).idx())])] = 1;
        if (touches[static_cast<std::size_t>(la)] != touches[static_cast<std::size_t>(lb)])
            crown = touches[static_cast<std::size_t>(la)] ? lb : la;
        else
            crown = area_of(part_arrays(m, label, la, true)) <= area_of(part_arrays(m, label, lb, true)) ? la : lb;
    }
    auto crown_mesh = build_trimesh(part_arrays(m, label, crown, true));
    if (!crown_mesh) return crown_mesh.error();
    auto rest_mesh = build_trimesh(part_arrays(m, label, crown, false));
    if (!rest_mesh) return rest_mesh.error();
    result.crown = std::move(*crown_mesh);
    result.rest = std::move(*rest_mesh);
    result.crown.update_normals();
    result.rest.update_normals();
    for (VH v : path) result.cut_loop.push_back(pos(m, v));
    return result;
}

}  // namespace crownprep::geo
