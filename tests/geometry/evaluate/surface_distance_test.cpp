#include "geometry/evaluate/surface_distance.h"

#include <gtest/gtest.h>

#include <cmath>
#include <cstdio>

#include "fixtures/fixtures.h"
#include "geometry/evaluate/analytic_prep_fixture.h"
#include "geometry/spatial/bvh.h"

namespace crownprep::geo {
namespace {

TEST(ClosestPointOnTriangle, VoronoiRegions) {
    const Eigen::Vector3d a(0, 0, 0), b(2, 0, 0), c(0, 2, 0);
    Eigen::Vector3d w;
    EXPECT_LT((closest_point_on_triangle({0.5, 0.5, 3}, a, b, c, w) - Eigen::Vector3d(0.5, 0.5, 0))
                  .norm(),
              1e-15);
    EXPECT_NEAR(w.sum(), 1.0, 1e-15);
    EXPECT_LT((closest_point_on_triangle({-1, -1, 0}, a, b, c, w) - a).norm(), 1e-15);  // corner a
    EXPECT_LT((closest_point_on_triangle({3, -1, 0}, a, b, c, w) - b).norm(), 1e-15);   // corner b
    EXPECT_LT((closest_point_on_triangle({1, -1, 1}, a, b, c, w) - Eigen::Vector3d(1, 0, 0)).norm(),
              1e-15);  // edge ab
    EXPECT_LT((closest_point_on_triangle({2, 2, 0}, a, b, c, w) - Eigen::Vector3d(1, 1, 0)).norm(),
              1e-15);  // edge bc
    EXPECT_NEAR(w[1], 0.5, 1e-15);
    // A degenerate (collinear) triangle gives a finite point, no NaN.
    const Eigen::Vector3d q =
        closest_point_on_triangle({1, 1, 1}, a, b, Eigen::Vector3d(1, 0, 0), w);
    EXPECT_TRUE(q.allFinite());
    EXPECT_TRUE(w.allFinite());
}

TEST(SurfaceDistance, MatchesTheExactBvhNearAndFar) {
    fixtures::AnalyticPrepParams p;
    p.columns = 160;
    p.row_spacing_mm = 0.12;
    p.noise_mm = 0.004;  // nothing is a copied vertex: every near point goes through the BVH
    const auto prep = fixtures::make_analytic_prep(p);
    const MeshArrays original = to_arrays(prep.original);
    const SurfaceDistance sd(original);
    const TriangleBvh bvh(original);
    const auto points = to_arrays(prep.prepared).positions;
    const auto fast = sd.signed_distances(points, 2, false);
    const auto full = sd.signed_distances(points, 1, true);
    double near_err = 0.0, far_err = 0.0;
    int far = 0, classified_at_once = 0;
    for (std::size_t i = 0; i < points.size(); ++i) {
        const double exact = bvh.closest_point(points[i])->distance;
        if (std::abs(full[i]) < SurfaceDistance::far_mm) {
            near_err = std::max(near_err, std::abs(std::abs(full[i]) - exact));
        } else if (exact > SurfaceDistance::far_mm) {
            ++far;
            far_err = std::max(far_err, std::abs(full[i]) - exact);
            EXPECT_GE(std::abs(full[i]), exact - 1e-12);  // never below the true distance
        }
        // The prepared surface lies inside the original (or on it): never clearly outside.
        EXPECT_LT(full[i], 0.02) << i;
        // The fast path: exact within the voxel band (which holds every point nearer than far_mm,
        // and some farther), else just −far_mm: inside, far.
        if (fast[i] == -SurfaceDistance::far_mm) {
            ++classified_at_once;
            EXPECT_GT(exact, SurfaceDistance::far_mm);
        } else {
            EXPECT_NEAR(std::abs(fast[i]), exact, 1e-12);
        }
    }
    std::printf(
        "[ surface distance ] %zu points, %d far (%d classified by the voxel band alone): near "
        "error "
        "%.2e mm, far overestimate %.2e mm\n",
        points.size(), far, classified_at_once, near_err, far_err);
    EXPECT_GT(classified_at_once, far / 2);
    EXPECT_GT(far, 1000);
    EXPECT_LT(near_err, 1e-12);
    EXPECT_LT(far_err, 1e-3);
    // Outside the original: positive, and far outside the voxel grid still "outside".
    EXPECT_GT(sd.signed_distance(Eigen::Vector3d(0, 0, 30), false), 0.0);
    EXPECT_GT(sd.signed_distance(Eigen::Vector3d(7.0, 0, 0)), 1.5);
    EXPECT_NEAR(sd.signed_distance(Eigen::Vector3d(5.3, 0, 0)), 0.3, 1e-3);   // 0.3 mm off the side
    EXPECT_NEAR(sd.signed_distance(Eigen::Vector3d(4.9, 0, 0)), -0.1, 1e-3);  // 0.1 mm inside it
    EXPECT_EQ(sd.signed_distance(original.positions[17]), 0.0);               // a copied vertex
}

TEST(SurfaceDistance, EmptySurfaceDoesNotCrash) {
    const SurfaceDistance sd(MeshArrays{});
    EXPECT_TRUE(std::isinf(sd.signed_distance(Eigen::Vector3d::Zero())));
    EXPECT_TRUE(sd.signed_distances({}, 2).empty());
}

}  // namespace
}  // namespace crownprep::geo
