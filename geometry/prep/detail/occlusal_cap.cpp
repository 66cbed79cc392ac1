#include "geometry/prep/detail/occlusal_cap.h"

#include <algorithm>
#include <cmath>
#include <string>

#include "geometry/prep/detail/axis_frame.h"

namespace crownprep::geo::prep_detail {

namespace {

using Vec2 = Eigen::Vector2d;

/// A planar triangulation under point and segment insertion by splitting (no flips, so every
/// original triangle keeps its sub-triangles and the surface they lie on).
class SplitTriangulation {
  public:
    SplitTriangulation(const OcclusalField& field, double snap) : field_(field), snap_(snap) {
        xy_ = field.xy();
        src_.resize(xy_.size());
        for (std::size_t v = 0; v < xy_.size(); ++v)
            src_[v].top_vertex = static_cast<std::int32_t>(v);
        tv_ = field.triangles();
        tn_ = field.neighbours();
        orig_.resize(tv_.size());
        for (std::uint32_t t = 0; t < tv_.size(); ++t) orig_[t] = t;
        cons_.assign(tv_.size(), 0);
        vt_.assign(xy_.size(), kNone);
        for (std::uint32_t t = 0; t < tv_.size(); ++t)
            for (auto v : tv_[t]) vt_[v] = t;
    }

    /// Inserts the loop; fills `chain` with the loop's vertices in order.
    Result<void> insert_loop(const std::vector<Vec2>& loop,
                             const std::vector<OcclusalField::Hit>& hits,
                             std::vector<CapLoopPoint>& chain) {
        const std::size_t n = loop.size();
        auto first = insert_point(loop[0], hits[0].triangle);
        if (!first) return first.error();
        std::uint32_t start = *first;
        chain.push_back({start, 0.0});
        std::uint32_t s = start;
        for (std::size_t k = 0; k < n; ++k) {
            const bool closing = (k + 1 == n);
            const Vec2 q = closing ? xy_[start] : loop[k + 1];
            const Vec2 from = xy_[s];
            const double p0 = static_cast<double>(k), p1 = static_cast<double>(k + 1);
            auto param_of = [&](const Vec2& x) {
                const Vec2 d = q - from;
                const double dd = d.squaredNorm();
                const double t = dd > 0 ? std::clamp((x - from).dot(d) / dd, 0.0, 1.0) : 1.0;
                return p0 + t * (p1 - p0);
            };
            int guard = 0;
            while (true) {
                if (++guard > 100000)
                    return make_error(ErrorCode::Internal,
                                      "occlusal cap: the boundary insertion did not terminate");
                std::uint32_t next = kNone;
                bool reached = false;
                auto step = walk_step(s, q, closing ? start : kNone, next, reached);
                if (!step) return step.error();
                if (next != s) {
                    mark_constrained(s, next);
                    if (!reached) chain.push_back({next, param_of(xy_[next])});
                }
                s = next;
                if (reached) break;
            }
            if (!closing) chain.push_back({s, p1});
        }
        // Remove repeats (a loop point that snapped onto the vertex the walk was already at).
        std::vector<CapLoopPoint> clean;
        for (const auto& c : chain)
            if (clean.empty() || clean.back().vertex != c.vertex) clean.push_back(c);
        while (clean.size() > 1 && clean.back().vertex == clean.front().vertex) clean.pop_back();
        chain.swap(clean);
        return {};
    }

    /// Keeps the triangles reachable from the one holding the origin without crossing the loop.
    Result<OcclusalCap> extract(std::vector<CapLoopPoint> chain) const {
        std::uint32_t seed = kNone;
        for (std::uint32_t t = 0; t < tv_.size() && seed == kNone; ++t) {
            const Vec2 o = Vec2::Zero();
            if (orient2d(xy_[tv_[t][0]], xy_[tv_[t][1]], o) >= 0 &&
                orient2d(xy_[tv_[t][1]], xy_[tv_[t][2]], o) >= 0 &&
                orient2d(xy_[tv_[t][2]], xy_[tv_[t][0]], o) >= 0)
                seed = t;
        }
        if (seed == kNone)
            return make_error(ErrorCode::InvalidInput,
                              "preparation: the occlusal surface is not seen from above where the "
                              "axis meets it (a hole in the top surface at the axis)");
        std::vector<char> in(tv_.size(), 0);
        std::vector<std::uint32_t> stack{seed};
        in[seed] = 1;
        while (!stack.empty()) {
            const std::uint32_t t = stack.back();
            stack.pop_back();
            for (int k = 0; k < 3; ++k) {
                if (cons_[t] & (1u << k)) continue;
                const std::int32_t u = tn_[t][static_cast<std::size_t>(k)];
                if (u < 0)
                    return make_error(
                        ErrorCode::InvalidInput,
                        "preparation: the occlusal cap reaches the edge of the surface "
                        "seen from above (an overhang or a gap in the occlusal "
                        "surface inside the occlusal boundary)");
                if (!in[static_cast<std::size_t>(u)]) {
                    in[static_cast<std::size_t>(u)] = 1;
                    stack.push_back(static_cast<std::uint32_t>(u));
                }
            }
        }
        OcclusalCap cap;
        std::vector<std::int32_t> id(xy_.size(), -1);
        auto use = [&](std::uint32_t v) {
            if (id[v] < 0) {
                id[v] = static_cast<std::int32_t>(cap.vertices.size());
                cap.vertices.push_back(src_[v]);
            }
            return static_cast<std::uint32_t>(id[v]);
        };
        for (std::uint32_t t = 0; t < tv_.size(); ++t)
            if (in[t]) cap.triangles.push_back({use(tv_[t][0]), use(tv_[t][1]), use(tv_[t][2])});
        for (auto& c : chain) {
            if (id[c.vertex] < 0)
                return make_error(ErrorCode::Internal,
                                  "occlusal cap: a boundary vertex is not on the cap");
            c.vertex = static_cast<std::uint32_t>(id[c.vertex]);
        }
        cap.boundary = std::move(chain);
        return cap;
    }

  private:
    static constexpr std::uint32_t kNone = 0xffffffffu;

    int index_in(std::uint32_t t, std::uint32_t v) const {
        for (int k = 0; k < 3; ++k)
            if (tv_[t][static_cast<std::size_t>(k)] == v) return k;
        return -1;
    }

    CapSource source_at(const Vec2& p, std::uint32_t current_triangle) const {
        CapSource s;
        const std::uint32_t o = orig_[current_triangle];
        const auto& t = field_.triangles()[o];
        const Vec2 &a = field_.xy()[t[0]], &b = field_.xy()[t[1]], &c = field_.xy()[t[2]];
        const double area = orient2d(a, b, c);
        Eigen::Vector3d w(orient2d(p, b, c) / area, orient2d(a, p, c) / area,
                          orient2d(a, b, p) / area);
        w = w.cwiseMax(0.0);
        w /= w.sum();
        s.triangle = o;
        s.bary = w;
        return s;
    }

    std::uint32_t add_vertex(const Vec2& p, std::uint32_t current_triangle) {
        xy_.push_back(p);
        src_.push_back(source_at(p, current_triangle));
        vt_.push_back(current_triangle);
        return static_cast<std::uint32_t>(xy_.size() - 1);
    }

    void set_nb(std::int32_t t, std::uint32_t old_nb, std::uint32_t new_nb) {
        if (t < 0) return;
        for (auto& x : tn_[static_cast<std::size_t>(t)])
            if (x == static_cast<std::int32_t>(old_nb)) x = static_cast<std::int32_t>(new_nb);
    }

    /// Splits triangle t at the new vertex p (strictly inside).
    void split_triangle(std::uint32_t t, std::uint32_t p) {
        const auto v = tv_[t];
        const auto nb = tn_[t];
        const std::uint8_t c = cons_[t];
        const std::uint32_t t1 = static_cast<std::uint32_t>(tv_.size()), t2 = t1 + 1;
        tv_[t] = {v[0], v[1], p};
        tv_.push_back({v[1], v[2], p});
        tv_.push_back({v[2], v[0], p});
        tn_[t] = {nb[0], static_cast<std::int32_t>(t1), static_cast<std::int32_t>(t2)};
        tn_.push_back({nb[1], static_cast<std::int32_t>(t2), static_cast<std::int32_t>(t)});
        tn_.push_back({nb[2], static_cast<std::int32_t>(t), static_cast<std::int32_t>(t1)});
        set_nb(nb[1], t, t1);
        set_nb(nb[2], t, t2);
        cons_[t] = c & 1u;
        cons_.push_back((c >> 1) & 1u);
        cons_.push_back((c >> 2) & 1u);
        orig_.push_back(orig_[t]);
        orig_.push_back(orig_[t]);
        vt_[v[0]] = t;
        vt_[v[1]] = t;
        vt_[v[2]] = t1;
        vt_[p] = t;
    }

    /// Splits edge k of triangle t (and the neighbour's) at the new vertex p.
    Result<void> split_edge(std::uint32_t t, int k, std::uint32_t p) {
        const std::int32_t ui = tn_[t][static_cast<std::size_t>(k)];
        if (ui < 0)
            return make_error(ErrorCode::InvalidInput,
                              "preparation: the occlusal boundary runs off the surface seen from "
                              "above (an overhang of the occlusal surface, or the axis is tilted "
                              "against the tooth)");
        const std::uint32_t u = static_cast<std::uint32_t>(ui);
        const std::uint32_t a = tv_[t][static_cast<std::size_t>(k)];
        const std::uint32_t b = tv_[t][static_cast<std::size_t>((k + 1) % 3)];
        const std::uint32_t c = tv_[t][static_cast<std::size_t>((k + 2) % 3)];
        const std::int32_t n_bc = tn_[t][static_cast<std::size_t>((k + 1) % 3)];
        const std::int32_t n_ca = tn_[t][static_cast<std::size_t>((k + 2) % 3)];
        const bool f_ab = cons_[t] & (1u << k);
        const bool f_bc = cons_[t] & (1u << ((k + 1) % 3));
        const bool f_ca = cons_[t] & (1u << ((k + 2) % 3));
        const int m = index_in(u, b);  // in u the edge runs b -> a
        if (m < 0 || tv_[u][static_cast<std::size_t>((m + 1) % 3)] != a)
            return make_error(ErrorCode::Internal, "occlusal cap: inconsistent adjacency");
        const std::uint32_t d = tv_[u][static_cast<std::size_t>((m + 2) % 3)];
        const std::int32_t n_ad = tn_[u][static_cast<std::size_t>((m + 1) % 3)];
        const std::int32_t n_db = tn_[u][static_cast<std::size_t>((m + 2) % 3)];
        const bool g_ad = cons_[u] & (1u << ((m + 1) % 3));
        const bool g_db = cons_[u] & (1u << ((m + 2) % 3));
        const std::uint32_t T1 = t, U1 = u;
        const std::uint32_t T2 = static_cast<std::uint32_t>(tv_.size()), U2 = T2 + 1;
        tv_.push_back({});
        tv_.push_back({});
        tn_.push_back({});
        tn_.push_back({});
        cons_.push_back(0);
        cons_.push_back(0);
        orig_.push_back(orig_[t]);
        orig_.push_back(orig_[u]);
        auto I = [](std::uint32_t x) { return static_cast<std::int32_t>(x); };
        tv_[T1] = {a, p, c};
        tn_[T1] = {I(U2), I(T2), n_ca};
        cons_[T1] = static_cast<std::uint8_t>((f_ab ? 1u : 0u) | (f_ca ? 4u : 0u));
        tv_[T2] = {p, b, c};
        tn_[T2] = {I(U1), n_bc, I(T1)};
        cons_[T2] = static_cast<std::uint8_t>((f_ab ? 1u : 0u) | (f_bc ? 2u : 0u));
        tv_[U1] = {b, p, d};
        tn_[U1] = {I(T2), I(U2), n_db};
        cons_[U1] = static_cast<std::uint8_t>((f_ab ? 1u : 0u) | (g_db ? 4u : 0u));
        tv_[U2] = {p, a, d};
        tn_[U2] = {I(T1), n_ad, I(U1)};
        cons_[U2] = static_cast<std::uint8_t>((f_ab ? 1u : 0u) | (g_ad ? 2u : 0u));
        set_nb(n_bc, t, T2);
        set_nb(n_ad, u, U2);
        vt_[a] = T1;
        vt_[b] = T2;
        vt_[c] = T1;
        vt_[d] = U1;
        vt_[p] = T1;
        return {};
    }

    /// Inserts point p into the current triangle t that holds it (snapping to a corner or an
    /// edge within snap_). Returns the vertex standing for p.
    Result<std::uint32_t> insert_into(std::uint32_t t, const Vec2& p) {
        for (int k = 0; k < 3; ++k) {
            const std::uint32_t v = tv_[t][static_cast<std::size_t>(k)];
            if ((xy_[v] - p).norm() <= snap_) return v;
        }
        for (int k = 0; k < 3; ++k) {
            const Vec2& a = xy_[tv_[t][static_cast<std::size_t>(k)]];
            const Vec2& b = xy_[tv_[t][static_cast<std::size_t>((k + 1) % 3)]];
            const double len = (b - a).norm();
            const double dist = orient2d(a, b, p) / len;  // > 0 inside
            if (dist <= snap_) {
                const double s = std::clamp((p - a).dot(b - a) / (len * len), 0.0, 1.0);
                const std::uint32_t nv = add_vertex(a + s * (b - a), t);
                auto ok = split_edge(t, k, nv);
                if (!ok) return ok.error();
                return nv;
            }
        }
        const std::uint32_t nv = add_vertex(p, t);
        split_triangle(t, nv);
        return nv;
    }

    /// Inserts a loop point: finds the current triangle holding it among the descendants of
    /// its original triangle `hint` (and their neighbours, for points on an original edge).
    Result<std::uint32_t> insert_point(const Vec2& p, std::uint32_t hint) {
        std::uint32_t best = kNone;
        double best_m = -1e300;
        auto test = [&](std::uint32_t t) {
            const Vec2 &a = xy_[tv_[t][0]], &b = xy_[tv_[t][1]], &c = xy_[tv_[t][2]];
            const double m =
                std::min({orient2d(a, b, p) / (b - a).norm(), orient2d(b, c, p) / (c - b).norm(),
                          orient2d(c, a, p) / (a - c).norm()});
            if (m > best_m) {
                best_m = m;
                best = t;
            }
        };
        for (std::uint32_t t = 0; t < tv_.size(); ++t)
            if (orig_[t] == hint) test(t);
        if (best_m < -snap_) {
            for (auto nb : field_.neighbours()[hint])
                if (nb >= 0)
                    for (std::uint32_t t = 0; t < tv_.size(); ++t)
                        if (orig_[t] == static_cast<std::uint32_t>(nb)) test(t);
        }
        if (best == kNone || best_m < -10 * snap_ - 1e-9)
            return make_error(ErrorCode::Internal,
                              "occlusal cap: a boundary point is not on its triangle");
        return insert_into(best, p);
    }

    /// Marks the edge (a, b) constrained in both triangles that share it.
    void mark_constrained(std::uint32_t a, std::uint32_t b) {
        std::uint32_t t = vt_[a];
        for (int guard = 0; guard < 256; ++guard) {
            const int i = index_in(t, a);
            if (i < 0) break;
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t x = tv_[t][static_cast<std::size_t>(k)];
                const std::uint32_t y = tv_[t][static_cast<std::size_t>((k + 1) % 3)];
                if ((x == a && y == b) || (x == b && y == a)) {
                    cons_[t] |= static_cast<std::uint8_t>(1u << k);
                    const std::int32_t u = tn_[t][static_cast<std::size_t>(k)];
                    if (u >= 0)
                        for (int m = 0; m < 3; ++m) {
                            const std::uint32_t x2 =
                                tv_[static_cast<std::size_t>(u)][static_cast<std::size_t>(m)];
                            const std::uint32_t y2 = tv_[static_cast<std::size_t>(u)]
                                                        [static_cast<std::size_t>((m + 1) % 3)];
                            if ((x2 == a && y2 == b) || (x2 == b && y2 == a))
                                cons_[static_cast<std::size_t>(u)] |=
                                    static_cast<std::uint8_t>(1u << m);
                        }
                    return;
                }
            }
            // Rotate counter-clockwise about a: across the edge (prev, a).
            const std::int32_t u = tn_[t][static_cast<std::size_t>((i + 2) % 3)];
            if (u < 0) break;
            t = static_cast<std::uint32_t>(u);
        }
        // Clockwise from the start when the fan is open.
        t = vt_[a];
        for (int guard = 0; guard < 256; ++guard) {
            const int i = index_in(t, a);
            if (i < 0) return;
            for (int k = 0; k < 3; ++k) {
                const std::uint32_t x = tv_[t][static_cast<std::size_t>(k)];
                const std::uint32_t y = tv_[t][static_cast<std::size_t>((k + 1) % 3)];
                if ((x == a && y == b) || (x == b && y == a)) {
                    cons_[t] |= static_cast<std::uint8_t>(1u << k);
                    return;
                }
            }
            const std::int32_t u = tn_[t][static_cast<std::size_t>(i)];
            if (u < 0) return;
            t = static_cast<std::uint32_t>(u);
        }
    }

    /// One step of the walk from vertex s towards point q (the vertex `target` when it is not
    /// kNone): moves to the next vertex on the segment, creating it by an edge split where the
    /// segment crosses an edge, or inserting q when its triangle is reached.
    Result<void> walk_step(std::uint32_t s, const Vec2& q, std::uint32_t target,
                           std::uint32_t& next, bool& reached) {
        const Vec2 ps = xy_[s];
        const Vec2 d = q - ps;
        const double len = d.norm();
        if (target != kNone && s == target) {
            next = s;
            reached = true;
            return {};
        }
        if (len <= snap_) {
            next = s;
            reached = true;
            return {};
        }
        // Find the triangle of s's fan whose wedge holds the direction d.
        std::uint32_t t = vt_[s];
        int dir = +1;  // +1 counter-clockwise, -1 clockwise
        for (int guard = 0; guard < 512; ++guard) {
            const int i = index_in(t, s);
            if (i < 0) return make_error(ErrorCode::Internal, "occlusal cap: broken vertex fan");
            const std::uint32_t b = tv_[t][static_cast<std::size_t>((i + 1) % 3)];
            const std::uint32_t c = tv_[t][static_cast<std::size_t>((i + 2) % 3)];
            const Vec2 pb = xy_[b], pc = xy_[c];
            // Signed distances of b and c from the line s -> q (> 0: left of it).
            const double db = cross2(d, pb - ps) / len, dc = cross2(d, pc - ps) / len;
            // A corner on the line, ahead: the segment passes through it.
            for (int corner = 0; corner < 2; ++corner) {
                const std::uint32_t v = corner == 0 ? b : c;
                const double dv = corner == 0 ? db : dc;
                if (!(std::abs(dv) <= snap_ && (xy_[v] - ps).dot(d) > 0.0)) continue;
                const double along = (xy_[v] - ps).dot(d) / len;
                if ((target != kNone && v == target) || std::abs(along - len) <= snap_) {
                    next = v;  // v stands for q
                    reached = true;
                    return {};
                }
                if (along < len) {
                    next = v;  // the segment passes through v on its way
                    reached = false;
                    return {};
                }
                // q lies on the edge (s, v) itself.
                if (target != kNone)
                    return make_error(ErrorCode::Internal,
                                      "occlusal cap: the closing segment missed its vertex");
                const int k = corner == 0 ? i : (i + 2) % 3;
                const std::uint32_t nv = add_vertex(ps + (len / along) * (xy_[v] - ps), t);
                auto ok = split_edge(t, k, nv);
                if (!ok) return ok.error();
                next = nv;
                reached = true;
                return {};
            }
            if (db < 0.0 && dc > 0.0) {
                // The direction lies inside this wedge: q in this triangle, or beyond edge (b, c).
                const double len_bc = (pc - pb).norm();
                const double dq = orient2d(pb, pc, q) / len_bc;  // > 0: on s's side of (b, c)
                if (dq >= -snap_) {
                    if (target != kNone)
                        return make_error(ErrorCode::Internal,
                                          "occlusal cap: the closing segment missed its vertex");
                    auto v = insert_into(t, q);
                    if (!v) return v.error();
                    next = *v;
                    reached = true;
                    return {};
                }
                // Cross (b, c) at x.
                const double lam = db / (db - dc);
                const Vec2 x = pb + lam * (pc - pb);
                const int k = (i + 1) % 3;
                const std::uint32_t nv = add_vertex(x, t);
                auto ok = split_edge(t, k, nv);
                if (!ok) return ok.error();
                next = nv;
                reached = false;
                return {};
            }
            // Rotate: counter-clockwise crosses the edge (c, s), clockwise the edge (s, b).
            const std::int32_t u = dir > 0 ? tn_[t][static_cast<std::size_t>((i + 2) % 3)]
                                           : tn_[t][static_cast<std::size_t>(i)];
            if (u < 0) {
                if (dir < 0)
                    return make_error(
                        ErrorCode::InvalidInput,
                        "preparation: the occlusal boundary runs off the surface seen "
                        "from above (an overhang of the occlusal surface)");
                dir = -1;
                t = vt_[s];
                continue;
            }
            t = static_cast<std::uint32_t>(u);
        }
        return make_error(ErrorCode::Internal,
                          "occlusal cap: no triangle of the fan holds the segment");
    }

    const OcclusalField& field_;
    double snap_;
    std::vector<Vec2> xy_;
    std::vector<CapSource> src_;
    std::vector<std::array<std::uint32_t, 3>> tv_;
    std::vector<std::array<std::int32_t, 3>> tn_;
    std::vector<std::uint32_t> orig_;
    std::vector<std::uint8_t> cons_;
    std::vector<std::uint32_t> vt_;
};

}  // namespace

Result<OcclusalCap> clip_occlusal_surface(const OcclusalField& field, const std::vector<Vec2>& loop,
                                          const std::vector<OcclusalField::Hit>& hits,
                                          double snap_mm) {
    if (loop.size() < 3 || hits.size() != loop.size())
        return make_error(ErrorCode::Internal,
                          "occlusal cap: the boundary needs at least 3 points");
    SplitTriangulation tri(field, snap_mm);
    std::vector<CapLoopPoint> chain;
    if (auto ok = tri.insert_loop(loop, hits, chain); !ok) return ok.error();
    return tri.extract(std::move(chain));
}

}  // namespace crownprep::geo::prep_detail
