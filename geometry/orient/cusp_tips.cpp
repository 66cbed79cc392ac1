#include "geometry/orient/cusp_tips.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <limits>
#include <numeric>
#include <string>
#include <unordered_map>

namespace crownprep::geo {

std::vector<Eigen::Vector3d> find_cusp_tips(const std::vector<Eigen::Vector3d>& P,
                                            const std::vector<std::vector<std::uint32_t>>& groups,
                                            const Eigen::Vector3d& occlusal,
                                            const CuspTipOptions& opt) {
    using Vec3 = Eigen::Vector3d;
    const Vec3 d = occlusal.normalized();
    const Vec3 u = d.unitOrthogonal(), w = d.cross(u);
    std::vector<Vec3> tips;
    for (const auto& group : groups) {
        if (group.empty()) continue;
        BoundingBox box;
        double lo = std::numeric_limits<double>::infinity(), hi = -lo;
        for (auto v : group) {
            box.extend(P[v]);
            const double h = P[v].dot(d);
            lo = std::min(lo, h);
            hi = std::max(hi, h);
        }
        const double R = std::min(opt.radius_mm, opt.relative_radius * box.size().norm());
        if (!(R > 0.0)) continue;
        const double cell = 0.5 * R;
        const double floor_h = lo + opt.min_height_fraction * (hi - lo);
        auto key = [](std::int64_t i, std::int64_t j) {
            return static_cast<std::uint64_t>(i + (1ll << 30)) << 32 |
                   static_cast<std::uint64_t>(j + (1ll << 30));
        };
        std::unordered_map<std::uint64_t, std::uint32_t> top;  // cell -> its highest point
        for (auto v : group) {
            const double h = P[v].dot(d);
            if (h < floor_h) continue;
            const auto i = static_cast<std::int64_t>(std::floor(P[v].dot(u) / cell));
            const auto j = static_cast<std::int64_t>(std::floor(P[v].dot(w) / cell));
            auto [it, inserted] = top.emplace(key(i, j), v);
            if (!inserted && P[it->second].dot(d) < h) it->second = v;
        }
        // A cell's highest point within R of q lies in the 5 x 5 block of cells around q's.
        for (const auto& [k, v] : top) {
            const auto i = static_cast<std::int64_t>(k >> 32) - (1ll << 30);
            const auto j = static_cast<std::int64_t>(k & 0xffffffffu) - (1ll << 30);
            const double h = P[v].dot(d);
            const Eigen::Vector2d q(P[v].dot(u), P[v].dot(w));
            bool is_max = true;
            for (std::int64_t di = -2; di <= 2 && is_max; ++di)
                for (std::int64_t dj = -2; dj <= 2 && is_max; ++dj) {
                    if (di == 0 && dj == 0) continue;
                    auto it = top.find(key(i + di, j + dj));
                    if (it == top.end()) continue;
                    const Vec3& o = P[it->second];
                    const double ho = o.dot(d);
                    if ((Eigen::Vector2d(o.dot(u), o.dot(w)) - q).norm() <= R &&
                        (ho > h || (ho == h && it->second < v)))
                        is_max = false;
                }
            if (is_max) tips.push_back(P[v]);
        }
    }
    // The hash map's order is not portable; the caller's must be.
    std::sort(tips.begin(), tips.end(), [](const Vec3& a, const Vec3& b) {
        return std::lexicographical_compare(a.data(), a.data() + 3, b.data(), b.data() + 3);
    });
    return tips;
}

namespace {

int component_root(std::vector<int>& parent, int i) {
    while (parent[static_cast<std::size_t>(i)] != i) {
        auto& p = parent[static_cast<std::size_t>(i)];
        p = parent[static_cast<std::size_t>(p)];
        i = p;
    }
    return i;
}

}  // namespace

Result<std::vector<Eigen::Vector3d>> find_cusp_tips(const MeshArrays& m,
                                                    const Eigen::Vector3d& occlusal,
                                                    const CuspTipOptions& opt) {
    if (m.num_triangles() == 0)
        return make_error(ErrorCode::InvalidInput, "cusp tips: the mesh has no faces");
    if (!occlusal.allFinite() || !(occlusal.norm() > 0.0))
        return make_error(ErrorCode::InvalidInput, "cusp tips: the occlusal direction is zero");
    if (!(opt.radius_mm > 0.0) || !(opt.relative_radius > 0.0) ||
        !(opt.min_height_fraction >= 0.0 && opt.min_height_fraction < 1.0))
        return make_error(ErrorCode::InvalidInput,
                          "cusp tips: options out of range (need radius_mm > 0, relative_radius > "
                          "0, 0 <= min_height_fraction < 1)");
    const std::size_t nv = m.num_vertices();
    for (std::size_t i = 0; i < nv; ++i)
        if (!m.positions[i].allFinite())
            return make_error(ErrorCode::InvalidInput,
                              "cusp tips: vertex " + std::to_string(i) + " is not finite");
    std::vector<int> parent(nv);
    std::iota(parent.begin(), parent.end(), 0);
    std::vector<double> area(nv, 0.0);
    double total = 0.0;
    for (std::size_t f = 0; f < m.num_triangles(); ++f) {
        const auto& t = m.triangles[f];
        for (auto v : t)
            if (v >= nv)
                return make_error(ErrorCode::InvalidInput,
                                  "cusp tips: face " + std::to_string(f) + " refers to vertex " +
                                      std::to_string(v) + " of " + std::to_string(nv));
        const double a = 0.5 * (m.positions[t[1]] - m.positions[t[0]])
                                   .cross(m.positions[t[2]] - m.positions[t[0]])
                                   .norm();
        total += a;
        for (auto v : t) area[v] += a / 3.0;
        const int r0 = component_root(parent, static_cast<int>(t[0]));
        for (int k = 1; k < 3; ++k) {
            const int rk = component_root(parent, static_cast<int>(t[static_cast<std::size_t>(k)]));
            if (rk != r0) parent[static_cast<std::size_t>(rk)] = r0;
        }
    }
    std::vector<char> used(nv, 0);
    for (const auto& t : m.triangles)
        for (auto v : t) used[v] = 1;
    std::unordered_map<int, std::size_t> slot;
    std::vector<std::vector<std::uint32_t>> groups;
    std::vector<double> group_area;
    for (std::size_t v = 0; v < nv; ++v) {
        if (!used[v]) continue;
        const int r = component_root(parent, static_cast<int>(v));
        auto [it, inserted] = slot.emplace(r, groups.size());
        if (inserted) {
            groups.emplace_back();
            group_area.push_back(0.0);
        }
        groups[it->second].push_back(static_cast<std::uint32_t>(v));
        group_area[it->second] += area[v];
    }
    std::vector<std::vector<std::uint32_t>> kept;
    for (std::size_t g = 0; g < groups.size(); ++g)
        if (group_area[g] >= 0.02 * total) kept.push_back(std::move(groups[g]));
    return find_cusp_tips(m.positions, kept, occlusal, opt);
}

}  // namespace crownprep::geo
