#include "geometry/spatial/bvh.h"

#include <algorithm>
#include <cmath>

namespace crownprep::geo {

namespace {

constexpr int kBins = 16;
constexpr std::uint32_t kLeafSize = 4;
constexpr std::uint32_t kMaxSahDepth = 64;

struct Aabb {
    Eigen::Vector3d min = Eigen::Vector3d::Constant(std::numeric_limits<double>::infinity());
    Eigen::Vector3d max = Eigen::Vector3d::Constant(-std::numeric_limits<double>::infinity());
    void extend(const Eigen::Vector3d& p) { min = min.cwiseMin(p); max = max.cwiseMax(p); }
    void extend(const Aabb& b) { min = min.cwiseMin(b.min); max = max.cwiseMax(b.max); }
    double area() const {
        if (!(min.x() <= max.x())) return 0.0;
        Eigen::Vector3d d = max - min;
        return 2.0 * (d.x() * d.y() + d.y() * d.z() + d.z() * d.x());
    }
};

/// Slab test; returns the entry distance or +inf when the box is missed within [0, t_max].
inline double ray_box(const Eigen::Vector3d& bmin, const Eigen::Vector3d& bmax,
                      const Eigen::Vector3d& o, const Eigen::Vector3d& inv_d, double t_max) {
    double t0 = 0.0, t1 = t_max;
    for (int a = 0; a < 3; ++a) {
        double ta = (bmin[a] - o[a]) * inv_d[a];
        double tb = (bmax[a] - o[a]) * inv_d[a];
        if (ta > tb) std::swap(ta, tb);
        // NaN (0 * inf for a ray in the slab plane) compares false and leaves the bound unchanged.
        if (ta > t0) t0 = ta;
        if (tb < t1) t1 = tb;
        if (t0 > t1) return std::numeric_limits<double>::infinity();
    }
    return t0;
}

inline double box_distance2(const Eigen::Vector3d& bmin, const Eigen::Vector3d& bmax,
                            const Eigen::Vector3d& p) {
    Eigen::Vector3d d = (bmin - p).cwiseMax(p - bmax).cwiseMax(0.0);
    return d.squaredNorm();
}

/// Closest point on triangle abc to p (Ericson, Real-Time Collision Detection §5.1.5), with
/// barycentric weights.
Eigen::Vector3d closest_on_triangle(const Eigen::Vector3d& p, const Eigen::Vector3d& a,
                                    const Eigen::Vector3d& b, const Eigen::Vector3d& c,
                                    Eigen::Vector3d& bary) {
    Eigen::Vector3d ab = b - a, ac = c - a, ap = p - a;
    double d1 = ab.dot(ap), d2 = ac.dot(ap);
    if (d1 <= 0 && d2 <= 0) { bary = {1, 0, 0}; return a; }
    Eigen::Vector3d bp = p - b;
    double d3 = ab.dot(bp), d4 = ac.dot(bp);
    if (d3 >= 0 && d4 <= d3) { bary = {0, 1, 0}; return b; }
    double vc = d1 * d4 - d3 * d2;
    if (vc <= 0 && d1 >= 0 && d3 <= 0) {
        double v = d1 / (d1 - d3);
        bary = {1 - v, v, 0};
        return a + v * ab;
    }
    Eigen::Vector3d cp = p - c;
    double d5 = ab.dot(cp), d6 = ac.dot(cp);
    if (d6 >= 0 && d5 <= d6) { bary = {0, 0, 1}; return c; }
    double vb = d5 * d2 - d1 * d6;
    if (vb <= 0 && d2 >= 0 && d6 <= 0) {
        double w = d2 / (d2 - d6);
        bary = {1 - w, 0, w};
        return a + w * ac;
    }
    double va = d3 * d6 - d5 * d4;
    if (va <= 0 && (d4 - d3) >= 0 && (d5 - d6) >= 0) {
        double w = (d4 - d3) / ((d4 - d3) + (d5 - d6));
        bary = {0, 1 - w, w};
        return b + w * (c - b);
    }
    double denom = 1.0 / (va + vb + vc);
    double v = vb * denom, w = vc * denom;
    bary = {1 - v - w, v, w};
    return a + ab * v + ac * w;
}

}  // namespace

TriangleBvh::TriangleBvh(const MeshArrays& soup)
    : positions_(soup.positions), triangles_(soup.triangles) {
    build();
}

TriangleBvh::TriangleBvh(const TriMesh& mesh) {
    MeshArrays soup = to_arrays(mesh);
    positions_ = std::move(soup.positions);
    triangles_ = std::move(soup.triangles);
    build();
}

BoundingBox TriangleBvh::bounds() const {
    BoundingBox b;
    if (!nodes_.empty()) { b.extend(nodes_[0].min); b.extend(nodes_[0].max); }
    return b;
}

void TriangleBvh::build() {
    nodes_.clear();
    const auto n = static_cast<std::uint32_t>(triangles_.size());
    order_.resize(n);
    if (n == 0) return;
    std::vector<Aabb> boxes(n);
    std::vector<Eigen::Vector3d> centroids(n);
    for (std::uint32_t i = 0; i < n; ++i) {
        order_[i] = i;
        for (auto v : triangles_[i]) boxes[i].extend(positions_[v]);
        centroids[i] = 0.5 * (boxes[i].min + boxes[i].max);
    }
    nodes_.reserve(2 * n / kLeafSize + 1);

    struct Task { std::uint32_t node, first, count, depth; };
    std::vector<Task> stack;
    nodes_.push_back({});
    stack.push_back({0, 0, n, 0});
    while (!stack.empty()) {
        Task task = stack.back();
        stack.pop_back();
        Aabb bounds, cbounds;
        for (std::uint32_t i = task.first; i < task.first + task.count; ++i) {
            bounds.extend(boxes[order_[i]]);
            cbounds.extend(centroids[order_[i]]);
        }
        nodes_[task.node].min = bounds.min;
        nodes_[task.node].max = bounds.max;

        auto make_leaf = [&] {
            nodes_[task.node].first = task.first;
            nodes_[task.node].count = task.count;
        };
        if (task.count <= kLeafSize) { make_leaf(); continue; }

        // Binned SAH over the centroid extent (Wald 2007).
        int best_axis = -1, best_split = 0;
        double best_cost = std::numeric_limits<double>::infinity();
        for (int axis = 0; axis < 3; ++axis) {
            double lo = cbounds.min[axis], extent = cbounds.max[axis] - lo;
            if (!(extent > 0)) continue;
            Aabb bin_box[kBins];
            std::uint32_t bin_count[kBins] = {};
            double scale = kBins / extent;
            for (std::uint32_t i = task.first; i < task.first + task.count; ++i) {
                int b = std::min(kBins - 1, static_cast<int>((centroids[order_[i]][axis] - lo) * scale));
                bin_box[b].extend(boxes[order_[i]]);
                ++bin_count[b];
            }
            double right_area[kBins];
            std::uint32_t right_count[kBins];
            Aabb acc;
            std::uint32_t cnt = 0;
            for (int b = kBins - 1; b > 0; --b) {
                acc.extend(bin_box[b]);
                cnt += bin_count[b];
                right_area[b] = acc.area();
                right_count[b] = cnt;
            }
            acc = Aabb{};
            cnt = 0;
            for (int b = 0; b < kBins - 1; ++b) {
                acc.extend(bin_box[b]);
                cnt += bin_count[b];
                if (cnt == 0 || right_count[b + 1] == 0) continue;
                double cost = acc.area() * cnt + right_area[b + 1] * right_count[b + 1];
                if (cost < best_cost) { best_cost = cost; best_axis = axis; best_split = b + 1; }
            }
        }
        if (best_axis < 0) { make_leaf(); continue; }  // all centroids coincide
        const double leaf_cost = bounds.area() * task.count;
        if (task.count <= 16 && best_cost >= leaf_cost) { make_leaf(); continue; }

        double lo = cbounds.min[best_axis];
        double scale = kBins / (cbounds.max[best_axis] - lo);
        auto* begin = order_.data() + task.first;
        auto* mid = std::partition(begin, begin + task.count, [&](std::uint32_t t) {
            int b = std::min(kBins - 1, static_cast<int>((centroids[t][best_axis] - lo) * scale));
            return b < best_split;
        });
        auto left_count = static_cast<std::uint32_t>(mid - begin);
        // Median split when binning degenerates, and below a depth that keeps the query stacks
        // (128 entries) safe whatever the input: depth <= kMaxSahDepth + log2(F).
        if (left_count == 0 || left_count == task.count || task.depth >= kMaxSahDepth) {
            left_count = task.count / 2;
            std::nth_element(begin, begin + left_count, begin + task.count,
                             [&](std::uint32_t a, std::uint32_t b) {
                                 return centroids[a][best_axis] < centroids[b][best_axis];
                             });
        }
        // The two children are siblings in the array: left at `first`, right at `first + 1`.
        const auto left = static_cast<std::uint32_t>(nodes_.size());
        nodes_.push_back({});
        nodes_.push_back({});
        nodes_[task.node].first = left;
        nodes_[task.node].count = 0;
        stack.push_back({left + 1, task.first + left_count, task.count - left_count, task.depth + 1});
        stack.push_back({left, task.first, left_count, task.depth + 1});
    }
}

std::optional<RayHit> TriangleBvh::intersect(const Eigen::Vector3d& o, const Eigen::Vector3d& d,
                                             double t_max) const {
    if (nodes_.empty()) return std::nullopt;
    const Eigen::Vector3d inv_d = d.cwiseInverse();
    std::optional<RayHit> best;
    double best_t = t_max;
    std::uint32_t stack[128];
    int sp = 0;
    if (ray_box(nodes_[0].min, nodes_[0].max, o, inv_d, best_t) == std::numeric_limits<double>::infinity())
        return std::nullopt;
    stack[sp++] = 0;
    while (sp > 0) {
        const Node& node = nodes_[stack[--sp]];
        if (node.count > 0) {
            for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
                const std::uint32_t tri = order_[i];
                const auto& f = triangles_[tri];
                const Eigen::Vector3d& a = positions_[f[0]];
                const Eigen::Vector3d e1 = positions_[f[1]] - a, e2 = positions_[f[2]] - a;
                const Eigen::Vector3d pv = d.cross(e2);
                const double det = e1.dot(pv);
                if (std::abs(det) < 1e-300) continue;  // parallel or degenerate
                const double inv_det = 1.0 / det;
                const Eigen::Vector3d tv = o - a;
                const double u = tv.dot(pv) * inv_det;
                if (u < 0.0 || u > 1.0) continue;
                const Eigen::Vector3d qv = tv.cross(e1);
                const double v = d.dot(qv) * inv_det;
                if (v < 0.0 || u + v > 1.0) continue;
                const double t = e2.dot(qv) * inv_det;
                if (t <= 0.0 || t > best_t) continue;
                best_t = t;
                RayHit hit;
                hit.t = t;
                hit.triangle = tri;
                hit.barycentric = {1.0 - u - v, u, v};
                hit.point = a + u * e1 + v * e2;
                best = hit;
            }
            continue;
        }
        const std::uint32_t l = node.first, r = node.first + 1;
        const double tl = ray_box(nodes_[l].min, nodes_[l].max, o, inv_d, best_t);
        const double tr = ray_box(nodes_[r].min, nodes_[r].max, o, inv_d, best_t);
        const bool hl = tl != std::numeric_limits<double>::infinity();
        const bool hr = tr != std::numeric_limits<double>::infinity();
        if (sp + 2 > 128) continue;  // cannot happen for SAH depth; never overflow
        if (hl && hr) {
            if (tl < tr) { stack[sp++] = r; stack[sp++] = l; }
            else { stack[sp++] = l; stack[sp++] = r; }
        } else if (hl) {
            stack[sp++] = l;
        } else if (hr) {
            stack[sp++] = r;
        }
    }
    return best;
}

std::optional<ClosestPoint> TriangleBvh::closest_point(const Eigen::Vector3d& p) const {
    return closest_point_within(p, std::numeric_limits<double>::infinity());
}

std::optional<ClosestPoint> TriangleBvh::closest_point_within(const Eigen::Vector3d& p,
                                                              double max_distance) const {
    if (nodes_.empty() || !(max_distance >= 0)) return std::nullopt;
    ClosestPoint best;
    // Just above max_distance², so that a point at exactly max_distance is kept (d2 < best_d2).
    double best_d2 =
        std::nextafter(max_distance * max_distance, std::numeric_limits<double>::infinity());
    bool found = false;
    std::uint32_t stack[128];
    int sp = 0;
    stack[sp++] = 0;
    while (sp > 0) {
        const Node& node = nodes_[stack[--sp]];
        if (box_distance2(node.min, node.max, p) >= best_d2) continue;
        if (node.count > 0) {
            for (std::uint32_t i = node.first; i < node.first + node.count; ++i) {
                const std::uint32_t tri = order_[i];
                const auto& f = triangles_[tri];
                Eigen::Vector3d bary;
                Eigen::Vector3d q = closest_on_triangle(p, positions_[f[0]], positions_[f[1]],
                                                        positions_[f[2]], bary);
                double d2 = (q - p).squaredNorm();
                if (d2 < best_d2) {
                    best_d2 = d2;
                    found = true;
                    best.triangle = tri;
                    best.point = q;
                    best.barycentric = bary;
                }
            }
            continue;
        }
        const std::uint32_t l = node.first, r = node.first + 1;
        double dl = box_distance2(nodes_[l].min, nodes_[l].max, p);
        double dr = box_distance2(nodes_[r].min, nodes_[r].max, p);
        if (sp + 2 > 128) continue;
        if (dl < dr) {
            stack[sp++] = r;
            stack[sp++] = l;
        } else {
            stack[sp++] = l;
            stack[sp++] = r;
        }
    }
    // Unbounded, a BVH with triangles always answers (the documented contract of closest_point,
    // even where every distance is NaN).
    if (!found && std::isfinite(max_distance)) return std::nullopt;
    best.distance = std::sqrt(best_d2);
    return best;
}

}  // namespace crownprep::geo
