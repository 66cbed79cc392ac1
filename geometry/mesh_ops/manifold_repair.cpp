#include "geometry/mesh_ops/manifold_repair.h"

#include <Eigen/Geometry>

#include <algorithm>
#include <cmath>
#include <numeric>
#include <vector>

namespace crownprep::geo {
namespace {

/// Union-find over [0, n) with path halving.
struct DisjointSets {
    std::vector<std::uint32_t> parent;
    explicit DisjointSets(std::size_t n) : parent(n) {
        std::iota(parent.begin(), parent.end(), std::uint32_t(0));
    }
    std::uint32_t find(std::uint32_t x) {
        while (parent[x] != x) x = parent[x] = parent[parent[x]];
        return x;
    }
    void unite(std::uint32_t a, std::uint32_t b) {
        a = find(a);
        b = find(b);
        if (a != b) parent[std::max(a, b)] = std::min(a, b);
    }
};

}  // namespace

std::size_t split_nonmanifold_vertices(MeshArrays& soup, double separation_mm) {
    const std::size_t nv = soup.positions.size(), nt = soup.triangles.size();
    // Triangles around each vertex (compressed rows).
    std::vector<std::uint32_t> start(nv + 1, 0);
    for (const auto& t : soup.triangles)
        for (std::uint32_t v : t)
            if (v < nv) ++start[v + 1];
    for (std::size_t v = 0; v < nv; ++v) start[v + 1] += start[v];
    std::vector<std::uint32_t> around(start[nv]);
    {
        std::vector<std::uint32_t> fill(start.begin(), start.end() - 1);
        for (std::size_t f = 0; f < nt; ++f)
            for (std::uint32_t v : soup.triangles[f])
                if (v < nv) around[fill[v]++] = std::uint32_t(f);
    }
    std::size_t added = 0;
    std::vector<std::uint32_t> first_at;
    std::vector<Eigen::Vector3d> fan_sum;
    std::vector<std::uint32_t> fan_corners;
    std::vector<std::pair<std::uint32_t, std::uint32_t>> by_neighbour;
    for (std::size_t v = 0; v < nv; ++v) {
        const std::uint32_t b = start[v], e = start[v + 1];
        const std::uint32_t n = e - b;
        if (n < 2) continue;
        // Two triangles at v are in one fan when they share an edge through v, that is, another
        // vertex: sort the (neighbour, local triangle) pairs and join equal neighbours.
        by_neighbour.clear();
        for (std::uint32_t k = 0; k < n; ++k)
            for (std::uint32_t w : soup.triangles[around[b + k]])
                if (w != v) by_neighbour.push_back({w, k});
        std::sort(by_neighbour.begin(), by_neighbour.end());
        DisjointSets sets(n);
        for (std::size_t q = 0; q < by_neighbour.size();) {
            std::size_t r = q;
            while (r < by_neighbour.size() && by_neighbour[r].first == by_neighbour[q].first) ++r;
            if (r - q == 2) {
                sets.unite(by_neighbour[q].second, by_neighbour[q + 1].second);
            } else if (r - q > 2) {
                // An edge of more than two faces (two sheets along one lattice edge): join
                // them in pairs of opposite direction, one sheet each, so the sheets come apart
                // at the vertices they then no longer share a fan at.
                const std::uint32_t w = by_neighbour[q].first;
                std::vector<std::uint32_t> forward, backward;
                for (std::size_t u = q; u < r; ++u) {
                    const auto& t = soup.triangles[around[b + by_neighbour[u].second]];
                    const int at = t[0] == v ? 0 : t[1] == v ? 1 : 2;
                    (t[std::size_t((at + 1) % 3)] == w ? forward : backward)
                        .push_back(by_neighbour[u].second);
                }
                for (std::size_t u = 0; u < std::min(forward.size(), backward.size()); ++u)
                    sets.unite(forward[u], backward[u]);
            }
            q = r;
        }
        // The fan holding the first triangle keeps v; every other fan gets a copy.
        first_at.assign(n, UINT32_MAX);
        const std::uint32_t keeper = sets.find(0);
        first_at[keeper] = std::uint32_t(v);
        bool split = false;
        for (std::uint32_t k = 0; k < n; ++k) {
            const std::uint32_t root = sets.find(k);
            if (first_at[root] == UINT32_MAX) {
                first_at[root] = std::uint32_t(soup.positions.size());
                soup.positions.push_back(soup.positions[v]);
                ++added;
                split = true;
            }
            if (root == keeper) continue;
            for (std::uint32_t& w : soup.triangles[around[b + k]])
                if (w == v) w = first_at[root];
        }
        if (!split || !(separation_mm > 0)) continue;
        // Each copy a little into its own fan (towards the mean of the fan's other corners),
        // so a format that welds by position, like STL, keeps the copies apart.
        const Eigen::Vector3d at = soup.positions[v];
        fan_sum.assign(n, Eigen::Vector3d::Zero());
        fan_corners.assign(n, 0);
        for (std::uint32_t k = 0; k < n; ++k) {
            const std::uint32_t root = sets.find(k);
            for (std::uint32_t w : soup.triangles[around[b + k]])
                if (w != first_at[root]) {
                    fan_sum[root] += soup.positions[w];
                    ++fan_corners[root];
                }
        }
        for (std::uint32_t k = 0; k < n; ++k) {
            if (sets.find(k) != k || !fan_corners[k]) continue;
            const Eigen::Vector3d towards = fan_sum[k] / double(fan_corners[k]) - at;
            if (towards.norm() > 0)
                soup.positions[first_at[k]] = at + separation_mm * towards.normalized();
        }
    }
    return added;
}

ComponentDrop keep_large_components(MeshArrays& soup, double min_fraction) {
    ComponentDrop drop;
    const std::size_t nv = soup.positions.size();
    DisjointSets sets(nv);
    for (const auto& t : soup.triangles) {
        if (t[0] >= nv || t[1] >= nv || t[2] >= nv) continue;
        sets.unite(t[0], t[1]);
        sets.unite(t[1], t[2]);
    }
    // Signed volume per component (the divergence theorem over its faces).
    std::vector<double> volume(nv, 0.0);
    std::vector<std::uint8_t> used(nv, 0);
    for (const auto& t : soup.triangles) {
        if (t[0] >= nv || t[1] >= nv || t[2] >= nv) continue;
        const Eigen::Vector3d &a = soup.positions[t[0]], &b = soup.positions[t[1]],
                              &c = soup.positions[t[2]];
        volume[sets.find(t[0])] += a.dot(b.cross(c)) / 6.0;
        used[sets.find(t[0])] = 1;
    }
    double largest = 0.0;
    for (std::size_t r = 0; r < nv; ++r)
        if (used[r]) {
            ++drop.components;
            largest = std::max(largest, std::abs(volume[r]));
        }
    if (!(min_fraction > 0)) return drop;
    const double keep_from = min_fraction * largest;
    std::vector<std::uint8_t> keep(nv, 0);
    for (std::size_t r = 0; r < nv; ++r) {
        if (!used[r]) continue;
        if (std::abs(volume[r]) >= keep_from) {
            keep[r] = 1;
        } else {
            ++drop.dropped;
            drop.dropped_volume_mm3 += std::abs(volume[r]);
        }
    }
    if (!drop.dropped) return drop;
    // Compact: the kept triangles, then only the vertices they use.
    std::vector<std::array<std::uint32_t, 3>> kept;
    kept.reserve(soup.triangles.size());
    for (const auto& t : soup.triangles)
        if (t[0] < nv && keep[sets.find(t[0])]) kept.push_back(t);
    std::vector<std::uint32_t> remap(nv, UINT32_MAX);
    std::vector<Eigen::Vector3d> positions;
    for (auto& t : kept)
        for (std::uint32_t& v : t) {
            if (remap[v] == UINT32_MAX) {
                remap[v] = std::uint32_t(positions.size());
                positions.push_back(soup.positions[v]);
            }
            v = remap[v];
        }
    soup.positions = std::move(positions);
    soup.triangles = std::move(kept);
    return drop;
}

}  // namespace crownprep::geo
