#include "geometry/core/primitives.h"

#include <algorithm>
#include <cmath>
#include <unordered_map>

namespace crownprep::geo {

MeshArrays make_icosphere(int level, double radius_mm) {
    level = std::clamp(level, 0, 10);
    const double t = (1.0 + std::sqrt(5.0)) / 2.0;
    MeshArrays s;
    s.positions = {{-1, t, 0}, {1, t, 0}, {-1, -t, 0}, {1, -t, 0}, {0, -1, t}, {0, 1, t},
                   {0, -1, -t}, {0, 1, -t}, {t, 0, -1}, {t, 0, 1}, {-t, 0, -1}, {-t, 0, 1}};
    s.triangles = {{0, 11, 5}, {0, 5, 1}, {0, 1, 7}, {0, 7, 10}, {0, 10, 11}, {1, 5, 9}, {5, 11, 4},
                   {11, 10, 2}, {10, 7, 6}, {7, 1, 8}, {3, 9, 4}, {3, 4, 2}, {3, 2, 6}, {3, 6, 8},
                   {3, 8, 9}, {4, 9, 5}, {2, 4, 11}, {6, 2, 10}, {8, 6, 7}, {9, 8, 1}};
    for (auto& p : s.positions) p.normalize();
    for (int l = 0; l < level; ++l) {
        // Each edge is split once: key the midpoint by the sorted corner pair.
        std::unordered_map<std::uint64_t, std::uint32_t> midpoint_of;
        midpoint_of.reserve(s.triangles.size() * 2);
        auto midpoint = [&](std::uint32_t a, std::uint32_t b) {
            const std::uint64_t key = (std::uint64_t(std::min(a, b)) << 32) | std::max(a, b);
            auto [it, inserted] = midpoint_of.try_emplace(key, std::uint32_t(s.positions.size()));
            if (inserted) s.positions.push_back((s.positions[a] + s.positions[b]).normalized());
            return it->second;
        };
        std::vector<std::array<std::uint32_t, 3>> next;
        next.reserve(s.triangles.size() * 4);
        for (const auto& f : s.triangles) {
            const auto a = midpoint(f[0], f[1]), b = midpoint(f[1], f[2]), c = midpoint(f[2], f[0]);
            next.push_back({f[0], a, c});
            next.push_back({f[1], b, a});
            next.push_back({f[2], c, b});
            next.push_back({a, b, c});
        }
        s.triangles = std::move(next);
    }
    for (auto& p : s.positions) p *= radius_mm;
    return s;
}

}  // namespace crownprep::geo
