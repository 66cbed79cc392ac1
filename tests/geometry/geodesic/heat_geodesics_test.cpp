#include "geometry/geodesic/heat_geodesics.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>
#include <queue>

#include "fixtures/fixtures.h"

namespace crownprep::geo {
namespace {

/// n×n vertices on [0, size]² (z = 0), each square split along alternating diagonals.
TriMesh flat_grid(int n, double size) {
    MeshArrays s;
    for (int j = 0; j < n; ++j)
        for (int i = 0; i < n; ++i) s.positions.emplace_back(size * i / (n - 1), size * j / (n - 1), 0.0);
    for (int j = 0; j + 1 < n; ++j)
        for (int i = 0; i + 1 < n; ++i) {
            const auto a = static_cast<std::uint32_t>(j * n + i), b = a + 1, c = a + static_cast<std::uint32_t>(n), d = c + 1;
            if ((i + j) % 2) {
                s.triangles.push_back({a, b, d});
                s.triangles.push_back({a, d, c});
            } else {
                s.triangles.push_back({a, b, c});
                s.triangles.push_back({b, d, c});
            }
        }
    return *build_trimesh(s);
}

Eigen::VectorXd edge_dijkstra(const MeshArrays& m, int src) {
    std::vector<std::vector<std::pair<int, double>>> adj(m.num_vertices());
    for (const auto& t : m.triangles)
        for (int k = 0; k < 3; ++k) {
            const int a = static_cast<int>(t[k]), b = static_cast<int>(t[(k + 1) % 3]);
            const double l = (m.positions[t[k]] - m.positions[t[(k + 1) % 3]]).norm();
            adj[static_cast<std::size_t>(a)].emplace_back(b, l);
            adj[static_cast<std::size_t>(b)].emplace_back(a, l);
        }
    Eigen::VectorXd d = Eigen::VectorXd::Constant(static_cast<Eigen::Index>(m.num_vertices()), 1e300);
    std::priority_queue<std::pair<double, int>, std::vector<std::pair<double, int>>, std::greater<>> q;
    d[src] = 0;
    q.emplace(0.0, src);
    while (!q.empty()) {
        auto [du, u] = q.top();
        q.pop();
        if (du > d[u]) continue;
        for (auto [v, l] : adj[static_cast<std::size_t>(u)])
            if (du + l < d[v]) {
                d[v] = du + l;
                q.emplace(d[v], v);
            }
    }
    return d;
}

TEST(HeatGeodesics, FlatGridEqualsEuclideanDistance) {
    const int n = 81;
    TriMesh grid = flat_grid(n, 10.0);
    const MeshArrays arrays = to_arrays(grid);
    const int centre = (n / 2) * n + n / 2;
    for (HeatBoundary bc : {HeatBoundary::Neumann, HeatBoundary::Averaged}) {
        HeatOptions opt;
        opt.boundary = bc;
        auto heat = HeatGeodesics::create(grid, opt);
        ASSERT_TRUE(heat) << heat.error().message;
        auto d = heat->distance_from({centre});
        ASSERT_TRUE(d) << d.error().message;
        const Eigen::VectorXd dj = edge_dijkstra(arrays, centre);
        double rel = 0, rel_dj = 0;
        int count = 0;
        for (int i = 0; i < static_cast<int>(arrays.num_vertices()); ++i) {
            const double exact = (arrays.positions[static_cast<std::size_t>(i)] - arrays.positions[static_cast<std::size_t>(centre)]).norm();
            if (exact < 1.0) continue;
            rel += std::abs((*d)[i] - exact) / exact;
            rel_dj += std::abs(dj[i] - exact) / exact;
            ++count;
        }
        rel /= count;
        rel_dj /= count;
        std::printf("[ flat grid %s ] heat mean rel err %.4f, edge-Dijkstra %.4f\n",
                    bc == HeatBoundary::Neumann ? "Neumann" : "Averaged", rel, rel_dj);
        EXPECT_LT(rel, 0.02);
        EXPECT_LT(rel, rel_dj);  // better than edge Dijkstra: a real geodesic, not graph distance
        EXPECT_EQ((*d)[centre], 0.0);
    }
}

TEST(HeatGeodesics, SphereMatchesGreatCircleDistance) {
    const double r = 5.0;
    TriMesh sphere = fixtures::icosphere(5, r);
    const MeshArrays a = to_arrays(sphere);
    auto heat = HeatGeodesics::create(sphere);
    ASSERT_TRUE(heat) << heat.error().message;
    auto d = heat->distance_from({0});
    ASSERT_TRUE(d) << d.error().message;
    const Eigen::Vector3d s = a.positions[0];
    double rel = 0, max_abs = 0;
    int count = 0;
    for (std::size_t i = 0; i < a.num_vertices(); ++i) {
        const double exact = r * std::acos(std::clamp(a.positions[i].dot(s) / (r * r), -1.0, 1.0));
        max_abs = std::max(max_abs, std::abs((*d)[static_cast<Eigen::Index>(i)] - exact));
        if (exact < 0.5) continue;
        rel += std::abs((*d)[static_cast<Eigen::Index>(i)] - exact) / exact;
        ++count;
    }
    rel /= count;
    std::printf("[ sphere r=5, %zu vertices ] mean rel err %.4f, max abs err %.4f mm\n", a.num_vertices(), rel, max_abs);
    EXPECT_LT(rel, 0.02);
    EXPECT_LT(max_abs, 0.3);
}

TEST(HeatGeodesics, DistanceFromPointOnSurface) {
    const double r = 5.0;
    TriMesh sphere = fixtures::icosphere(4, r);
    auto heat = HeatGeodesics::create(sphere);
    ASSERT_TRUE(heat);
    const Eigen::Vector3d p = Eigen::Vector3d(0.3, 0.5, 1.0).normalized() * r;
    auto d = heat->distance_from_point(p);
    ASSERT_TRUE(d) << d.error().message;
    const MeshArrays a = to_arrays(sphere);
    double rel = 0;
    int count = 0;
    for (std::size_t i = 0; i < a.num_vertices(); ++i) {
        const double exact = r * std::acos(std::clamp(a.positions[i].dot(p) / (r * r), -1.0, 1.0));
        if (exact < 1.0) continue;
        rel += std::abs((*d)[static_cast<Eigen::Index>(i)] - exact) / exact;
        ++count;
    }
    EXPECT_LT(rel / count, 0.03);
}

TEST(HeatGeodesics, BadInputIsAnError) {
    TriMesh empty;
    auto e = HeatGeodesics::create(empty);
    ASSERT_FALSE(e);
    EXPECT_EQ(e.error().code, ErrorCode::InvalidInput);
    auto heat = HeatGeodesics::create(fixtures::icosphere(2));
    ASSERT_TRUE(heat);
    EXPECT_EQ(heat->distance_from({}).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(heat->distance_from({100000}).error().code, ErrorCode::InvalidInput);
    EXPECT_EQ(heat->distance_from_point({0, 0, 50}).error().code, ErrorCode::InvalidInput);
    HeatOptions bad;
    bad.time_factor = -1;
    EXPECT_FALSE(HeatGeodesics::create(fixtures::icosphere(1), bad));
}

TEST(HeatGeodesics, DegenerateMeshesDoNotCrash) {
    MeshArrays one;
    one.positions = {{0, 0, 0}, {1, 0, 0}, {0, 1, 0}};
    one.triangles = {{0, 1, 2}};
    auto heat = HeatGeodesics::create(one);
    ASSERT_TRUE(heat) << heat.error().message;
    auto d = heat->distance_from({0});
    ASSERT_TRUE(d);
    EXPECT_TRUE(d->allFinite());
    // Two components: the one without a source is unreachable (+inf).
    MeshArrays two = one;
    two.positions.insert(two.positions.end(), {{5, 0, 0}, {6, 0, 0}, {5, 1, 0}});
    two.triangles.push_back({3, 4, 5});
    auto h2 = HeatGeodesics::create(two);
    ASSERT_TRUE(h2);
    auto d2 = h2->distance_from({0});
    ASSERT_TRUE(d2);
    EXPECT_TRUE(std::isinf((*d2)[4]));
    MeshArrays flat;
    flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    flat.triangles = {{0, 1, 2}};
    EXPECT_FALSE(HeatGeodesics::create(flat));
}

}  // namespace
}  // namespace crownprep::geo
