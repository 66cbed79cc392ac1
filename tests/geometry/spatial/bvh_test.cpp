#include "geometry/spatial/bvh.h"

#include <gtest/gtest.h>

#include <chrono>
#include <cmath>
#include <random>

#include "fixtures/fixtures.h"

namespace crownprep::geo {
namespace {

TEST(TriangleBvh, RayHitsCubeFaceAtKnownPoint) {
    TriangleBvh bvh(fixtures::cube(2.0));
    ASSERT_EQ(bvh.num_triangles(), 12u);
    auto hit = bvh.intersect({0.7, 1.3, 10.0}, {0, 0, -1});
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->t, 8.0, 1e-12);
    EXPECT_NEAR((hit->point - Eigen::Vector3d(0.7, 1.3, 2.0)).norm(), 0.0, 1e-12);
    EXPECT_NEAR(hit->barycentric.sum(), 1.0, 1e-12);
}

TEST(TriangleBvh, RayFromInsideHitsFarWall) {
    TriangleBvh bvh(fixtures::cube(2.0));
    auto hit = bvh.intersect({1.0, 1.0, 1.0}, {1, 0, 0});
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->point.x(), 2.0, 1e-12);
    EXPECT_NEAR(hit->t, 1.0, 1e-12);
}

TEST(TriangleBvh, RayHitsIcosphereOnItsSurface) {
    const double r = 5.0;
    TriMesh mesh = fixtures::icosphere(4, r);
    TriangleBvh bvh(mesh);
    std::mt19937 rng(7);
    std::normal_distribution<double> g;
    for (int i = 0; i < 200; ++i) {
        Eigen::Vector3d dir(g(rng), g(rng), g(rng));
        dir.normalize();
        Eigen::Vector3d origin = -20.0 * dir + Eigen::Vector3d(0.01 * g(rng), 0.01 * g(rng), 0);
        auto hit = bvh.intersect(origin, dir);
        ASSERT_TRUE(hit);
        // The hit lies on the hit triangle's plane (exactly), and near the sphere.
        EXPECT_NEAR((origin + hit->t * dir - hit->point).norm(), 0.0, 1e-9);
        EXPECT_NEAR(hit->point.norm(), r, 0.02 * r);
        EXPECT_LT(hit->point.dot(dir), 0.0);  // the near side
    }
}

TEST(TriangleBvh, HitMatchesBruteForce) {
    TriMesh mesh = fixtures::icosphere(3, 2.0);
    MeshArrays soup = to_arrays(mesh);
    TriangleBvh bvh(soup);
    std::mt19937 rng(3);
    std::uniform_real_distribution<double> u(-2.5, 2.5);
    for (int i = 0; i < 300; ++i) {
        Eigen::Vector3d o(u(rng), u(rng), 6.0);
        Eigen::Vector3d d = (Eigen::Vector3d(u(rng) * 0.3, u(rng) * 0.3, 0) - o).normalized();
        double best = std::numeric_limits<double>::infinity();
        for (const auto& f : soup.triangles) {
            TriangleBvh one(MeshArrays{{soup.positions[f[0]], soup.positions[f[1]], soup.positions[f[2]]},
                                       {{0, 1, 2}}});
            if (auto h = one.intersect(o, d)) best = std::min(best, h->t);
        }
        auto hit = bvh.intersect(o, d);
        ASSERT_EQ(hit.has_value(), std::isfinite(best));
        if (hit) {
            EXPECT_NEAR(hit->t, best, 1e-9);
        }
    }
}

TEST(TriangleBvh, MissesReturnNothing) {
    TriangleBvh bvh(fixtures::icosphere(2, 1.0));
    EXPECT_FALSE(bvh.intersect({0, 0, 5}, {0, 0, 1}));        // pointing away
    EXPECT_FALSE(bvh.intersect({3, 0, 5}, {0, 0, -1}));       // passes beside
    EXPECT_FALSE(bvh.intersect({0, 0, 5}, {0, 0, -1}, 3.0));  // t_max before the surface
    EXPECT_TRUE(bvh.intersect({0, 0, 5}, {0, 0, -1}, 4.5));
}

TEST(TriangleBvh, EmptyAndDegenerateInputDoNotCrash) {
    TriangleBvh empty{MeshArrays{}};
    EXPECT_TRUE(empty.empty());
    EXPECT_FALSE(empty.intersect({0, 0, 0}, {0, 0, 1}));
    EXPECT_FALSE(empty.closest_point({0, 0, 0}));
    MeshArrays flat;
    flat.positions = {{0, 0, 0}, {1, 0, 0}, {2, 0, 0}};
    flat.triangles = {{0, 1, 2}};
    TriangleBvh degenerate(flat);
    EXPECT_FALSE(degenerate.intersect({0.5, 1, 0}, {0, -1, 0}));
    auto cp = degenerate.closest_point({1, 1, 0});
    ASSERT_TRUE(cp);
    EXPECT_NEAR(cp->distance, 1.0, 1e-12);
}

TEST(TriangleBvh, ClosestPointOnSphere) {
    const double r = 3.0;
    TriangleBvh bvh(fixtures::icosphere(5, r));
    std::mt19937 rng(11);
    std::normal_distribution<double> g;
    for (int i = 0; i < 100; ++i) {
        Eigen::Vector3d dir = Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
        for (double s : {0.2, 0.9, 1.5, 4.0}) {
            auto cp = bvh.closest_point(s * r * dir);
            ASSERT_TRUE(cp);
            EXPECT_NEAR(cp->distance, std::abs(s - 1.0) * r, 2e-3 * r);
            EXPECT_NEAR(cp->point.norm(), r, 2e-3 * r);
            EXPECT_NEAR((cp->point.normalized() - dir).norm(), 0.0, 0.02);
        }
    }
}

TEST(TriangleBvh, ClosestPointWithinAGivenDistance) {
    const double r = 3.0;
    TriangleBvh bvh(fixtures::icosphere(5, r));
    std::mt19937 rng(12);
    std::normal_distribution<double> g;
    for (int i = 0; i < 100; ++i) {
        const Eigen::Vector3d p =
            (1.0 + 0.1 * g(rng)) * r * Eigen::Vector3d(g(rng), g(rng), g(rng)).normalized();
        const auto full = bvh.closest_point(p);
        ASSERT_TRUE(full);
        // Beyond the nearest point: the same answer, to the bit.
        const auto wide = bvh.closest_point_within(p, full->distance * 1.5 + 1e-9);
        ASSERT_TRUE(wide);
        EXPECT_EQ(wide->distance, full->distance);
        EXPECT_EQ(wide->triangle, full->triangle);
        // Just beyond it: kept; just short of it: none.
        const auto at = bvh.closest_point_within(p, full->distance * (1 + 1e-12));
        ASSERT_TRUE(at);
        EXPECT_EQ(at->distance, full->distance);
        EXPECT_FALSE(bvh.closest_point_within(p, full->distance * (1 - 1e-9)));
    }
    EXPECT_FALSE(bvh.closest_point_within({0, 0, 0}, 0.5 * r));  // the centre is r away
    EXPECT_FALSE(bvh.closest_point_within({0, 0, 0}, -1.0));
    EXPECT_FALSE(TriangleBvh{MeshArrays{}}.closest_point_within({0, 0, 0}, 1.0));
}

TEST(TriangleBvh, BuildsMillionTrianglesQuickly) {
    TriMesh mesh = fixtures::icosphere(8, 5.0);  // 1,310,720 triangles
    MeshArrays soup = to_arrays(mesh);
    auto start = std::chrono::steady_clock::now();
    TriangleBvh bvh(soup);
    double seconds = std::chrono::duration<double>(std::chrono::steady_clock::now() - start).count();
    EXPECT_EQ(bvh.num_triangles(), soup.num_triangles());
    EXPECT_LT(seconds, 20.0) << "BVH build of 1.3M triangles took " << seconds << " s";
    std::printf("[ info ] BVH build of %zu triangles: %.3f s, %zu nodes\n", bvh.num_triangles(),
                seconds, bvh.num_nodes());
    auto hit = bvh.intersect({0.001, 0.002, 20.0}, {0, 0, -1});
    ASSERT_TRUE(hit);
    EXPECT_NEAR(hit->point.z(), 5.0, 1e-4);
}

}  // namespace
}  // namespace crownprep::geo
