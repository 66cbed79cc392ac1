#include "geometry/mesh_ops/self_intersections.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <array>
#include <cmath>
#include <numeric>
#include <string>

namespace crownprep::geo {

namespace {

using V3 = Eigen::Vector3d;
using V2 = Eigen::Vector2d;

double cross2(const V2& a, const V2& b) {
    return a.x() * b.y() - a.y() * b.x();
}

/// Drops the coordinate along the normal's largest component.
V2 project(const V3& p, int drop) {
    switch (drop) {
        case 0:
            return {p.y(), p.z()};
        case 1:
            return {p.z(), p.x()};
        default:
            return {p.x(), p.y()};
    }
}

/// Do closed segments (p, q) and (r, s) in the plane meet (or come within `tol`)?
bool segments_meet_2d(const V2& p, const V2& q, const V2& r, const V2& s, double tol) {
    const V2 d1 = q - p, d2 = s - r;
    const double l1 = d1.norm(), l2 = d2.norm();
    if (!(l1 > 0) || !(l2 > 0)) return false;
    const double den = cross2(d1, d2);
    if (std::abs(den) <= 1e-12 * l1 * l2) {
        // Parallel: they meet only if the lines are within tol and the projections overlap.
        if (std::abs(cross2(d1, r - p)) / l1 > tol) return false;
        const V2 u = d1 / l1;
        double b0 = (r - p).dot(u), b1 = (s - p).dot(u);
        if (b0 > b1) std::swap(b0, b1);
        return std::min(l1, b1) - std::max(0.0, b0) >= -tol;
    }
    // The crossing of the lines, as fractions along each segment (slack tol at the ends).
    const double t = cross2(r - p, d2) / den, u = cross2(r - p, d1) / den;
    return t >= -tol / l1 && t <= 1 + tol / l1 && u >= -tol / l2 && u <= 1 + tol / l2;
}

/// Is p inside the closed triangle (a, b, c) in the plane, or within tol of it?
bool inside_2d(const V2& p, const V2& a, const V2& b, const V2& c, double tol) {
    const double area = cross2(b - a, c - a);
    if (!(std::abs(area) > 0)) return false;
    const double s = area > 0 ? 1.0 : -1.0;
    const double d0 = s * cross2(b - a, p - a) / (b - a).norm();
    const double d1 = s * cross2(c - b, p - b) / (c - b).norm();
    const double d2 = s * cross2(a - c, p - c) / (a - c).norm();
    return d0 >= -tol && d1 >= -tol && d2 >= -tol;
}

/// Coplanar triangles in 2D (already projected); `shared` marks vertices common to both (by
/// index), which may touch each other but nothing else.
bool coplanar_meet(const std::array<V2, 3>& A, const std::array<V2, 3>& B,
                   const std::array<int, 3>& a_shared, const std::array<int, 3>& b_shared,
                   double tol) {
    // Edge crossings, skipping pairs of edges that share an endpoint (they meet there).
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j) {
            const int ai = i, aj = (i + 1) % 3, bi = j, bj = (j + 1) % 3;
            const bool share = (a_shared[ai] >= 0 && (a_shared[ai] == bi || a_shared[ai] == bj)) ||
                               (a_shared[aj] >= 0 && (a_shared[aj] == bi || a_shared[aj] == bj));
            if (share) {
                // Edges from a common vertex overlap only if they run the same way.
                const int common_a =
                    (a_shared[ai] >= 0 && (a_shared[ai] == bi || a_shared[ai] == bj)) ? ai : aj;
                const int other_a = common_a == ai ? aj : ai;
                const int common_b = a_shared[common_a];
                const int other_b = common_b == bi ? bj : bi;
                if (a_shared[other_a] >= 0 && a_shared[other_a] == other_b)
                    continue;  // the shared edge
                const V2 u = A[other_a] - A[common_a], v = B[other_b] - B[common_b];
                if (std::abs(cross2(u, v)) <= tol * (u.norm() + v.norm()) && u.dot(v) > 0)
                    return true;
                continue;
            }
            if (segments_meet_2d(A[ai], A[aj], B[bi], B[bj], tol)) return true;
        }
    // Containment of an unshared vertex.
    for (int i = 0; i < 3; ++i)
        if (a_shared[i] < 0 && inside_2d(A[i], B[0], B[1], B[2], tol)) return true;
    for (int j = 0; j < 3; ++j)
        if (b_shared[j] < 0 && inside_2d(B[j], A[0], A[1], A[2], tol)) return true;
    // Two triangles sharing an edge overlap when their third vertices lie on the same side of it.
    int common = 0;
    for (int i = 0; i < 3; ++i) common += a_shared[i] >= 0;
    if (common == 2) {
        int ea[2], k = 0, oa = -1;
        for (int i = 0; i < 3; ++i) (a_shared[i] >= 0 ? ea[k++] : oa) = i;
        int ob = -1;
        for (int j = 0; j < 3; ++j)
            if (b_shared[j] < 0) ob = j;
        const V2 e = A[ea[1]] - A[ea[0]];
        const double sa = cross2(e, A[oa] - A[ea[0]]), sb = cross2(e, B[ob] - A[ea[0]]);
        if (sa * sb > 0) return true;
    }
    if (common == 3) return true;  // the same triangle twice
    return false;
}

/// Does the closed segment (p, q) meet the triangle (a, b, c) (unit normal n), or come within tol?
bool segment_meets_triangle(const V3& p, const V3& q, const V3& a, const V3& b, const V3& c,
                            const V3& n_unit, double tol) {
    const double dp = (p - a).dot(n_unit), dq = (q - a).dot(n_unit);
    if ((dp > tol && dq > tol) || (dp < -tol && dq < -tol)) return false;
    if (std::abs(dp) <= tol && std::abs(dq) <= tol) {
        // The segment lies in the triangle's plane: a 2D test there.
        const V3 na = n_unit.cwiseAbs();
        const int drop = (na.x() >= na.y() && na.x() >= na.z()) ? 0 : (na.y() >= na.z() ? 1 : 2);
        const V2 P = project(p, drop), Q = project(q, drop);
        const V2 A = project(a, drop), B = project(b, drop), C = project(c, drop);
        return inside_2d(P, A, B, C, tol) || inside_2d(Q, A, B, C, tol) ||
               segments_meet_2d(P, Q, A, B, tol) || segments_meet_2d(P, Q, B, C, tol) ||
               segments_meet_2d(P, Q, C, A, tol);
    }
    const double t = std::abs(dp - dq) > 0 ? std::clamp(dp / (dp - dq), 0.0, 1.0) : 0.0;
    const V3 x = p + t * (q - p);
    // Inside the triangle: signed distances to its edges within its plane.
    const V3 e0 = b - a, e1 = c - b, e2 = a - c;
    const double d0 = n_unit.cross(e0).normalized().dot(x - a);
    const double d1 = n_unit.cross(e1).normalized().dot(x - b);
    const double d2 = n_unit.cross(e2).normalized().dot(x - c);
    return d0 >= -tol && d1 >= -tol && d2 >= -tol;
}

}  // namespace

bool triangles_intersect(const std::vector<V3>& P, const std::array<std::uint32_t, 3>& a,
                         const std::array<std::uint32_t, 3>& b, double tol) {
    std::array<int, 3> a_shared{-1, -1, -1}, b_shared{-1, -1, -1};
    int common = 0;
    for (int i = 0; i < 3; ++i)
        for (int j = 0; j < 3; ++j)
            if (a[static_cast<std::size_t>(i)] == b[static_cast<std::size_t>(j)]) {
                a_shared[static_cast<std::size_t>(i)] = j;
                b_shared[static_cast<std::size_t>(j)] = i;
                ++common;
            }
    if (common == 3) return true;
    const V3 A[3] = {P[a[0]], P[a[1]], P[a[2]]};
    const V3 B[3] = {P[b[0]], P[b[1]], P[b[2]]};
    const V3 na = (A[1] - A[0]).cross(A[2] - A[0]);
    const V3 nb = (B[1] - B[0]).cross(B[2] - B[0]);
    if (!(na.norm() > 0) || !(nb.norm() > 0)) return false;
    const V3 ua = na.normalized(), ub = nb.normalized();
    // Distances of each triangle's vertices from the other's plane.
    double db[3], da[3];
    for (int j = 0; j < 3; ++j) db[j] = (B[j] - A[0]).dot(ua);
    for (int i = 0; i < 3; ++i) da[i] = (A[i] - B[0]).dot(ub);
    auto one_side = [tol](const double* d, const std::array<int, 3>& shared) {
        // Shared vertices lie in both planes: ignore them for the separation test.
        bool pos = false, neg = false, any = false;
        for (int k = 0; k < 3; ++k) {
            if (shared[static_cast<std::size_t>(k)] >= 0) continue;
            any = true;
            if (d[k] > tol)
                pos = true;
            else if (d[k] < -tol)
                neg = true;
            else
                return false;  // touches the plane
        }
        return any && !(pos && neg);
    };
    if (one_side(db, b_shared) || one_side(da, a_shared)) {
        // All unshared vertices strictly on one side: they can meet only at the shared ones.
        return false;
    }
    const bool coplanar =
        std::abs(db[0]) <= tol && std::abs(db[1]) <= tol && std::abs(db[2]) <= tol;
    if (coplanar) {
        const V3 n = ua.cwiseAbs();
        const int drop = (n.x() >= n.y() && n.x() >= n.z()) ? 0 : (n.y() >= n.z() ? 1 : 2);
        const std::array<V2, 3> A2{project(A[0], drop), project(A[1], drop), project(A[2], drop)};
        const std::array<V2, 3> B2{project(B[0], drop), project(B[1], drop), project(B[2], drop)};
        return coplanar_meet(A2, B2, a_shared, b_shared, tol);
    }
    if (common == 2) return false;  // non-coplanar triangles on a common edge meet only along it
    // Edges of one crossing the other. With a shared vertex v, the edge opposite v on either
    // triangle reaches the far end of their common segment (if there is one).
    for (int i = 0; i < 3; ++i) {
        const int i1 = (i + 1) % 3;
        if (a_shared[static_cast<std::size_t>(i)] >= 0 ||
            a_shared[static_cast<std::size_t>(i1)] >= 0)
            continue;
        if (segment_meets_triangle(A[i], A[i1], B[0], B[1], B[2], ub, tol)) return true;
    }
    for (int j = 0; j < 3; ++j) {
        const int j1 = (j + 1) % 3;
        if (b_shared[static_cast<std::size_t>(j)] >= 0 ||
            b_shared[static_cast<std::size_t>(j1)] >= 0)
            continue;
        if (segment_meets_triangle(B[j], B[j1], A[0], A[1], A[2], ua, tol)) return true;
    }
    return false;
}

Result<SelfIntersectionReport> find_self_intersections(const MeshArrays& mesh,
                                                       const SelfIntersectionOptions& options) {
    const std::size_t nv = mesh.positions.size(), nf = mesh.triangles.size();
    for (std::size_t v = 0; v < nv; ++v)
        if (!mesh.positions[v].allFinite())
            return make_error(ErrorCode::InvalidInput,
                              "self-intersections: vertex " + std::to_string(v) + " is not finite");
    for (std::size_t f = 0; f < nf; ++f)
        for (auto i : mesh.triangles[f])
            if (i >= nv)
                return make_error(ErrorCode::InvalidInput,
                                  "self-intersections: face " + std::to_string(f) +
                                      " indexes vertex " + std::to_string(i) + " of " +
                                      std::to_string(nv));
    SelfIntersectionReport report;
    if (nf == 0) return report;
    // Boxes and a median-split BVH (leaves of up to 4 triangles).
    std::vector<V3> lo(nf), hi(nf), centre(nf);
    std::vector<char> degenerate(nf, 0);
    for (std::size_t f = 0; f < nf; ++f) {
        const auto& t = mesh.triangles[f];
        const V3 &a = mesh.positions[t[0]], &b = mesh.positions[t[1]], &c = mesh.positions[t[2]];
        lo[f] = a.cwiseMin(b).cwiseMin(c) - V3::Constant(options.tolerance_mm);
        hi[f] = a.cwiseMax(b).cwiseMax(c) + V3::Constant(options.tolerance_mm);
        centre[f] = (a + b + c) / 3.0;
        if (!((b - a).cross(c - a).norm() > 0)) {
            degenerate[f] = 1;
            ++report.degenerate_triangles;
        }
    }
    struct Node {
        V3 lo, hi;
        std::uint32_t first, count, left, right;
    };
    std::vector<Node> nodes;
    std::vector<std::uint32_t> order(nf);
    std::iota(order.begin(), order.end(), 0u);
    nodes.reserve(2 * nf / 4 + 2);
    std::vector<std::uint32_t> stack;
    nodes.push_back({V3::Zero(), V3::Zero(), 0, static_cast<std::uint32_t>(nf), 0, 0});
    stack.push_back(0);
    while (!stack.empty()) {
        const std::uint32_t ni = stack.back();
        stack.pop_back();
        Node nd = nodes[ni];
        V3 l = V3::Constant(1e300), h = V3::Constant(-1e300), cl = l, ch = h;
        for (std::uint32_t k = nd.first; k < nd.first + nd.count; ++k) {
            l = l.cwiseMin(lo[order[k]]);
            h = h.cwiseMax(hi[order[k]]);
            cl = cl.cwiseMin(centre[order[k]]);
            ch = ch.cwiseMax(centre[order[k]]);
        }
        nd.lo = l;
        nd.hi = h;
        if (nd.count > 4) {
            int axis = 0;
            const V3 ext = ch - cl;
            if (ext.y() > ext[axis]) axis = 1;
            if (ext.z() > ext[axis]) axis = 2;
            const std::uint32_t mid = nd.first + nd.count / 2;
            std::nth_element(order.begin() + nd.first, order.begin() + mid,
                             order.begin() + nd.first + nd.count,
                             [&](std::uint32_t x, std::uint32_t y) {
                                 return centre[x][axis] < centre[y][axis];
                             });
            nd.left = static_cast<std::uint32_t>(nodes.size());
            nd.right = nd.left + 1;
            nodes.push_back({V3::Zero(), V3::Zero(), nd.first, mid - nd.first, 0, 0});
            nodes.push_back({V3::Zero(), V3::Zero(), mid, nd.first + nd.count - mid, 0, 0});
            stack.push_back(nd.left);
            stack.push_back(nd.right);
            nd.count = 0;  // inner
            nd.first = 0;
        }
        nodes[ni] = nd;
    }
    auto overlap = [&](const V3& al, const V3& ah, const V3& bl, const V3& bh) {
        return al.x() <= bh.x() && bl.x() <= ah.x() && al.y() <= bh.y() && bl.y() <= ah.y() &&
               al.z() <= bh.z() && bl.z() <= ah.z();
    };
    for (std::uint32_t f = 0; f < nf; ++f) {
        if (degenerate[f]) continue;
        stack.clear();
        stack.push_back(0);
        while (!stack.empty()) {
            const Node& nd = nodes[stack.back()];
            stack.pop_back();
            if (!overlap(nd.lo, nd.hi, lo[f], hi[f])) continue;
            if (nd.count == 0) {
                stack.push_back(nd.left);
                stack.push_back(nd.right);
                continue;
            }
            for (std::uint32_t k = nd.first; k < nd.first + nd.count; ++k) {
                const std::uint32_t g = order[k];
                if (g <= f || degenerate[g] || !overlap(lo[f], hi[f], lo[g], hi[g])) continue;
                if (triangles_intersect(mesh.positions, mesh.triangles[f], mesh.triangles[g],
                                        options.tolerance_mm)) {
                    ++report.intersecting_pairs;
                    if (report.pairs.size() < options.max_pairs) report.pairs.emplace_back(f, g);
                }
            }
        }
    }
    return report;
}

}  // namespace crownprep::geo
