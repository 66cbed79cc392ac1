#include "geometry/deform/fuse_ct_with_scan.h"

#include <gtest/gtest.h>

#include "fixtures/fixtures.h"
#include "geometry/registration/registration_test_shapes.h"
#include "geometry/spatial/bvh.h"

namespace geo = crownprep::geo;
namespace ts = crownprep::testshapes;
using Eigen::Vector3d;

namespace {

// Sphere of radius 5 with a Gaussian bump of 0.3 mm near the top.
geo::TriMesh sphere_with_bump(int level) {
    geo::TriMesh m = crownprep::fixtures::icosphere(level, 1.0);
    const Vector3d n0 = Vector3d(0.3, 0.1, 1.0).normalized();
    for (auto v : m.vertices()) {
        const Vector3d n = geo::to_eigen(m.point(v)).normalized();
        const double r = 5.0 + 0.3 * std::exp(-(n - n0).squaredNorm() / (2.0 * 0.12 * 0.12));
        m.set_point(v, geo::to_point(r * n));
    }
    m.update_normals();
    return m;
}

}  // namespace

TEST(FuseCtWithScan, CoarseSphereTakesTheScanBump) {
    const geo::TriMesh ct = crownprep::fixtures::icosphere(5, 5.0);  // the "CT": no bump
    const geo::TriMesh scan = ts::keep_faces(sphere_with_bump(6), [](const Vector3d& x) { return x.z() > 1.0; });
    auto r = geo::fuse_ct_with_scan(ct, scan);
    ASSERT_TRUE(r) << r.error().message;
    std::printf("[ fusion sphere ] constrained %zu anchored %zu free %zu: crown mean %.2e max %.2e mm, "
                "max displacement %.3f mm, flipped %zu, factorisations %d\n",
                r->constrained, r->anchored, r->free, r->crown_mean_distance_mm, r->crown_max_distance_mm,
                r->max_displacement_mm, r->flipped_faces, r->factorizations);
    EXPECT_LT(r->crown_max_distance_mm, 0.01);
    EXPECT_LT(r->crown_mean_distance_mm, 0.002);
    EXPECT_GT(r->max_displacement_mm, 0.25);  // the bump was taken
    EXPECT_EQ(r->flipped_faces, 0u);
    EXPECT_GT(r->constrained, 1000u);
    EXPECT_GT(r->anchored, 1000u);
    // the far part is unchanged
    double far_change = 0.0;
    for (auto v : ct.vertices())
        if (ct.point(v)[2] < -1.5)
            far_change = std::max(far_change, (ct.point(v) - r->mesh.point(v)).norm());
    EXPECT_LT(far_change, 1e-9);
    // the bump region of the fused mesh lies on the true bumped sphere
    const geo::TriangleBvh truth(sphere_with_bump(6));
    double worst = 0.0;
    for (auto v : r->mesh.vertices())
        if (r->mesh.point(v)[2] > 2.0) worst = std::max(worst, truth.closest_point(geo::to_eigen(r->mesh.point(v)))->distance);
    EXPECT_LT(worst, 0.01);
}

TEST(FuseCtWithScan, BadInput) {
    geo::TriMesh empty;
    const geo::TriMesh s = crownprep::fixtures::icosphere(2, 5.0);
    auto r = geo::fuse_ct_with_scan(empty, s);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    r = geo::fuse_ct_with_scan(s, empty);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
    // scan far away: nothing to constrain
    const geo::TriMesh far = ts::transformed(s, Eigen::Isometry3d(Eigen::Translation3d(50, 0, 0)));
    r = geo::fuse_ct_with_scan(s, far);
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::NotFound);
}
