#include <gtest/gtest.h>

#include <Eigen/Geometry>

#include "fixtures/fixtures.h"
#include "geometry/volume/voxelize.h"

namespace geo = crownprep::geo;
using namespace crownprep::fixtures;

namespace {
geo::VoxelGrid cube_grid(double h, int n, const Eigen::Vector3d& origin) {
    geo::VoxelGrid g;
    g.dims = {n, n, n};
    g.spacing_mm = Eigen::Vector3d::Constant(h);
    g.origin_mm = origin;
    return g;
}
}  // namespace

TEST(Voxelize, SphereVolumeMatches) {
    const double r = 3.0, h = 0.1;
    const auto sphere = icosphere(4, r);
    const auto g = cube_grid(h, 70, Eigen::Vector3d::Constant(-3.45));
    auto mask = geo::voxelize_mesh(sphere, Eigen::Isometry3d::Identity(), g);
    ASSERT_TRUE(mask) << mask.error().message;
    double count = 0;
    for (auto m : *mask) count += m;
    const double vol = count * h * h * h, expect = 4.0 / 3.0 * M_PI * r * r * r;
    EXPECT_NEAR(vol, expect, 0.01 * expect);
    // Every voxel centre agrees with the analytic inside test away from the facets.
    for (int k = 0; k < 70; ++k)
        for (int j = 0; j < 70; ++j)
            for (int i = 0; i < 70; ++i) {
                const double d = g.voxel_to_patient(Eigen::Vector3d(i, j, k)).norm();
                if (std::abs(d - r) < 0.02) continue;
                ASSERT_EQ((*mask)[g.index(i, j, k)], d < r ? 1 : 0) << i << "," << j << "," << k;
            }
}

TEST(Voxelize, RaysThroughVerticesDoNotLeak) {
    // A cube whose vertices and edges sit exactly on voxel columns: parity must still hold.
    const auto box = cube(2.0);  // corner at origin
    const auto g = cube_grid(0.5, 9, Eigen::Vector3d(-1, -1, -1));
    geo::Report report;
    auto mask = geo::voxelize_mesh(box, Eigen::Isometry3d::Identity(), g, &report);
    ASSERT_TRUE(mask);
    EXPECT_TRUE(report.empty()) << report.warnings.front();
    for (int k = 0; k < 9; ++k)
        for (int j = 0; j < 9; ++j)
            for (int i = 0; i < 9; ++i) {
                const Eigen::Vector3d p = g.voxel_to_patient(Eigen::Vector3d(i, j, k));
                const bool strictly_in = (p.array() > 1e-9).all() && (p.array() < 2 - 1e-9).all();
                const bool strictly_out = (p.array() < -1e-9).any() || (p.array() > 2 + 1e-9).any();
                if (strictly_in) {
                    EXPECT_EQ((*mask)[g.index(i, j, k)], 1);
                }
                if (strictly_out) {
                    EXPECT_EQ((*mask)[g.index(i, j, k)], 0);
                }
            }
}

TEST(Voxelize, TransformedMeshAndRotatedGrid) {
    const auto sphere = icosphere(3, 2.0);
    Eigen::Isometry3d T = Eigen::Isometry3d::Identity();
    T.translate(Eigen::Vector3d(10, -5, 3));
    geo::VoxelGrid g = cube_grid(0.2, 30, Eigen::Vector3d::Zero());
    g.direction = Eigen::AngleAxisd(0.5, Eigen::Vector3d(0, 1, 1).normalized()).toRotationMatrix();
    g.origin_mm = Eigen::Vector3d(10, -5, 3) - g.direction * Eigen::Vector3d::Constant(0.2 * 14.5);
    auto mask = geo::voxelize_mesh(sphere, T, g);
    ASSERT_TRUE(mask);
    int wrong = 0;
    for (int k = 0; k < 30; ++k)
        for (int j = 0; j < 30; ++j)
            for (int i = 0; i < 30; ++i) {
                const double d = (g.voxel_to_patient(Eigen::Vector3d(i, j, k)) - Eigen::Vector3d(10, -5, 3)).norm();
                if (std::abs(d - 2.0) < 0.05) continue;
                wrong += (*mask)[g.index(i, j, k)] != (d < 2.0 ? 1 : 0);
            }
    EXPECT_EQ(wrong, 0);
}

// The depth-only field skips the outside and the exact band: where it is deeper inside than the
// band it is the full field, voxel for voxel; elsewhere it keeps the sign.
TEST(SignedDistance, InsideDepthOnlyIsTheFullFieldDeeperThanTheBand) {
    const double r = 3.0, h = 0.25;
    const auto sphere = icosphere(4, r);
    const auto g = cube_grid(h, 34, Eigen::Vector3d::Constant(-4.125));
    auto full = geo::signed_distance_field(sphere, Eigen::Isometry3d::Identity(), g);
    geo::SignedDistanceOptions o;
    o.inside_depth_only = true;
    auto depth = geo::signed_distance_field(sphere, Eigen::Isometry3d::Identity(), g, o);
    ASSERT_TRUE(full && depth);
    const double band = geo::signed_distance_band_mm(g, o);
    EXPECT_DOUBLE_EQ(band, 1.5 * h);
    int deep = 0;
    for (std::size_t t = 0; t < full->size(); ++t) {
        const float a = (*full)[t], b = (*depth)[t];
        EXPECT_EQ(a < 0, b < 0) << t;  // the same sign everywhere
        if (b < -band) {
            EXPECT_EQ(a, b) << t;
            ++deep;
        }
    }
    EXPECT_GT(deep, 1000);
}

TEST(SignedDistance, ExactNearTheSurface) {
    const double r = 3.0, h = 0.25;
    const auto sphere = icosphere(5, r);  // facet sagitta < 0.002 mm
    const auto g = cube_grid(h, 34, Eigen::Vector3d::Constant(-4.125));
    auto sd = geo::signed_distance_field(sphere, Eigen::Isometry3d::Identity(), g);
    ASSERT_TRUE(sd) << sd.error().message;
    double worst_band = 0, worst_far = 0;
    for (int k = 0; k < 34; ++k)
        for (int j = 0; j < 34; ++j)
            for (int i = 0; i < 34; ++i) {
                const double truth = g.voxel_to_patient(Eigen::Vector3d(i, j, k)).norm() - r;
                const double err = std::abs((*sd)[g.index(i, j, k)] - truth);
                if (std::abs(truth) < 1.0 * h) worst_band = std::max(worst_band, err);
                else worst_far = std::max(worst_far, err);
            }
    EXPECT_LT(worst_band, 0.004);
    EXPECT_LT(worst_far, 0.75 * h);
}

TEST(Voxelize, EmptyMeshIsAnError) {
    geo::TriMesh empty;
    auto r = geo::voxelize_mesh(empty, Eigen::Isometry3d::Identity(), cube_grid(1, 4, Eigen::Vector3d::Zero()));
    ASSERT_FALSE(r);
    EXPECT_EQ(r.error().code, geo::ErrorCode::InvalidInput);
}
